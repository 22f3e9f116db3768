// Generalized forces: Q against Orocos KDL, its time derivatives against finite differences
// along the Taylor path, the power identity, and the higher-order Gibbs–Appell relation (§9).
#include <gtest/gtest.h>

#include "engine/reference/acceleration_energy.hpp"
#include "engine/reference/generalized_forces.hpp"
#include "engine/forward_kinematics.hpp"
#include "engine/spatial.hpp"
#include "engine/reference/trace_form.hpp"
#include "model/urdf_loader.hpp"
#include "support/checks.hpp"
#include "support/kdl_reference.hpp"
#include "support/robots.hpp"

namespace appell {
namespace {

using test::relativelyNear;

// Q (model order) at the joint motion qk given in model order.
Eigen::VectorXd forces(const engine::Model& model, const Eigen::MatrixXd& qk, int order = 0) {
  engine::Data data(model);
  Eigen::MatrixXd padded = Eigen::MatrixXd::Zero(model.nq, std::max<int>(qk.cols(), order + 3));
  padded.leftCols(qk.cols()) = qk;
  engine::motionDerivatives(model, data, padded);
  engine::generalizedForces(model, data, order);
  return data.generalizedForce.col(order);
}

void checkAgainstKdl(const std::string& urdf, const std::string& root, const std::string& tip,
                     const Eigen::Vector3d& gravity, unsigned seed) {
  engine::Model model = model::loadUrdf(urdf);
  model.gravity = gravity;
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::MatrixXd qk = test::randomState(model.nq, 2, rng, 2.0);
    // The test robots list their joints in chain order, so user order = chain order.
    const Eigen::MatrixXd user = qk;
    const test::KdlTorques kdl = test::kdlInverseDynamics(urdf, root, tip, user.col(0), user.col(1), user.col(2), gravity);
    Eigen::MatrixXd internal(model.nq, 3);
    for (int c = 0; c < 3; ++c) internal.col(c) = engine::toJointValues(model, user.col(c));
    const Eigen::VectorXd ours = engine::toCoordinateForces(model, forces(model, internal));
    ASSERT_EQ(kdl.tau.size(), ours.size());
    for (int i = 0; i < model.nq; ++i) EXPECT_EQ(kdl.jointNames[model.documentIndex[i]], model.jointNames[i]);
    EXPECT_TRUE(relativelyNear(ours, kdl.tau, 1e-10));
  }
}

TEST(GeneralizedForces, MatchKdlOnASixAxisArmWithATool) {
  checkAgainstKdl(test::sixAxisArmUrdf(), "base_link", "tool", {0, 0, -9.81}, 1);
}

TEST(GeneralizedForces, MatchKdlOnARandomChainWithTiltedGravity) {
  checkAgainstKdl(test::randomChainUrdf(7, 21), "base", "l7", {1.2, -3.0, -9.0}, 2);
}

TEST(GeneralizedForces, MatchKdlOnOneBranchOfATree) {
  // KDL solves chains: the torques of the joints inside the left branch see only that branch.
  const std::string urdf = test::treeWithPrismaticUrdf();
  const engine::Model model = model::loadUrdf(urdf);
  std::mt19937 rng(3);
  const Eigen::MatrixXd user = test::randomState(model.nq, 2, rng, 1.0);
  // Chain torso_joint, left_shoulder, left_slide = user indices 0, 1, 2.
  const test::KdlTorques kdl = test::kdlInverseDynamics(urdf, "base", "left_slider", user.col(0).head(3),
                                                        user.col(1).head(3), user.col(2).head(3), model.gravity);
  Eigen::MatrixXd internal(model.nq, 3);
  for (int c = 0; c < 3; ++c) internal.col(c) = engine::toJointValues(model, user.col(c));
  const Eigen::VectorXd ours = engine::toCoordinateForces(model, forces(model, internal));
  EXPECT_TRUE(relativelyNear(ours.segment(1, 2), kdl.tau.tail(2), 1e-10));
}

class ForceDerivatives : public ::testing::TestWithParam<int> {};

TEST_P(ForceDerivatives, MatchFiniteDifferencesAlongTheTaylorPath) {
  const std::string urdf = GetParam() == 0 ? test::sixAxisArmUrdf() : test::treeWithPrismaticUrdf();
  const engine::Model model = model::loadUrdf(urdf);
  std::mt19937 rng(10 + GetParam());
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::MatrixXd path = test::randomState(model.nq, 6, rng, 1.0);
    auto q = [&](double h) { return forces(model, test::taylorPathAt(path, h)); };
    const Eigen::VectorXd fd1 = test::centralFirstDerivative(q, 1e-3);
    const Eigen::VectorXd fd2 = test::centralSecondDerivative(q, 2e-3);
    EXPECT_TRUE(relativelyNear(forces(model, path, 1), fd1, 1e-8));
    EXPECT_TRUE(relativelyNear(forces(model, path, 2), fd2, 1e-7));
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, ForceDerivatives, ::testing::Values(0, 1));

// dE^(0)/dt = q̇ · (Q − Q_gravity), Q_gravity = Q(q, 0, 0).
TEST(GeneralizedForces, PowerIdentity) {
  engine::Model model = model::loadUrdf(test::randomChainUrdf(7, 31));
  model.gravity = {0.5, 0.2, -9.81};
  engine::Data data(model);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::MatrixXd path = test::randomState(model.nq, 4, rng, 1.0);
    auto kinetic = [&](double h) {
      const Eigen::MatrixXd at = test::taylorPathAt(path, h);
      engine::motionDerivatives(model, data, at);
      return engine::accelerationEnergies(model, data, at, 0)(0);
    };
    const double rate = test::centralFirstDerivative(kinetic, 1e-3);
    Eigen::MatrixXd still = Eigen::MatrixXd::Zero(model.nq, 1);
    still.col(0) = path.col(0);
    const Eigen::VectorXd drive = forces(model, path) - forces(model, still);
    EXPECT_TRUE(relativelyNear(rate, path.col(1).dot(drive), 1e-9));
  }
}

// Q^(p−1) − ∂E^(p)/∂q^(p+1) = Σ_{l=1}^{p−1} C(p−1,l) Σ_i tr(A_ij^(l) J_i (T̈_i − G)^(p−1−l)ᵀ),
// with A_ij^(l) = Σ_a C(l,a) Ŷ_j^(a) T_i^(l−a) and T_i^(k) from the trace form (MATH.md §9).
TEST(GeneralizedForces, HigherOrderGibbsAppellDifference) {
  const engine::Model model = model::loadUrdf(test::treeWithPrismaticUrdf());
  engine::Data data(model);
  std::mt19937 rng(6);
  const int n = model.nq;
  const Eigen::MatrixXd qk = test::randomState(n, 5, rng, 1.0);
  std::vector<std::vector<engine::Matrix4>> poseRate(5);  // [k][body] = T^(k), k = 1..4
  for (int k = 1; k <= 4; ++k) poseRate[k] = engine::traceFormPoseDerivative(model, data, qk, k);
  engine::motionDerivatives(model, data, qk);
  engine::accelerationEnergies(model, data, qk, 3);
  engine::generalizedForces(model, data, 2);
  engine::Matrix4 g = engine::Matrix4::Zero();
  g.topRightCorner<3, 1>() = model.gravity;

  for (int p = 2; p <= 3; ++p) {
    Eigen::VectorXd difference = Eigen::VectorXd::Zero(n);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        if (!engine::isAncestor(model, j, i)) continue;
        auto pose = [&](int k) -> engine::Matrix4 { return k == 0 ? data.bodyPose[i].matrix() : poseRate[k][i]; };
        for (int l = 1; l <= p - 1; ++l) {
          engine::Matrix4 aRate = engine::Matrix4::Zero();
          for (int a = 0; a <= l; ++a)
            aRate += engine::binomial(l, a) * engine::twistMatrix(data.twistDerivative[j][a]) * pose(l - a);
          const int m = p - 1 - l;
          const engine::Matrix4 load = m == 0 ? engine::Matrix4(pose(2) - g) : pose(m + 2);
          difference(j) += engine::binomial(p - 1, l) * (aRate * model.pseudoInertia[i]).cwiseProduct(load).sum();
        }
      }
    EXPECT_GT(difference.norm(), 1e-3);
    EXPECT_TRUE(relativelyNear(data.generalizedForce.col(p - 1) - data.energyGradient.col(p), difference, 1e-10))
        << "p = " << p;
  }
}

}  // namespace
}  // namespace appell
