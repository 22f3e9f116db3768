// Simulations of orders 1–3 (trajectory/simulation.hpp): a pendulum against the exact period
// (complete elliptic integral) and against the closed forms of the linear case; energy
// conservation; orders 1, 2 and 3 driven by the same physics give the same motion.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/forward_dynamics.hpp"
#include "model/urdf_loader.hpp"
#include "support/checks.hpp"
#include "support/robots.hpp"
#include "trajectory/simulation.hpp"

namespace appell {
namespace {

using trajectory::SimulatedMotion;
using trajectory::SimulationSpec;

constexpr double kMass = 2, kRadius = 0.4, kIzz = 0.5;  // pendulumUrdf: I about the axis

engine::Model pendulum(const Eigen::Vector3d& gravity) {
  engine::Model model = model::loadUrdf(test::pendulumUrdf(kMass, kRadius, kIzz));
  model.gravity = gravity;
  return model;
}

SimulationSpec spec(int order, double duration, Eigen::MatrixXd initial, std::shared_ptr<const trajectory::Trajectory> law = nullptr,
                    double tolerance = 1e-10) {
  SimulationSpec s;
  s.order = order;
  s.duration = duration;
  s.initial = std::move(initial);
  s.law = std::move(law);
  s.tolerance = tolerance;
  return s;
}

// Released from rest at θ0 under gravity g in its plane: I θ̈ = −m g r sin θ, period
// 4 √(I / (m g r)) K(sin(θ0/2)).
TEST(Simulation, APendulumSwingsWithTheExactPeriod) {
  const double g = 9.81, theta0 = 1.0;
  const engine::Model model = pendulum({g, 0, 0});  // at q = 0 the centre of mass points along +x, down
  const double period = 4 * std::sqrt(kIzz / (kMass * g * kRadius)) * std::comp_ellint_1(std::sin(theta0 / 2));
  Eigen::MatrixXd initial(1, 2);
  initial << theta0, 0;
  std::vector<double> times;
  for (int s = 0; s <= 20; ++s) times.push_back(period * s / 20);
  const SimulatedMotion motion(model, spec(1, period, initial), times, 2);
  EXPECT_NEAR(motion.derivatives(period, 1)(0, 0), theta0, 1e-8);
  EXPECT_NEAR(motion.derivatives(period, 1)(0, 1), 0, 1e-8);
  EXPECT_NEAR(motion.derivatives(times[10], 0)(0, 0), -theta0, 1e-8);
  EXPECT_NEAR(motion.derivatives(period, 2)(0, 2), -kMass * g * kRadius * std::sin(theta0) / kIzz, 1e-7);
  const trajectory::SimulationReport& report = motion.report();
  EXPECT_GT(report.steps, 10);
  EXPECT_LE(report.worstError, 1.0);
  EXPECT_LT(report.energyResidual, 1e-8 * report.energyScale);
  EXPECT_GT(report.energyScale, 1.0);
}

// Without gravity Q = I q̈: a constant torque rate gives q⃛ = τ̇/I, a constant second rate q⁗ = τ̈/I.
TEST(Simulation, ConstantRatesGiveTheClosedFormsOfTheLinearCase) {
  const engine::Model model = pendulum({0, 0, 0});
  const double T = 1.5;
  Eigen::MatrixXd initial2(1, 3), initial3(1, 4), rate(1, 1);
  initial2 << 0.2, -0.5, 1.0;
  initial3 << 0.2, -0.5, 1.0, 0.7;
  rate << 3.0;
  const auto law = std::make_shared<trajectory::TimePolynomial>(rate);
  const SimulatedMotion second(model, spec(2, T, initial2, law), {0.0, 0.7, T}, 4);
  const SimulatedMotion third(model, spec(3, T, initial3, law), {0.0, 0.7, T}, 5);
  for (double t : {0.7, T}) {
    const double q2 = 0.2 - 0.5 * t + 0.5 * t * t + rate(0) / kIzz * t * t * t / 6;
    const double q3 = 0.2 - 0.5 * t + 0.5 * t * t + 0.7 * t * t * t / 6 + rate(0) / kIzz * std::pow(t, 4) / 24;
    EXPECT_NEAR(second.derivatives(t, 0)(0, 0), q2, 1e-9);
    EXPECT_NEAR(second.derivatives(t, 3)(0, 3), rate(0) / kIzz, 1e-12);
    EXPECT_NEAR(second.derivatives(t, 4)(0, 4), 0, 1e-12);
    EXPECT_NEAR(third.derivatives(t, 0)(0, 0), q3, 1e-9);
    EXPECT_NEAR(third.derivatives(t, 4)(0, 4), rate(0) / kIzz, 1e-12);
  }
  ASSERT_EQ(second.report().initialForce.size(), 1u);
  EXPECT_NEAR(second.report().initialForce[0](0), kIzz * 1.0, 1e-12);  // τ(0) = I q̈(0)
  ASSERT_EQ(third.report().initialForce.size(), 2u);
  EXPECT_NEAR(third.report().initialForce[1](0), kIzz * 0.7, 1e-12);  // τ̇(0) = I q⃛(0)
}

TEST(Simulation, FreeMotionWithoutGravityKeepsItsKineticEnergy) {
  engine::Model model = model::loadUrdf(test::treeWithPrismaticUrdf());
  model.gravity.setZero();
  std::mt19937 rng(3);
  const Eigen::MatrixXd initial = test::randomState(model.dof, 1, rng, 1.0);
  const SimulatedMotion motion(model, spec(1, 2.0, initial, nullptr, 1e-11), {0.0, 1.0, 2.0}, 4);
  EXPECT_LT(motion.report().energyResidual, 1e-8 * motion.report().energyScale);
}

// Order 2 driven by τ̇(t), order 1 by τ(t) = τ(0) + ∫τ̇ and order 3 by τ̈ = d/dt τ̇, from the same
// initial state (the initial jerk is the one order 2 gives): the same motion.
class OrdersAgree : public ::testing::TestWithParam<int> {};

TEST_P(OrdersAgree, OnAChainAndOnATree) {
  engine::Model model = model::loadUrdf(GetParam() == 0 ? test::randomChainUrdf(5, 17) : test::treeWithPrismaticUrdf());
  model.gravity = {0.5, 0, -9.81};
  const int n = model.dof;
  std::mt19937 rng(4);
  Eigen::MatrixXd start = test::randomState(n, 2, rng, 0.5);  // q, q̇, q̈ at 0
  start.col(0) *= 0.2;  // within the tree's prismatic limits
  const Eigen::MatrixXd rate = test::randomState(n, 1, rng, 4.0);   // τ̇(t) = a + b t
  // τ(0) from the initial state, by order 2's own report; then τ(t) = τ(0) + a t + b t²/2.
  const double T = 0.8;
  const std::vector<double> times = {0.0, 0.2, 0.5, T};
  const SimulatedMotion second(model, spec(2, T, start, std::make_shared<trajectory::TimePolynomial>(rate)), times, 4);
  Eigen::MatrixXd torque(n, 3);
  torque << second.report().initialForce[0], rate.col(0), 0.5 * rate.col(1);
  const SimulatedMotion first(model, spec(1, T, start.leftCols(2), std::make_shared<trajectory::TimePolynomial>(torque)),
                              times, 4);
  Eigen::MatrixXd start3(n, 4);
  start3 << start, second.derivatives(0, 3).col(3);
  Eigen::MatrixXd secondRate(n, 1);
  secondRate << rate.col(1);
  const SimulatedMotion third(model, spec(3, T, start3, std::make_shared<trajectory::TimePolynomial>(secondRate)), times, 4);
  for (double t : times) {
    const Eigen::MatrixXd a = first.derivatives(t, 4), b = second.derivatives(t, 4), c = third.derivatives(t, 4);
    EXPECT_TRUE(test::relativelyNear(a.leftCols(3), b.leftCols(3), 1e-7)) << "t = " << t;
    EXPECT_TRUE(test::relativelyNear(c.leftCols(3), b.leftCols(3), 1e-7)) << "t = " << t;
    EXPECT_TRUE(test::relativelyNear(c.col(3), b.col(3), 1e-6)) << "t = " << t;
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, OrdersAgree, ::testing::Values(0, 1));

TEST(Simulation, AValuesLawReproducesARamp) {
  Eigen::VectorXd times(4);
  times << 0, 0.3, 0.7, 1.0;
  Eigen::MatrixXd values(2, 4);
  values << 1, 1.6, 2.4, 3.0,  // 1 + 2t
      -1, -1, -1, -1;
  const auto law = trajectory::interpolatingLaw(times, values);
  const Eigen::MatrixXd at = law->derivatives(0.55, 3);
  EXPECT_NEAR(at(0, 0), 2.1, 1e-12);
  EXPECT_NEAR(at(0, 1), 2.0, 1e-11);
  EXPECT_NEAR(at(1, 0), -1, 1e-12);
  EXPECT_NEAR(at(0, 2), 0, 1e-9);
}

TEST(Simulation, ABlowUpIsAnErrorWithItsTime) {
  const engine::Model model = pendulum({0, 0, 0});
  Eigen::MatrixXd initial(1, 2), torque(1, 3);
  initial << 0, 1;
  torque << 0, 0, 1e300;  // τ = 1e300 t²
  try {
    SimulatedMotion(model, spec(1, 1.0, initial, std::make_shared<trajectory::TimePolynomial>(torque)), {0.0, 1.0}, 4);
    FAIL() << "no error";
  } catch (const trajectory::SimulationError& e) {
    EXPECT_GT(e.time, 0);
    EXPECT_EQ(e.coordinate, 0);
  }
}

// Released at 1 rad the pendulum passes the bottom at 3.8 rad/s, above its 3 rad/s limit: the
// event is the first time its speed reaches 3 rad/s, before the bottom (a quarter period).
TEST(Simulation, ASpeedLimitEventIsWhereTheSpeedReachesTheLimit) {
  const double g = 9.81;
  const engine::Model model = pendulum({g, 0, 0});
  ASSERT_EQ(model.limits[0].velocity, 3.0);
  Eigen::MatrixXd initial(1, 2);
  initial << 1.0, 0;
  const SimulatedMotion motion(model, spec(1, 1.0, initial, nullptr, 1e-9), {0.0, 1.0}, 2);
  const trajectory::LimitEvent* speed = nullptr;
  for (const trajectory::LimitEvent& e : motion.report().events)
    if (e.kind == "velocity_limit") speed = &e;
  ASSERT_NE(speed, nullptr);
  const double quarterPeriod = std::sqrt(kIzz / (kMass * g * kRadius)) * std::comp_ellint_1(std::sin(0.5));
  EXPECT_LT(speed->time, quarterPeriod);
  const SimulatedMotion at(model, spec(1, 1.0, initial, nullptr, 1e-11), {speed->time}, 1);
  EXPECT_NEAR(std::abs(at.derivatives(speed->time, 1)(0, 1)), 3.0, 1e-6);
}

TEST(Simulation, LimitEventsGiveTheFirstCrossing) {
  const engine::Model model = pendulum({0, 0, 0});  // limits of pendulumUrdf: see robots.cpp
  Eigen::MatrixXd initial(1, 2);
  initial << 0, 1.0;  // q = t
  const SimulatedMotion motion(model, spec(1, 5.0, initial), {0.0, 5.0}, 2);
  const double upper = model.limits[0].upper;
  ASSERT_TRUE(std::isfinite(upper));
  ASSERT_LT(upper, 5.0);
  ASSERT_EQ(motion.report().events.size(), 1u);
  EXPECT_EQ(motion.report().events[0].kind, "position_limit");
  EXPECT_NEAR(motion.report().events[0].time, upper, 1e-8);
}

}  // namespace
}  // namespace appell
