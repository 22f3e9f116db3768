// Argument checks shared by the trajectory types; messages start with the argument's name.
#pragma once

#include <Eigen/Core>
#include <string>

namespace appell::trajectory {

// A number with every digit (17 significant), for error messages.
std::string formatNumber(double v);

// Throws std::invalid_argument unless `times` holds at least `minimum` finite, strictly
// increasing values ("times: expected …, got t[j] = …").
void requireIncreasingTimes(const Eigen::VectorXd& times, Eigen::Index minimum, const std::string& why = "");

}  // namespace appell::trajectory
