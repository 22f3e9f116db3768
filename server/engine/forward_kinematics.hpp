// Forward kinematics by the product of exponentials (MATH.md §1, paper eq. 11–15).
#pragma once

#include "engine/data.hpp"

namespace appell::engine {

// Fills data.jointMotion, chainMotion, bodyPose and jointTwistWorld for joint values q
// (model order). Returns data.bodyPose.
const std::vector<Eigen::Isometry3d>& forwardKinematics(const Model& model, Data& data,
                                                        const Eigen::Ref<const Eigen::VectorXd>& q);

// True if joint j lies on the path from the base to body i (j = i included).
bool isAncestor(const Model& model, int j, int i);

}  // namespace appell::engine
