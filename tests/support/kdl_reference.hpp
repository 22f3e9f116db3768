// Orocos KDL as the third-party reference: kdl_parser builds a chain from URDF text;
// ChainIdSolver_RNE gives the inverse-dynamics torques, ChainDynParam the mass matrix and
// ChainFdSolver_RNE the forward dynamics.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace appell::test {

struct KdlTorques {
  std::vector<std::string> jointNames;  // chain order (movable joints only)
  Eigen::VectorXd tau;                  // N·m or N, same order
};

// Torques of the chain from root to tip for joint values given in chain order.
KdlTorques kdlInverseDynamics(const std::string& urdfText, const std::string& root,
                              const std::string& tip, const Eigen::VectorXd& q,
                              const Eigen::VectorXd& qd, const Eigen::VectorXd& qdd,
                              const Eigen::Vector3d& gravity);

// The joint-space mass matrix of the chain (ChainDynParam::JntToMass), chain order.
Eigen::MatrixXd kdlMassMatrix(const std::string& urdfText, const std::string& root, const std::string& tip,
                              const Eigen::VectorXd& q);

// The Coriolis and centrifugal torques C(q, q̇) q̇ of the chain (ChainDynParam::JntToCoriolis), chain order.
Eigen::VectorXd kdlCoriolis(const std::string& urdfText, const std::string& root, const std::string& tip,
                            const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

// The accelerations that torques tau give the chain at (q, qd) (ChainFdSolver_RNE), chain order.
Eigen::VectorXd kdlForwardDynamics(const std::string& urdfText, const std::string& root, const std::string& tip,
                                   const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& tau,
                                   const Eigen::Vector3d& gravity);

}  // namespace appell::test
