// Argument checks shared by the trajectory types; messages start with the argument's name.
#pragma once

#include <Eigen/Core>
#include <string>

namespace appell::trajectory {

// A number for messages: every digit by default (17 significant, reads back exactly), or
// rounded to `significantDigits` for people ("7.263").
std::string formatNumber(double v, int significantDigits = 17);

// The fewest significant digits, `least` or more, at which a value and a limit read apart (a
// message's "0.200001 exceeds 0.2", not "0.2 exceeds 0.2"); 17 if they are equal.
int digitsApart(double value, double limit, int least);

// Throws std::invalid_argument unless `times` holds at least `minimum` finite, strictly
// increasing values ("times: expected …, got t[j] = …").
void requireIncreasingTimes(const Eigen::VectorXd& times, Eigen::Index minimum, const std::string& why = "");

}  // namespace appell::trajectory
