// Differential matrices of orders 1..4 against central finite differences, and their symmetry.
#include <gtest/gtest.h>

#include <algorithm>

#include "engine/differential_matrix.hpp"
#include "engine/forward_kinematics.hpp"
#include "model/urdf_loader.hpp"
#include "support/checks.hpp"
#include "support/robots.hpp"

namespace appell {
namespace {

using engine::Matrix4;

Matrix4 at(const engine::Model& model, const Eigen::VectorXd& q, int body, const std::vector<int>& joints) {
  engine::Data data(model);
  engine::forwardKinematics(model, data, q);
  return engine::differentialMatrix(model, data, body, joints);
}

// Every index tuple up to `order`: ∂/∂q_j of the order-(m−1) matrix, by central differences of
// the engine's own order-(m−1) matrix, must equal the order-m matrix (order 1: of T_i itself).
void checkAgainstFiniteDifferences(const engine::Model& model, unsigned seed) {
  std::mt19937 rng(seed);
  const Eigen::VectorXd q = test::randomState(model.nq, 0, rng, 1.5).col(0);
  const double h = 1e-6;
  std::uniform_int_distribution<int> joint(0, model.nq - 1);
  for (int body = 0; body < model.nq; ++body)
    for (int order = 1; order <= 4; ++order)
      for (int trial = 0; trial < 6; ++trial) {
        std::vector<int> lower(order - 1);
        for (int& j : lower) j = joint(rng);
        const int j = joint(rng);
        Eigen::VectorXd qp = q, qm = q;
        qp(j) += h;
        qm(j) -= h;
        const Matrix4 fd = (at(model, qp, body, lower) - at(model, qm, body, lower)) / (2 * h);
        std::vector<int> all = lower;
        all.push_back(j);
        EXPECT_TRUE(test::relativelyNear(at(model, q, body, all), fd, 1e-8))
            << "body " << body << ", order " << order;
      }
}

TEST(DifferentialMatrix, MatchesFiniteDifferencesOnARandomChain) {
  checkAgainstFiniteDifferences(model::loadUrdf(test::randomChainUrdf(7, 11)), 1);
}

TEST(DifferentialMatrix, MatchesFiniteDifferencesOnATreeWithAPrismaticJoint) {
  checkAgainstFiniteDifferences(model::loadUrdf(test::treeWithPrismaticUrdf()), 2);
}

TEST(DifferentialMatrix, IsSymmetricInItsIndices) {
  const engine::Model model = model::loadUrdf(test::randomChainUrdf(7, 12));
  engine::Data data(model);
  std::mt19937 rng(3);
  engine::forwardKinematics(model, data, test::randomState(model.nq, 0, rng).col(0));
  std::vector<int> joints = {5, 1, 3, 1};
  std::sort(joints.begin(), joints.end());
  const Matrix4 reference = engine::differentialMatrix(model, data, 6, joints);
  EXPECT_GT(reference.norm(), 1e-3);
  do {
    EXPECT_TRUE(test::relativelyNear(engine::differentialMatrix(model, data, 6, joints), reference, 1e-14));
  } while (std::next_permutation(joints.begin(), joints.end()));
}

TEST(DifferentialMatrix, VanishesForJointsThatDoNotMoveTheBody) {
  const engine::Model model = model::loadUrdf(test::treeWithPrismaticUrdf());
  engine::Data data(model);
  engine::forwardKinematics(model, data, Eigen::VectorXd::Constant(model.nq, 0.3));
  // Body of right_elbow (user index 4) is not moved by left_shoulder (user index 1).
  int elbow = -1, leftShoulder = -1;
  for (int i = 0; i < model.nq; ++i) {
    if (model.jointNames[i] == "right_elbow") elbow = i;
    if (model.jointNames[i] == "left_shoulder") leftShoulder = i;
  }
  ASSERT_GE(elbow, 0);
  ASSERT_GE(leftShoulder, 0);
  const int one[] = {leftShoulder};
  EXPECT_EQ(engine::differentialMatrix(model, data, elbow, one), Matrix4::Zero());
  const int ancestors[] = {0, elbow};  // torso_joint and the elbow itself
  EXPECT_GT(engine::differentialMatrix(model, data, elbow, ancestors).norm(), 1e-6);
}

}  // namespace
}  // namespace appell
