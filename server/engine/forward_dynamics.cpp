#include "engine/forward_dynamics.hpp"

#include <string>

#include "engine/evaluator_layout.hpp"

namespace appell::engine {

ForwardDynamics::ForwardDynamics(const Model& model, int order)
    : model_(model),
      order_(order),
      evaluator_(model, 0, order >= 1 ? order - 1 : 0, {.highestParts = false, .massMatrix = true, .accelerometers = {}}),
      joints_(Eigen::MatrixXd::Zero(model.nq, order + 2)),
      mass_(model.dof, model.dof),
      bias_(model.dof),
      highest_(model.dof),
      cholesky_(model.dof) {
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
  toCoordinateForces(model_, r.generalizedForce.col(order_ - 1), bias_);
  toCoordinateMatrix(model_, r.massMatrix, mass_);
  cholesky_.compute(mass_);
  if (cholesky_.info() != Eigen::Success) {
    Eigen::Index weakest;
    mass_.diagonal().minCoeff(&weakest);
    throw SingularMassMatrix("the mass matrix is not positive definite (its smallest diagonal entry is " +
                                 std::to_string(mass_(weakest, weakest)) + ")",
                             static_cast<int>(weakest));
  }
  highest_ = force - bias_;
  cholesky_.solveInPlace(highest_);
  return highest_;
}

}  // namespace appell::engine
