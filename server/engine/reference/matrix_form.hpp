// Reference route 1: the paper's matrix form with the tensors M, V, D, H, K, N
// (MATH.md §6; paper eq. 5–8, 22–28, 34). Sizes grow as n^6; for checking only.
#pragma once

#include <vector>

#include "engine/reference/motion_derivatives.hpp"

namespace appell::engine {

// Each tensor is Σ_k tr(A_k[left] J_k A_k[right]ᵀ), flattened with the first index slowest.
struct MatrixFormTensors {
  int n = 0;
  Eigen::MatrixXd M;      // M_ij      = Σ tr(A_i   J A_jᵀ)
  std::vector<double> V;  // V_ijm     = Σ tr(A_i   J A_jmᵀ)
  std::vector<double> D;  // D_ijlm    = Σ tr(A_ij  J A_lmᵀ)
  std::vector<double> H;  // H_ijlm    = Σ tr(A_i   J A_jlmᵀ)
  std::vector<double> K;  // K_ijlmp   = Σ tr(A_ij  J A_lmpᵀ)
  std::vector<double> N;  // N_ijlmpr  = Σ tr(A_ijl J A_mprᵀ)
  std::vector<double> P;  // P_ijlmp   = Σ tr(A_i   J A_jlmpᵀ): the last term of eq. (34)
};
MatrixFormTensors matrixFormTensors(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q);

// What the matrix form gives: the full E^(0..2) (eq. 5, 22), the parts containing the
// highest derivative for p = 0..3 (eq. 21, 33, 34) and the gradients ∂E^(p)/∂q^(p+1).
struct MatrixFormEnergies {
  double energy[3] = {0, 0, 0};
  double highest[4] = {0, 0, 0, 0};
  Eigen::MatrixXd gradient;  // n × 4
};
MatrixFormEnergies matrixFormEnergies(const MatrixFormTensors& t, const JointDerivatives& qk);

}  // namespace appell::engine
