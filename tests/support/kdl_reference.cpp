#include "support/kdl_reference.hpp"

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include <stdexcept>
#include <string>

namespace appell::test {
namespace {

KDL::JntArray toJnt(const Eigen::VectorXd& v) {
  KDL::JntArray a(static_cast<unsigned>(v.size()));
  a.data = v;
  return a;
}

KDL::Chain chainOf(const std::string& urdfText, const std::string& root, const std::string& tip) {
  KDL::Tree tree;
  if (!kdl_parser::treeFromString(urdfText, tree))
    throw std::runtime_error("KDL reference: kdl_parser could not build a tree from the URDF");
  KDL::Chain chain;
  if (!tree.getChain(root, tip, chain))
    throw std::runtime_error("KDL reference: no chain from '" + root + "' to '" + tip + "' in the KDL tree");
  return chain;
}

void requireSize(const KDL::Chain& chain, const Eigen::VectorXd& v) {
  if (v.size() != static_cast<Eigen::Index>(chain.getNrOfJoints()))
    throw std::runtime_error("KDL reference: the chain has " + std::to_string(chain.getNrOfJoints()) +
                             " joints, a vector has " + std::to_string(v.size()));
}

}  // namespace

Eigen::MatrixXd kdlMassMatrix(const std::string& urdfText, const std::string& root, const std::string& tip,
                              const Eigen::VectorXd& q) {
  const KDL::Chain chain = chainOf(urdfText, root, tip);
  requireSize(chain, q);
  KDL::ChainDynParam dynamics(chain, KDL::Vector::Zero());
  KDL::JntSpaceInertiaMatrix mass(chain.getNrOfJoints());
  if (dynamics.JntToMass(toJnt(q), mass) < 0) throw std::runtime_error("KDL reference: JntToMass failed");
  return mass.data;
}

Eigen::VectorXd kdlCoriolis(const std::string& urdfText, const std::string& root, const std::string& tip,
                            const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  const KDL::Chain chain = chainOf(urdfText, root, tip);
  requireSize(chain, q);
  requireSize(chain, qd);
  KDL::ChainDynParam dynamics(chain, KDL::Vector::Zero());
  KDL::JntArray coriolis(chain.getNrOfJoints());
  if (dynamics.JntToCoriolis(toJnt(q), toJnt(qd), coriolis) < 0) throw std::runtime_error("KDL reference: JntToCoriolis failed");
  return coriolis.data;
}

Eigen::VectorXd kdlForwardDynamics(const std::string& urdfText, const std::string& root, const std::string& tip,
                                   const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& tau,
                                   const Eigen::Vector3d& gravity) {
  const KDL::Chain chain = chainOf(urdfText, root, tip);
  for (const Eigen::VectorXd* v : {&q, &qd, &tau}) requireSize(chain, *v);
  KDL::ChainFdSolver_RNE solver(chain, KDL::Vector(gravity.x(), gravity.y(), gravity.z()));
  const KDL::Wrenches fExt(chain.getNrOfSegments(), KDL::Wrench::Zero());
  KDL::JntArray qdd(chain.getNrOfJoints());
  const int rc = solver.CartToJnt(toJnt(q), toJnt(qd), toJnt(tau), fExt, qdd);
  if (rc < 0) throw std::runtime_error("KDL reference: ChainFdSolver_RNE failed with code " + std::to_string(rc));
  return qdd.data;
}

KdlTorques kdlInverseDynamics(const std::string& urdfText, const std::string& root,
                              const std::string& tip, const Eigen::VectorXd& q,
                              const Eigen::VectorXd& qd, const Eigen::VectorXd& qdd,
                              const Eigen::Vector3d& gravity) {
  const KDL::Chain chain = chainOf(urdfText, root, tip);

  const auto n = static_cast<Eigen::Index>(chain.getNrOfJoints());
  if (q.size() != n || qd.size() != n || qdd.size() != n)
    throw std::runtime_error("kdlInverseDynamics: chain '" + root + "' -> '" + tip + "' has " +
                             std::to_string(n) + " joints but q, qd, qdd have sizes " +
                             std::to_string(q.size()) + ", " + std::to_string(qd.size()) + ", " +
                             std::to_string(qdd.size()));

  KdlTorques out;
  for (const KDL::Segment& s : chain.segments)
    if (s.getJoint().getType() != KDL::Joint::None) out.jointNames.push_back(s.getJoint().getName());

  KDL::ChainIdSolver_RNE solver(chain, KDL::Vector(gravity.x(), gravity.y(), gravity.z()));
  const KDL::Wrenches fExt(chain.getNrOfSegments(), KDL::Wrench::Zero());
  KDL::JntArray tau(static_cast<unsigned>(n));
  const int rc = solver.CartToJnt(toJnt(q), toJnt(qd), toJnt(qdd), fExt, tau);
  if (rc < 0)
    throw std::runtime_error("kdlInverseDynamics: ChainIdSolver_RNE failed with code " +
                             std::to_string(rc) + " (" + solver.strError(rc) + ")");
  out.tau = tau.data;
  return out;
}

}  // namespace appell::test
