// Acceleration energies of any order by the O(n) recursion (MATH.md §5, §7, §9).
#pragma once

#include "engine/reference/motion_derivatives.hpp"

namespace appell::engine {

// For p = 0..maxOrder (needs motionDerivatives with K ≥ maxOrder + 1, and qk the same
// columns it was given) fills
//   data.energy(p)            E^(p) = ½ Σ_i ∫ |r_i^(p+1)|² dm                     (eq. 1, 18, 32)
//   data.bodyEnergy(i, p)     ½ m_i |c_i^(p+1)|² + ½ tr(R_i^(p+1) Σ_C R_i^(p+1)ᵀ)  (§7)
//   data.energyHighest(p)     the part of E^(p) that contains q^(p+1)
//   data.energyGradient(:, p) ∂E^(p)/∂q^(p+1) = Σ_i tr(A_ij J_i T_i^(p+1)ᵀ)       (§9)
// and returns data.energy.
const Eigen::VectorXd& accelerationEnergies(const Model& model, Data& data, const JointDerivatives& qk,
                                            int maxOrder);

}  // namespace appell::engine
