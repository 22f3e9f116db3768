// Generalized forces with gravity and their time derivatives, O(n) (MATH.md §9).
#pragma once

#include "engine/reference/motion_derivatives.hpp"

namespace appell::engine {

// Fills data.generalizedForce(:, k) = d^kQ/dt^k for k = 0..maxOrder, gravity model.gravity
// included, Q_j = Σ_i tr(A_ij J_i (T̈_i − G)ᵀ). Needs motionDerivatives with K ≥ maxOrder + 2.
const Eigen::MatrixXd& generalizedForces(const Model& model, Data& data, int maxOrder);

}  // namespace appell::engine
