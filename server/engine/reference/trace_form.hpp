// Reference route 2: pose derivatives as Faà di Bruno sums over differential matrices
// (MATH.md §3), energies and forces as traces with the pseudo-inertia (§5, §9). Costs
// grow as n^(p+1); meant for checking the recursion, not for production.
#pragma once

#include "engine/reference/motion_derivatives.hpp"

namespace appell::engine {

// T_i^(k) of every body:
// T^(k) = Σ over set partitions of {1..k} into blocks B_1..B_m of Σ_j A_{j_1…j_m} Π_r q_{j_r}^(|B_r|).
std::vector<Matrix4> traceFormPoseDerivative(const Model& model, Data& data, const JointDerivatives& qk, int k);

struct TraceFormEnergy {
  double energy = 0;          // E^(p) = ½ Σ_i tr(T_i^(p+1) J_i T_i^(p+1)ᵀ)
  double highest = 0;         // E^(p) minus E^(p) at q^(p+1) = 0
  Eigen::VectorXd bodyEnergy; // per body
  Eigen::VectorXd gradient;   // ∂E^(p)/∂q^(p+1) = Σ_i tr(A_ij J_i T_i^(p+1)ᵀ)
};
TraceFormEnergy traceFormEnergy(const Model& model, Data& data, const JointDerivatives& qk, int p);

// Q_j = Σ_i tr(A_ij J_i (T̈_i − G)ᵀ) with G = [[0, g], [0, 0]] (§9).
Eigen::VectorXd traceFormGeneralizedForce(const Model& model, Data& data, const JointDerivatives& qk);

}  // namespace appell::engine
