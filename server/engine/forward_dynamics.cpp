#include "engine/forward_dynamics.hpp"

#include <string>

#include "engine/evaluator_layout.hpp"

namespace appell::engine {

ForwardDynamics::ForwardDynamics(const Model& model, int order)
    : model_(model),
      order_(order),
      reordering_(model.dof == model.nq),
      evaluator_(model, 0, order >= 1 ? order - 1 : 0, {.highestParts = false, .massMatrix = true, .accelerometers = {}}),
      joints_(Eigen::MatrixXd::Zero(model.nq, order + 2)),
      mass_(reordering_ ? 0 : model.dof, reordering_ ? 0 : model.dof),
      rhs_(reordering_ ? model.nq : model.dof),
      highest_(model.dof),
      cholesky_(reordering_ ? model.nq : model.dof) {
  if (order < 1 || order + 1 > kMaxDerivativeOrder)
    throw std::invalid_argument("ForwardDynamics: order must be 1.." + std::to_string(kMaxDerivativeOrder - 1));
}

const Eigen::VectorXd& ForwardDynamics::solve(const Eigen::Ref<const Eigen::MatrixXd>& u,
                                              const Eigen::Ref<const Eigen::VectorXd>& force) {
  if (u.rows() != model_.dof || u.cols() != order_ + 1 || force.size() != model_.dof)
    throw std::invalid_argument("ForwardDynamics::solve: u must be dof × (p + 1) and force dof");
  for (int k = 0; k <= order_; ++k) toJointValues(model_, u.col(k), k, joints_.col(k));  // q^(p+1) stays 0
  evaluator_.evaluate(joints_);
  const SampleResult& r = evaluator_.result(0);
  if (reordering_) {
    // q = P u (P a permutation): M_q x = P τ^(p−1) − b_q, then u^(p+1) = Pᵀ x, without folding M.
    toJointValues(model_, force, 1, rhs_);
    rhs_ -= r.generalizedForce.col(order_ - 1);
    cholesky_.compute(r.massMatrix);
  } else {
    toCoordinateForces(model_, r.generalizedForce.col(order_ - 1), rhs_);
    rhs_ = force - rhs_;
    toCoordinateMatrix(model_, r.massMatrix, mass_);
    cholesky_.compute(mass_);
  }
  if (cholesky_.info() != Eigen::Success) {
    const Eigen::MatrixXd mass = massMatrix();
    Eigen::Index weakest;
    mass.diagonal().minCoeff(&weakest);
    throw SingularMassMatrix("the mass matrix is not positive definite (its smallest diagonal entry is " +
                                 std::to_string(mass(weakest, weakest)) + ")",
                             static_cast<int>(weakest));
  }
  cholesky_.solveInPlace(rhs_);
  if (reordering_) toCoordinateForces(model_, rhs_, highest_);
  else highest_ = rhs_;
  return highest_;
}

Eigen::MatrixXd ForwardDynamics::massMatrix() const {
  Eigen::MatrixXd mass(model_.dof, model_.dof);
  toCoordinateMatrix(model_, evaluator_.result(0).massMatrix, mass);
  return mass;
}

Eigen::VectorXd ForwardDynamics::bias() const {
  Eigen::VectorXd bias(model_.dof);
  toCoordinateForces(model_, evaluator_.result(0).generalizedForce.col(order_ - 1), bias);
  return bias;
}

}  // namespace appell::engine
