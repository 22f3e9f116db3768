// Forward dynamics of order p = 1, 2, 3, …: the equations of motion of order p solved for the
// highest derivative of the coordinates. In MATH.md's notation (this is its section on them):
//
// The equation of order p is the (p−1)-th time derivative of Q = τ (MATH.md §9):
//
//     d^(p−1)Q/dt^(p−1) = d^(p−1)τ/dt^(p−1).
//
// q^(p+1) enters d^(p−1)Q/dt^(p−1) only through T̈_i^(p−1) = T_i^(p+1) = Σ_k A_ik q_k^(p+1) + …
// (the l = 0 term of §9's Leibniz sum; every other term holds derivatives up to q^(p) only), so
//
//     d^(p−1)Q_j/dt^(p−1) = Σ_k M_jk q_k^(p+1) + b_p,j(q, q̇, …, q^(p)),
//     M_jk = Σ_i tr(A_ij J_i A_ikᵀ)   (§6: the same M at every order),
//
// with b_p the left side at q^(p+1) = 0 (gravity included: it enters b_1 only). Hence
//
//     q^(p+1) = M(q)⁻¹ (d^(p−1)τ/dt^(p−1) − b_p).
//
// For p = 1 this is Lagrange's (and Gibbs–Appell's) equation; for p = 2, 3 the seed's equations
// of second and third order, which take initial accelerations (and jerks) as well as positions
// and velocities. (∂E^(p)/∂q^(p+1) = M q^(p+1) + [its own rest] too, but its rest differs from
// b_p by §9's difference and by gravity: the equation of motion is the one above.)
//
// M by composite rigid bodies: with A_ij = Ŷ_j T_i, tr(A_ij J_i A_ikᵀ) = ∫_i (Ŷ_j x)·(Ŷ_k x) dm,
// Ŷ x = v + ω × x the velocity field of the twist Ŷ = (ω, v). For k on the path from j to the
// base the bodies moved by both are j's subtree, so
//
//     M_jk = Ŷ_k · (L_j, p_j),   L_j = h × v_j + tr(Σ_O) ω_j − Σ_O ω_j,   p_j = m v_j − h × ω_j,
//
// the momentum of j's subtree moving with Ŷ_j, from its mass m, first moment h = ∫ x dm and
// second moment Σ_O = ∫ x xᵀ dm about the base origin (sums of each body's m, m c and
// R diag(σ) Rᵀ + m c cᵀ, MATH.md §4, §11): O(n · depth), fused into the evaluator's pass.
//
// With mimic joints (q = S u + offset) the coordinates' equation is Sᵀ of the joints':
// M_u = Sᵀ M S and b_u = Sᵀ b (virtual work, model.hpp). M_u is solved by Cholesky.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <stdexcept>

#include "engine/evaluator.hpp"
#include "engine/model.hpp"

namespace appell::engine {

// M is not positive definite: a coordinate moves no mass (or the inertias make M singular).
class SingularMassMatrix : public std::domain_error {
 public:
  SingularMassMatrix(const std::string& message, int coordinate) : std::domain_error(message), coordinate(coordinate) {}
  int coordinate;  // the coordinate with the smallest diagonal entry of M
};

class ForwardDynamics {
 public:
  // The order p >= 1 (p = 1: Lagrange's and Gibbs–Appell's equations; 2, 3: the seed's
  // equations of second and third order). Throws std::invalid_argument for p < 1 or too high.
  ForwardDynamics(const Model& model, int order);

  int order() const { return order_; }

  // u: dof × (p + 1) with column k = u^(k) (coordinates); force: d^(p−1)τ/dt^(p−1) per coordinate
  // (N·m/s^(p−1) or N/s^(p−1)). Returns u^(p+1). Allocates nothing. Throws SingularMassMatrix.
  const Eigen::VectorXd& solve(const Eigen::Ref<const Eigen::MatrixXd>& u, const Eigen::Ref<const Eigen::VectorXd>& force);

  // Of the last solve, in the coordinates: M (kg·m² or kg) and b_p, folded anew at each call
  // (for inspection: they allocate).
  Eigen::MatrixXd massMatrix() const;
  Eigen::VectorXd bias() const;

 private:
  const Model& model_;
  int order_;
  bool reordering_;              // no mimics: the coordinates are the joints in another order
  Evaluator evaluator_;          // E^(0) and d^(p−1)Q/dt^(p−1) with M
  Eigen::MatrixXd joints_;       // nq × (p + 2): q^(0..p), then q^(p+1) = 0
  Eigen::MatrixXd mass_;         // with mimics: M of the coordinates
  Eigen::VectorXd rhs_;          // τ^(p−1) − b_p, of the joints (reordering_) or of the coordinates
  Eigen::VectorXd highest_;      // u^(p+1)
  Eigen::LLT<Eigen::MatrixXd> cholesky_;
};

}  // namespace appell::engine
