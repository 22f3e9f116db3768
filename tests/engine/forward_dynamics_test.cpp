// Forward dynamics of orders 1–3: M against Orocos KDL's ChainDynParam and the paper's matrix
// form, q̈ against KDL's ChainFdSolver_RNE, and each order against the one below it along
// the Taylor path (d/dt of order p's solution is order p+1's).
#include <gtest/gtest.h>

#include "engine/data.hpp"
#include "engine/forward_dynamics.hpp"
#include "engine/reference/matrix_form.hpp"
#include "model/urdf_loader.hpp"
#include "support/checks.hpp"
#include "support/kdl_reference.hpp"
#include "support/robots.hpp"

namespace appell {
namespace {

using test::relativelyNear;

// d^kQ/dt^k of the coordinates at the motion uk (coordinates, columns u^(0..k+2)).
Eigen::VectorXd forceDerivative(const engine::Model& model, const Eigen::MatrixXd& uk, int k) {
  engine::Evaluator evaluator(model, 0, k);
  Eigen::MatrixXd joints = Eigen::MatrixXd::Zero(model.nq, k + 3);
  for (int c = 0; c < std::min<int>(uk.cols(), k + 3); ++c) joints.col(c) = engine::toJointValues(model, uk.col(c), c);
  evaluator.evaluate(joints);
  return engine::toCoordinateForces(model, Eigen::VectorXd(evaluator.result(0).generalizedForce.col(k)));
}

struct Chain {
  std::string urdf, root, tip;
};

class MassMatrix : public ::testing::TestWithParam<int> {};

TEST_P(MassMatrix, MatchesKdlJntToMass) {
  const Chain chain = GetParam() == 0 ? Chain{test::sixAxisArmUrdf(), "base_link", "tool"}
                                      : Chain{test::randomChainUrdf(7, 41), "base", "l7"};
  const engine::Model model = model::loadUrdf(chain.urdf);
  engine::ForwardDynamics dynamics(model, 1);
  std::mt19937 rng(50 + GetParam());
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::MatrixXd u = test::randomState(model.dof, 1, rng, 2.0);
    dynamics.solve(u, Eigen::VectorXd::Zero(model.dof));
    EXPECT_TRUE(relativelyNear(dynamics.massMatrix(), test::kdlMassMatrix(chain.urdf, chain.root, chain.tip, u.col(0)), 1e-10));
  }
}

INSTANTIATE_TEST_SUITE_P(Chains, MassMatrix, ::testing::Values(0, 1));

TEST(MassMatrix, MatchesThePapersMatrixFormOnATree) {
  const engine::Model model = model::loadUrdf(test::treeWithPrismaticUrdf());
  engine::ForwardDynamics dynamics(model, 1);
  engine::Data data(model);
  std::mt19937 rng(52);
  const Eigen::MatrixXd u = test::randomState(model.dof, 1, rng, 1.5);
  dynamics.solve(u, Eigen::VectorXd::Zero(model.dof));
  EXPECT_TRUE(relativelyNear(dynamics.massMatrix(), engine::matrixFormTensors(model, data, u.col(0)).M, 1e-12));
}

TEST(ForwardDynamics, FirstOrderMatchesKdlChainFdSolver) {
  const std::string urdf = test::randomChainUrdf(7, 43);
  engine::Model model = model::loadUrdf(urdf);
  model.gravity = {0.8, -1.5, -9.6};
  engine::ForwardDynamics dynamics(model, 1);
  std::mt19937 rng(53);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::MatrixXd u = test::randomState(model.dof, 1, rng, 2.0);
    const Eigen::VectorXd tau = test::randomState(model.dof, 0, rng, 20.0);
    const Eigen::VectorXd ours = dynamics.solve(u, tau);
    EXPECT_TRUE(relativelyNear(ours, test::kdlForwardDynamics(urdf, "base", "l7", u.col(0), u.col(1), tau, model.gravity), 1e-9));
  }
}

// Order p's solution, put back into the motion, gives the force derivative it was solved for.
TEST(ForwardDynamics, EachOrderSatisfiesItsEquationOnATreeWithMimics) {
  for (const std::string& urdf : {test::treeWithPrismaticUrdf(), test::gripperUrdf(true)}) {
    const engine::Model model = model::loadUrdf(urdf);
    std::mt19937 rng(54);
    for (int p = 1; p <= 3; ++p) {
      engine::ForwardDynamics dynamics(model, p);
      Eigen::MatrixXd u = test::randomState(model.dof, p + 1, rng, 1.0);
      const Eigen::VectorXd force = test::randomState(model.dof, 0, rng, 10.0);
      u.col(p + 1) = dynamics.solve(u.leftCols(p + 1), force);
      EXPECT_TRUE(relativelyNear(forceDerivative(model, u, p - 1), force, 1e-10)) << "order " << p;
    }
  }
}

// With a mimic, ½ u̇ᵀ M u̇ is the kinetic energy of the whole robot (followers included).
TEST(MassMatrix, OfTheCoordinatesGivesTheKineticEnergyWithMimics) {
  const engine::Model model = model::loadUrdf(test::mimicChainUrdf(true));
  engine::ForwardDynamics dynamics(model, 1);
  engine::Evaluator evaluator(model, 0, 0);
  std::mt19937 rng(55);
  const Eigen::MatrixXd u = test::randomState(model.dof, 2, rng, 1.0);
  dynamics.solve(u.leftCols(2), Eigen::VectorXd::Zero(model.dof));
  Eigen::MatrixXd joints(model.nq, 3);
  for (int k = 0; k < 3; ++k) joints.col(k) = engine::toJointValues(model, u.col(k), k);
  evaluator.evaluate(joints);
  EXPECT_TRUE(relativelyNear(0.5 * u.col(1).dot(dynamics.massMatrix() * u.col(1)), evaluator.result(0).energy(0), 1e-12));
}

// Along the motion, d/dt of order p's u^(p+1) is order p+1's u^(p+2): central differences of
// order p along the Taylor path of order p+1's solution, with the force law's Taylor path.
class HigherOrder : public ::testing::TestWithParam<int> {};

TEST_P(HigherOrder, IsTheRateOfTheOrderBelow) {
  const int p = GetParam();  // the lower order: 1 or 2
  engine::Model model = model::loadUrdf(test::randomChainUrdf(6, 44));
  model.gravity = {0.3, 0.4, -9.81};
  engine::ForwardDynamics lower(model, p), higher(model, p + 1);
  std::mt19937 rng(56 + p);
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::MatrixXd u = test::randomState(model.dof, p + 2, rng, 1.0);  // u^(0..p+1) given
    const Eigen::VectorXd rate = test::randomState(model.dof, 0, rng, 10.0);  // d^pτ/dt^p
    u.col(p + 2) = higher.solve(u.leftCols(p + 2), rate);
    const Eigen::VectorXd start = forceDerivative(model, u, p - 1);  // d^(p−1)τ/dt^(p−1) at t = 0
    auto solution = [&](double h) {
      const Eigen::MatrixXd at = test::taylorPathAt(u, h);
      return Eigen::VectorXd(lower.solve(at.leftCols(p + 1), start + h * rate));
    };
    EXPECT_TRUE(relativelyNear(test::centralFirstDerivative(solution, 1e-3), u.col(p + 2), 1e-7)) << "trial " << trial;
  }
}

INSTANTIATE_TEST_SUITE_P(Orders, HigherOrder, ::testing::Values(1, 2));

TEST(ForwardDynamics, AJointThatMovesNoMassIsNamed) {
  const engine::Model model = model::loadUrdf(R"(<robot name="r">
    <link name="base"/>
    <link name="arm"><inertial><mass value="2"/><origin xyz="0.3 0 0"/>
      <inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>
    <link name="tool"/>
    <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
      <limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
    <joint name="wrist" type="revolute"><parent link="arm"/><child link="tool"/><origin xyz="0.5 0 0"/><axis xyz="1 0 0"/>
      <limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  </robot>)");
  engine::ForwardDynamics dynamics(model, 1);
  try {
    dynamics.solve(Eigen::MatrixXd::Zero(2, 2), Eigen::VectorXd::Zero(2));
    FAIL() << "no error";
  } catch (const engine::SingularMassMatrix& e) {
    EXPECT_EQ(model.jointNames[model.leader[e.coordinate]], "wrist");
  }
}

TEST(ForwardDynamics, RejectsOrdersBelowOne) {
  const engine::Model model = model::loadUrdf(test::sixAxisArmUrdf());
  EXPECT_THROW(engine::ForwardDynamics(model, 0), std::invalid_argument);
}

}  // namespace
}  // namespace appell
