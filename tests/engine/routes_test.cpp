// The three routes to the energies agree (DESIGN.md): the paper's matrix form (MATH.md §6),
// the trace form over Faà di Bruno sums (§3) and the O(n) recursion (§3, §9).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "engine/reference/acceleration_energy.hpp"
#include "engine/reference/generalized_forces.hpp"
#include "engine/reference/matrix_form.hpp"
#include "engine/reference/trace_form.hpp"
#include "model/urdf_loader.hpp"
#include "support/checks.hpp"
#include "support/robots.hpp"

namespace appell {
namespace {

using test::relativelyNear;
constexpr double kTolerance = 1e-10;

struct Robot {
  const char* name;
  std::string urdf;
};
void PrintTo(const Robot& r, std::ostream* os) { *os << r.name; }

class ThreeRoutes : public ::testing::TestWithParam<Robot> {};

TEST_P(ThreeRoutes, AgreeOnEnergiesHighestPartsAndGradients) {
  const engine::Model model = model::loadUrdf(GetParam().urdf);
  engine::Data data(model);
  std::mt19937 rng(42);
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::MatrixXd qk = test::randomState(model.nq, 4, rng, 1.5);
    engine::motionDerivatives(model, data, qk);
    engine::accelerationEnergies(model, data, qk, 3);
    const engine::MatrixFormEnergies matrix =
        engine::matrixFormEnergies(engine::matrixFormTensors(model, data, qk.col(0)), qk);
    for (int p = 0; p <= 3; ++p) {
      SCOPED_TRACE("p = " + std::to_string(p));
      const engine::TraceFormEnergy trace = engine::traceFormEnergy(model, data, qk, p);
      EXPECT_GT(trace.energy, 1e-3);
      EXPECT_TRUE(relativelyNear(data.energy(p), trace.energy, kTolerance));
      EXPECT_TRUE(relativelyNear(data.bodyEnergy.col(p), trace.bodyEnergy, kTolerance));
      EXPECT_TRUE(relativelyNear(data.energyHighest(p), trace.highest, kTolerance));
      EXPECT_TRUE(relativelyNear(data.energyGradient.col(p), trace.gradient, kTolerance));
      EXPECT_TRUE(relativelyNear(data.energyHighest(p), matrix.highest[p], kTolerance));
      EXPECT_TRUE(relativelyNear(data.energyGradient.col(p), matrix.gradient.col(p), kTolerance));
      if (p <= 2) {
        EXPECT_TRUE(relativelyNear(data.energy(p), matrix.energy[p], kTolerance));
      }
      EXPECT_TRUE(relativelyNear(data.bodyEnergy.col(p).sum(), data.energy(p), 1e-14));
    }
  }
}

TEST_P(ThreeRoutes, AgreeOnGeneralizedForces) {
  const engine::Model model = model::loadUrdf(GetParam().urdf);
  engine::Data data(model);
  std::mt19937 rng(43);
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::MatrixXd qk = test::randomState(model.nq, 4, rng, 1.5);
    engine::motionDerivatives(model, data, qk);
    engine::generalizedForces(model, data, 2);
    EXPECT_TRUE(relativelyNear(data.generalizedForce.col(0), engine::traceFormGeneralizedForce(model, data, qk),
                               kTolerance));
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, ThreeRoutes,
                         ::testing::Values(Robot{"sixAxisArmWithTool", test::sixAxisArmUrdf()},
                                           Robot{"treeWithPrismatic", test::treeWithPrismaticUrdf()},
                                           Robot{"randomChain7", test::randomChainUrdf(7, 5)}),
                         [](const auto& info) { return std::string(info.param.name); });

// Orders beyond the paper's: the recursion against the trace form, p = 4..6.
TEST(HigherOrders, RecursionMatchesTheTraceFormUpToOrderSix) {
  const engine::Model model = model::loadUrdf(test::randomChainUrdf(3, 9));
  engine::Data data(model);
  std::mt19937 rng(44);
  const Eigen::MatrixXd qk = test::randomState(model.nq, 7, rng, 1.0);
  engine::motionDerivatives(model, data, qk);
  engine::accelerationEnergies(model, data, qk, 6);
  for (int p = 4; p <= 6; ++p) {
    SCOPED_TRACE("p = " + std::to_string(p));
    const engine::TraceFormEnergy trace = engine::traceFormEnergy(model, data, qk, p);
    EXPECT_TRUE(relativelyNear(data.energy(p), trace.energy, kTolerance));
    EXPECT_TRUE(relativelyNear(data.energyHighest(p), trace.highest, kTolerance));
    EXPECT_TRUE(relativelyNear(data.energyGradient.col(p), trace.gradient, kTolerance));
  }
}

// At rest (q̇ = 0) E^(0) vanishes and E^(1) = ½ q̈ᵀ M q̈, M positive definite.
TEST(EnergyStructure, QuadraticFormsInTheMassMatrix) {
  const engine::Model model = model::loadUrdf(test::sixAxisArmUrdf());
  engine::Data data(model);
  std::mt19937 rng(45);
  Eigen::MatrixXd qk = test::randomState(model.nq, 4, rng, 1.0);
  qk.col(1).setZero();
  engine::motionDerivatives(model, data, qk);
  engine::accelerationEnergies(model, data, qk, 3);
  const Eigen::MatrixXd m = engine::matrixFormTensors(model, data, qk.col(0)).M;
  EXPECT_TRUE(relativelyNear(data.energy(1), 0.5 * qk.col(2).dot(m * qk.col(2)), 1e-12));
  EXPECT_TRUE(relativelyNear(data.energy(0), 0.0, 1e-14));
  EXPECT_GT(m.selfadjointView<Eigen::Lower>().ldlt().vectorD().minCoeff(), 0.0);
}

}  // namespace
}  // namespace appell
