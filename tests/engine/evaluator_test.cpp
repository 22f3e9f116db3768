// The production route (Evaluator: body-frame, principal axes, SIMD lanes) against the
// world-frame recursion of motionDerivatives + accelerationEnergies + generalizedForces,
// which the matrix and trace forms check in routes_test.cpp.
#include <gtest/gtest.h>

#include "engine/reference/acceleration_energy.hpp"
#include "engine/evaluator.hpp"
#include "engine/reference/generalized_forces.hpp"
#include "engine/reference/motion_derivatives.hpp"
#include "model/urdf_loader.hpp"
#include "support/bundled_catalog.hpp"
#include "support/checks.hpp"
#include "support/robots.hpp"

namespace appell {
namespace {

using test::relativelyNear;
constexpr double kTolerance = 1e-10;

struct Robot {
  const char* name;
  engine::Model model;
};
void PrintTo(const Robot& r, std::ostream* os) { *os << r.name; }

std::vector<Robot> robots() {
  return {{"sixAxisArmWithTool", model::loadUrdf(test::sixAxisArmUrdf())},
          {"treeWithPrismatic", model::loadUrdf(test::treeWithPrismaticUrdf())},
          {"randomChain7", model::loadUrdf(test::randomChainUrdf(7, 5))},
          {"fanuc", *test::bundledCatalog().model("fanuc_lrmate200ic5h")}};
}

// Checks one evaluator result against the world-frame recursion for the same state.
void expectSameAsRecursion(const engine::Model& model, const Eigen::MatrixXd& qk, const engine::SampleResult& r,
                           int maxOrder, int forceOrder) {
  engine::Data data(model, static_cast<int>(qk.cols()) - 1);
  engine::motionDerivatives(model, data, qk);
  engine::accelerationEnergies(model, data, qk, maxOrder);
  engine::generalizedForces(model, data, forceOrder);
  for (int p = 0; p <= maxOrder; ++p) {
    SCOPED_TRACE("p = " + std::to_string(p));
    EXPECT_GT(data.energy(p), 1e-3);
    EXPECT_TRUE(relativelyNear(r.energy(p), data.energy(p), kTolerance));
    EXPECT_TRUE(relativelyNear(r.energyHighest(p), data.energyHighest(p), kTolerance));
    EXPECT_TRUE(relativelyNear(r.bodyEnergy.col(p), data.bodyEnergy.col(p), kTolerance));
    EXPECT_TRUE(relativelyNear(r.energyGradient.col(p), data.energyGradient.col(p), kTolerance));
  }
  for (int k = 0; k <= forceOrder; ++k) {
    SCOPED_TRACE("force order " + std::to_string(k));
    EXPECT_GT(data.generalizedForce.col(k).norm(), 1e-3);
    EXPECT_TRUE(relativelyNear(r.generalizedForce.col(k), data.generalizedForce.col(k), kTolerance));
  }
}

class EvaluatorRoute : public ::testing::TestWithParam<Robot> {};

TEST_P(EvaluatorRoute, OneSampleMatchesTheRecursion) {
  const engine::Model& model = GetParam().model;
  engine::Evaluator evaluator(model, 3);
  ASSERT_EQ(evaluator.derivativeOrder(), 4);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::MatrixXd qk = test::randomState(model.nq, 4, rng, 1.5);
    evaluator.evaluate(qk);
    expectSameAsRecursion(model, qk, evaluator.result(0), 3, 2);
  }
}

TEST_P(EvaluatorRoute, LanesMatchOneSampleAtATime) {
  const engine::Model& model = GetParam().model;
  engine::Evaluator evaluator(model, 3);
  std::mt19937 rng(8);
  for (int count = 1; count <= engine::kLanes; ++count) {
    std::vector<Eigen::MatrixXd> qk;
    for (int s = 0; s < count; ++s) qk.push_back(test::randomState(model.nq, 4, rng, 1.5));
    evaluator.evaluateLanes(qk.data(), count);
    std::vector<engine::SampleResult> batch;
    for (int s = 0; s < count; ++s) batch.push_back(evaluator.result(s));
    for (int s = 0; s < count; ++s) {
      SCOPED_TRACE("sample " + std::to_string(s) + " of " + std::to_string(count));
      evaluator.evaluate(qk[s]);
      EXPECT_TRUE(relativelyNear(batch[s].energy, evaluator.result(0).energy, 1e-13));
      EXPECT_TRUE(relativelyNear(batch[s].energyHighest, evaluator.result(0).energyHighest, 1e-13));
      EXPECT_TRUE(relativelyNear(batch[s].bodyEnergy, evaluator.result(0).bodyEnergy, 1e-13));
      EXPECT_TRUE(relativelyNear(batch[s].energyGradient, evaluator.result(0).energyGradient, 1e-13));
      EXPECT_TRUE(relativelyNear(batch[s].generalizedForce, evaluator.result(0).generalizedForce, 1e-13));
    }
  }
}

// Accelerometers against the world-frame recursion: (c̈ + R̈ (p − c_body) − g)·(R a), body frame p, a.
TEST_P(EvaluatorRoute, AccelerometersReadWhatTheRecursionGives) {
  const engine::Model& model = GetParam().model;
  std::mt19937 rng(10);
  std::uniform_real_distribution<double> unit(-1, 1);
  const auto randomVector = [&] { return Eigen::Vector3d(unit(rng), unit(rng), unit(rng)); };
  const int last = model.nq - 1;
  const std::vector<engine::Accelerometer> sensors = {{last, randomVector(), randomVector(), true},
                                                      {0, randomVector(), randomVector(), false},
                                                      {last, randomVector(), randomVector(), false},
                                                      {last / 2, randomVector(), randomVector(), true}};
  for (const auto& [energyOrder, forceOrder] : {std::pair{0, 0}, std::pair{3, 2}}) {
    engine::Evaluator evaluator(model, energyOrder, forceOrder, {.accelerometers = sensors});
    const int order = evaluator.derivativeOrder();
    std::vector<Eigen::MatrixXd> qk;
    for (int s = 0; s < engine::kLanes; ++s) qk.push_back(test::randomState(model.nq, order, rng, 1.5));
    evaluator.evaluateLanes(qk.data(), engine::kLanes);
    std::vector<Eigen::VectorXd> lanes;
    for (int s = 0; s < engine::kLanes; ++s) lanes.push_back(evaluator.result(s).accelerometer);
    for (int s = 0; s < engine::kLanes; ++s) {
      engine::Data data(model, order);
      engine::motionDerivatives(model, data, qk[s]);
      evaluator.evaluate(qk[s]);
      for (std::size_t k = 0; k < sensors.size(); ++k) {
        const engine::Accelerometer& a = sensors[k];
        Eigen::Vector3d acceleration = data.comDerivative[a.body][2] +
                                       data.rotationDerivative[a.body][2] * (a.point - model.body[a.body].com);
        if (a.gravity) acceleration -= model.gravity;
        const double expected = acceleration.dot(data.rotationDerivative[a.body][0] * a.axis.normalized());
        SCOPED_TRACE("orders " + std::to_string(energyOrder) + ", sample " + std::to_string(s) + ", sensor " + std::to_string(k));
        EXPECT_TRUE(relativelyNear(evaluator.result(0).accelerometer(k), expected, kTolerance));
        EXPECT_TRUE(relativelyNear(lanes[s](k), expected, kTolerance));
      }
    }
  }
  EXPECT_THROW(engine::Evaluator(model, 0, 0, {.accelerometers = {{model.nq, {0, 0, 0}, {0, 0, 1}, true}}}), std::invalid_argument);
  EXPECT_THROW(engine::Evaluator(model, 0, 0, {.accelerometers = {{0, {0, 0, 0}, {0, 0, 0}, true}}}), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(Robots, EvaluatorRoute, ::testing::ValuesIn(robots()),
                         [](const auto& info) { return std::string(info.param.name); });

// Orders beyond the paper's, and force derivatives beyond the second.
TEST(EvaluatorOrders, EnergiesToOrderSixAndForcesToOrderFour) {
  const engine::Model model = model::loadUrdf(test::randomChainUrdf(5, 11));
  engine::Evaluator evaluator(model, 6, 4);
  ASSERT_EQ(evaluator.derivativeOrder(), 7);
  std::mt19937 rng(9);
  const Eigen::MatrixXd qk = test::randomState(model.nq, 7, rng, 1.0);
  evaluator.evaluate(qk);
  expectSameAsRecursion(model, qk, evaluator.result(0), 6, 4);
}

// A model compiles for the evaluator once: copies that change gravity share that, a payload
// compiles anew; both evaluate as the recursion does.
TEST(EvaluatorLayout, GravityCopiesShareTheCompiledModelAndPayloadsRecompile) {
  const engine::Model model = model::loadUrdf(test::sixAxisArmUrdf());
  ASSERT_NE(model.evaluatorLayout, nullptr);
  engine::Model moon = model;
  moon.gravity = {0.3, -0.2, -1.62};
  EXPECT_EQ(moon.evaluatorLayout, model.evaluatorLayout);
  engine::Model loaded = model;
  engine::MassProperties payload;
  payload.mass = 2.0;
  payload.com = {0.01, 0.02, 0.05};
  payload.inertia = Eigen::Vector3d(0.003, 0.004, 0.002).asDiagonal();
  engine::attachPayload(loaded, loaded.nq - 1, payload);
  EXPECT_NE(loaded.evaluatorLayout, model.evaluatorLayout);
  std::mt19937 rng(12);
  for (const engine::Model* m : {&moon, &loaded}) {
    engine::Evaluator evaluator(*m, 3);
    const Eigen::MatrixXd qk = test::randomState(m->nq, 4, rng, 1.5);
    evaluator.evaluate(qk);
    expectSameAsRecursion(*m, qk, evaluator.result(0), 3, 2);
  }
}

TEST(EvaluatorInput, WrongShapesAreRejected) {
  const engine::Model model = model::loadUrdf(test::sixAxisArmUrdf());
  engine::Evaluator evaluator(model, 3);
  EXPECT_THROW(evaluator.evaluate(Eigen::MatrixXd::Zero(6, 4)), std::invalid_argument);
  EXPECT_THROW(evaluator.evaluate(Eigen::MatrixXd::Zero(5, 5)), std::invalid_argument);
  const Eigen::MatrixXd qk = Eigen::MatrixXd::Zero(6, 5);
  EXPECT_THROW(evaluator.evaluateLanes(&qk, 0), std::invalid_argument);
  EXPECT_THROW(evaluator.evaluateLanes(&qk, engine::kLanes + 1), std::invalid_argument);
  EXPECT_THROW(engine::Evaluator(model, -1), std::invalid_argument);
}

}  // namespace
}  // namespace appell
