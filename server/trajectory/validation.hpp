// Argument checks shared by the trajectory types; messages start with the argument's name.
#pragma once

#include <Eigen/Core>
#include <string>

namespace appell::trajectory {

// A number for messages: every digit by default (17 significant, reads back exactly), or
// rounded to `significantDigits` for people ("7.263").
std::string formatNumber(double v, int significantDigits = 17);

// Throws std::invalid_argument unless `times` holds at least `minimum` finite, strictly
// increasing values ("times: expected …, got t[j] = …").
void requireIncreasingTimes(const Eigen::VectorXd& times, Eigen::Index minimum, const std::string& why = "");

}  // namespace appell::trajectory
