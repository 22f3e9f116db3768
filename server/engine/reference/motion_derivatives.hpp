// Time derivatives of every body's motion by the O(n) recursion (MATH.md §3).
#pragma once

#include "engine/data.hpp"

namespace appell::engine {

// Joint trajectory at one instant: column k holds q^(k) (model order), k = 0..K.
using JointDerivatives = Eigen::Ref<const Eigen::MatrixXd>;

// Runs forwardKinematics on column 0, then fills, for k up to K = qk.cols() − 1,
// data.twistDerivative, velocityDerivative (k < K), rotationDerivative and
// comDerivative (k ≤ K), and sets data.derivativeOrder = K.
void motionDerivatives(const Model& model, Data& data, const JointDerivatives& qk);

}  // namespace appell::engine
