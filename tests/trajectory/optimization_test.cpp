// Motion design (trajectory/optimization.hpp): a small move of a pendulum becomes the
// minimum-jerk polynomial (Flash & Hogan 1985); gradients against central differences of the
// objective and of the limits; optimality under random perturbations; limits at a dense grid;
// vias and ends kept.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/evaluator.hpp"
#include "model/urdf_loader.hpp"
#include "support/bundled_catalog.hpp"
#include "support/checks.hpp"
#include "support/robots.hpp"
#include "trajectory/optimization.hpp"
#include "trajectory/polynomial.hpp"
#include "trajectory/spline.hpp"

namespace appell {
namespace {

using trajectory::MotionObjective;
using trajectory::OptimizationSpec;
using trajectory::PiecewiseShape;
using trajectory::PolynomialMove;

OptimizationSpec specFor(MotionObjective objective, int hold, int knots = 4) {
  OptimizationSpec spec;
  spec.objective = objective;
  spec.hold = hold;
  spec.knots = knots;
  return spec;
}

const MotionObjective kEnergy2{MotionObjective::Kind::kEnergy, 2};

// The seed's move at 1.0 s: FANUC joint 3 from 0 to π, degree 5.
PolynomialMove seedMove() {
  Eigen::VectorXd goal = Eigen::VectorXd::Zero(5);
  goal(2) = M_PI;
  return PolynomialMove::restToRest(5, 1.0, Eigen::VectorXd::Zero(5), goal);
}

const engine::Model& fanuc() { return *test::bundledCatalog().model("fanuc_lrmate200ic5h"); }

// q^(0 … orders) of two moves agree at t, each order to 1e-10 of its largest value over `scale`.
::testing::AssertionResult sameDerivatives(const trajectory::Trajectory& a, const trajectory::Trajectory& b, double t, int orders,
                                           const trajectory::Trajectory& scale) {
  const Eigen::MatrixXd da = a.derivatives(t, orders), db = b.derivatives(t, orders);
  for (int k = 0; k <= orders; ++k) {
    double peak = 0;
    for (int s = 0; s <= 200; ++s)
      peak = std::max(peak, scale.derivatives(scale.endTime() * s / 200, orders).col(k).cwiseAbs().maxCoeff());
    const double difference = (da.col(k) - db.col(k)).cwiseAbs().maxCoeff();
    if (difference > 1e-10 * peak)
      return ::testing::AssertionFailure() << "q^(" << k << ") differs by " << difference << " at t = " << t << " (largest " << peak << ")";
  }
  return ::testing::AssertionSuccess();
}

// About a vertical axis gravity does no work: E^(2) = ½ I (q⃛² − 2 q̇³ q⃛ + 9 q̇² q̈² + q̇⁶)
// (MATH.md §8) → ½ I q⃛² for small moves, whose minimizer with q, q̇, q̈ held at both ends is
// the degree-5 polynomial.
TEST(MotionDesign, ASmallPendulumMoveBecomesTheMinimumJerkPolynomial) {
  const double mass = 2, radius = 0.4, izz = 0.5, amplitude = 1e-4, T = 1;
  const engine::Model model = model::loadUrdf(test::pendulumUrdf(mass, radius, izz));
  const PolynomialMove start = PolynomialMove::restToRest(7, T, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, amplitude));
  OptimizationSpec spec = specFor(kEnergy2, 2);
  spec.tolerance = 1e-15;
  const trajectory::OptimizedMotion result = trajectory::optimizeMotion(model, start, {7, {}}, spec);
  EXPECT_EQ(result.report.status, "converged");
  const PolynomialMove minimumJerk = PolynomialMove::restToRest(5, T, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, amplitude));
  for (int s = 0; s <= 100; ++s) {
    const double t = T * s / 100;
    EXPECT_NEAR(result.motion->derivatives(t, 0)(0, 0), minimumJerk.derivatives(t, 0)(0, 0), 1e-6 * amplitude) << t;
  }
  // ∫ ½ I q⃛² dt of the quintic: ½ I A² · 720 / T⁵, since ∫₀¹ (σ‴)² ds = ∫₀¹ (60 − 360 s + 360 s²)² ds = 720.
  const double quintic = 0.5 * izz * amplitude * amplitude * 720 / std::pow(T, 5);
  EXPECT_NEAR(result.report.objectiveEnd, quintic, 1e-6 * quintic);
  EXPECT_GT(result.report.objectiveStart, 1.5 * quintic);
}

// The number of variables of a design (dof × free control points per joint).
int variablesOf(const engine::Model& model, const trajectory::Trajectory& base, const PiecewiseShape& shape, OptimizationSpec spec) {
  spec.maxEvaluations = 0;
  return trajectory::optimizeMotion(model, base, shape, spec).report.variables;
}

// J and every constraint at z ± h e_i, against the gradients the optimizer is given.
void expectGradientsMatchCentralDifferences(const engine::Model& model, const trajectory::Trajectory& base,
                                            const PiecewiseShape& shape, const OptimizationSpec& spec, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  const int n = variablesOf(model, base, shape, spec);
  Eigen::VectorXd z(n);
  for (int i = 0; i < n; ++i) z(i) = u(rng);
  const trajectory::DesignEvaluation at = trajectory::evaluateDesign(model, base, shape, spec, z);
  ASSERT_EQ(at.gradient.size(), n);
  const double h = 1e-5;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd up = z, down = z;
    up(i) += h;
    down(i) -= h;
    const trajectory::DesignEvaluation plus = trajectory::evaluateDesign(model, base, shape, spec, up);
    const trajectory::DesignEvaluation minus = trajectory::evaluateDesign(model, base, shape, spec, down);
    const double difference = (plus.objective - minus.objective) / (2 * h);
    EXPECT_NEAR(at.gradient(i), difference, 1e-6 * at.gradient.cwiseAbs().maxCoeff()) << "variable " << i;
    if (at.constraints.size() == 0) continue;
    const Eigen::VectorXd constraintDifference = (plus.constraints - minus.constraints) / (2 * h);
    EXPECT_TRUE(test::relativelyNear(at.constraintGradients.col(i), constraintDifference, 1e-6)) << "variable " << i;
  }
}

TEST(MotionDesign, GradientsOfEveryObjectiveMatchCentralDifferences) {
  const PolynomialMove seed = seedMove();
  for (const MotionObjective& objective :
       {MotionObjective{MotionObjective::Kind::kEnergy, 1}, kEnergy2, MotionObjective{MotionObjective::Kind::kEnergy, 3},
        MotionObjective{MotionObjective::Kind::kTorqueChange, 0}, MotionObjective{MotionObjective::Kind::kTorque, 0}}) {
    SCOPED_TRACE(objective.highestDerivative());
    expectGradientsMatchCentralDifferences(fanuc(), seed, {5, {}}, specFor(objective, 2, 2), 11);
  }
}

TEST(MotionDesign, GradientsOfTheLimitsMatchCentralDifferencesOnAChainWithMimics) {
  const engine::Model model = model::loadUrdf(test::mimicChainUrdf(true));
  ASSERT_EQ(model.dof, 3);
  Eigen::VectorXd goal(3);
  goal << 0.8, -0.5, 1.1;
  const PolynomialMove move = PolynomialMove::restToRest(7, 0.8, Eigen::VectorXd::Zero(3), goal);
  OptimizationSpec spec = specFor({MotionObjective::Kind::kTorqueChange, 0}, 3, 3);
  spec.limits.velocity = true;
  spec.limits.force = {1.0, std::nullopt, 2.0};
  spec.limits.forceRate = {std::nullopt, 10.0, 20.0};
  expectGradientsMatchCentralDifferences(model, move, {7, {}}, spec, 5);
}

// J of a B-spline move by the design's own quadrature (no optimization).
double objectiveOf(const engine::Model& model, const trajectory::BSpline& move, OptimizationSpec spec) {
  spec.maxEvaluations = 0;
  return trajectory::optimizeMotion(model, move, {move.degree(), move.breakpoints()}, spec).report.objectiveStart;
}

// The optimum: no random change of the free control points (those the ends do not fix) lowers
// J, and the returned objective is the replayed move's.
void expectOptimal(const engine::Model& model, const trajectory::OptimizedMotion& result, const OptimizationSpec& spec,
                   double size, unsigned seed) {
  const trajectory::BSpline& move = *result.motion;
  const double J = objectiveOf(model, move, spec);
  EXPECT_NEAR(J, result.report.objectiveEnd, 1e-12 * J);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-size, size);
  const int m = static_cast<int>(move.controlPoints().cols());
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::MatrixXd points = move.controlPoints();
    for (int i = spec.hold + 1; i < m - spec.hold - 1; ++i)
      for (int j = 0; j < points.rows(); ++j) points(j, i) += u(rng);
    const trajectory::BSpline changed(move.degree(), move.knots(), points);
    EXPECT_GT(objectiveOf(model, changed, spec), J) << "trial " << trial;
  }
}

TEST(MotionDesign, TheSeedMoveAtOneSecondIsOptimalForEnergy2) {
  const PolynomialMove seed = seedMove();
  OptimizationSpec spec = specFor(kEnergy2, 2);
  spec.tolerance = 1e-12;
  const trajectory::OptimizedMotion result = trajectory::optimizeMotion(fanuc(), seed, {5, {}}, spec);
  EXPECT_EQ(result.report.status, "converged");
  EXPECT_LT(result.report.objectiveEnd, 0.7 * result.report.objectiveStart);
  EXPECT_EQ(result.report.variables, 5 * 6);  // degree 7, 4 knots: 12 control points, 3 held at each end
  expectOptimal(fanuc(), result, spec, 1e-2, 1);
  // The ends are the seed's, to the held order.
  for (double t : {0.0, 1.0}) EXPECT_TRUE(sameDerivatives(*result.motion, seed, t, 2, seed));
}

TEST(MotionDesign, ARandomChainIsOptimalForTorqueChange) {
  const engine::Model model = model::loadUrdf(test::randomChainUrdf(6, 21));
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd start(6), goal(6);
  for (int i = 0; i < 6; ++i) start(i) = 0.3 * u(rng), goal(i) = u(rng);
  start(2) = 0.05, goal(2) = 0.2;  // j3 is prismatic (m)
  const PolynomialMove move = PolynomialMove::restToRest(5, 1.5, start, goal);
  OptimizationSpec spec = specFor({MotionObjective::Kind::kTorqueChange, 0}, 2, 3);
  spec.tolerance = 1e-12;
  const trajectory::OptimizedMotion result = trajectory::optimizeMotion(model, move, {5, {}}, spec);
  EXPECT_EQ(result.report.status, "converged");
  EXPECT_LT(result.report.objectiveEnd, result.report.objectiveStart);
  expectOptimal(model, result, spec, 1e-2, 3);
}

// Every limit at 2001 times of the returned move, by the evaluator directly.
void expectWithinLimits(const engine::Model& model, const trajectory::Trajectory& move, const trajectory::MotionLimits& limits) {
  engine::Evaluator evaluator(model, 0, 1);
  Eigen::MatrixXd qk(model.nq, evaluator.derivativeOrder() + 1);
  std::vector<engine::JointLimits> jointLimits(model.dof);
  engine::toCoordinateOrder(model, model.limits, jointLimits);
  for (int s = 0; s <= 2000; ++s) {
    const double t = move.endTime() * s / 2000;
    const Eigen::MatrixXd u = move.derivatives(t, evaluator.derivativeOrder());
    for (int k = 0; k < u.cols(); ++k) engine::toJointValues(model, Eigen::VectorXd(u.col(k)), k, qk.col(k));
    evaluator.evaluate(qk);
    const Eigen::VectorXd force = engine::toCoordinateForces(model, evaluator.result(0).generalizedForce.col(0));
    const Eigen::VectorXd rate = engine::toCoordinateForces(model, evaluator.result(0).generalizedForce.col(1));
    for (int c = 0; c < model.dof; ++c) {
      if (limits.position) {  // to SLSQP's tolerance, 1e-9 of the range
        const double tolerance = 1e-9 * (jointLimits[c].upper - jointLimits[c].lower);
        EXPECT_GE(u(c, 0), jointLimits[c].lower - tolerance) << "position of " << c << " at " << t;
        EXPECT_LE(u(c, 0), jointLimits[c].upper + tolerance) << "position of " << c << " at " << t;
      }
      if (limits.velocity) {
        EXPECT_LE(std::abs(u(c, 1)), jointLimits[c].velocity) << "speed of " << c << " at " << t;
      }
      if (!limits.force.empty() && limits.force[c]) {
        EXPECT_LE(std::abs(force(c)), *limits.force[c]) << "force of " << c << " at " << t;
      }
      if (!limits.forceRate.empty() && limits.forceRate[c]) {
        EXPECT_LE(std::abs(rate(c)), *limits.forceRate[c]) << "rate of " << c << " at " << t;
      }
    }
  }
}

TEST(MotionDesign, LimitsHoldOnADenseGridAndSomeAreActive) {
  const PolynomialMove seed = seedMove();
  OptimizationSpec spec = specFor(kEnergy2, 2);
  spec.limits.velocity = true;
  spec.limits.force = {std::nullopt, 11.0, 9.0, std::nullopt, std::nullopt};  // the unlimited optimum reaches 12.0 and 10.4
  spec.limits.forceRate = {std::nullopt, std::nullopt, 70.0, std::nullopt, std::nullopt};  // and 79
  const trajectory::OptimizedMotion result = trajectory::optimizeMotion(fanuc(), seed, {5, {}}, spec);
  EXPECT_EQ(result.report.status, "converged");
  EXPECT_FALSE(result.report.worstViolation.has_value());
  EXPECT_FALSE(result.report.activeLimits.empty());
  for (const trajectory::LimitValue& l : result.report.activeLimits) {
    EXPECT_LE(std::abs(l.value), l.limit);
    EXPECT_GE(std::abs(l.value), (1 - 1e-4) * l.limit);
  }
  EXPECT_LT(result.report.objectiveEnd, result.report.objectiveStart);
  expectWithinLimits(fanuc(), *result.motion, spec.limits);
}

TEST(MotionDesign, TorqueLimitsOnARandomChainHoldOnADenseGrid) {
  const engine::Model model = model::loadUrdf(test::randomChainUrdf(5, 8));
  Eigen::VectorXd goal(5);
  goal << 0.9, -0.6, 0.15, 0.7, -0.4;  // j3 prismatic (m)
  const PolynomialMove move = PolynomialMove::restToRest(5, 0.8, Eigen::VectorXd::Zero(5), goal);
  const trajectory::OptimizedMotion free = trajectory::optimizeMotion(model, move, {5, {}}, specFor(kEnergy2, 2));
  // 90 % of the unlimited optimum's largest |Q| on joints 1 and 2, away from the held ends.
  engine::Evaluator evaluator(model, 0, 0);
  Eigen::Vector2d peak = Eigen::Vector2d::Zero();
  for (int s = 1; s < 400; ++s) {
    const Eigen::MatrixXd u = free.motion->derivatives(0.8 * s / 400, evaluator.derivativeOrder());
    evaluator.evaluate(u);  // no mimics: coordinates are joints
    peak = peak.cwiseMax(evaluator.result(0).generalizedForce.col(0).head(2).cwiseAbs());
  }
  OptimizationSpec spec = specFor(kEnergy2, 2);
  spec.limits.force = {0.9 * peak(0), 0.9 * peak(1), std::nullopt, std::nullopt, std::nullopt};
  const trajectory::OptimizedMotion limited = trajectory::optimizeMotion(model, move, {5, {}}, spec);
  if (limited.report.status != "infeasible") {
    EXPECT_EQ(limited.report.status, "converged");
    EXPECT_FALSE(limited.report.activeLimits.empty());
    EXPECT_GE(limited.report.objectiveEnd, free.report.objectiveEnd);
    expectWithinLimits(model, *limited.motion, spec.limits);
  } else {
    ADD_FAILURE() << "infeasible: " << limited.report.worstViolation->joint;
  }
}

TEST(MotionDesign, AnImpossibleTorqueLimitIsInfeasibleWithItsWorstViolation) {
  const PolynomialMove seed = seedMove();
  OptimizationSpec spec = specFor(kEnergy2, 2);
  spec.limits.force = {std::nullopt, 5.0, std::nullopt, std::nullopt, std::nullopt};  // gravity alone needs more
  const trajectory::OptimizedMotion result = trajectory::optimizeMotion(fanuc(), seed, {5, {}}, spec);
  EXPECT_EQ(result.report.status, "infeasible");
  EXPECT_FALSE(result.report.limitsMetOnce);
  EXPECT_EQ(result.report.evaluations, 1);  // the held ends (q, q̇, q̈) fix Q there: nothing to solve
  ASSERT_TRUE(result.report.worstViolation.has_value());
  EXPECT_EQ(result.report.worstViolation->joint, "joint_2");
  EXPECT_EQ(result.report.worstViolation->kind, "generalized_force");
  EXPECT_GT(std::abs(result.report.worstViolation->value), 5.0);
}

TEST(MotionDesign, AWaypointMoveKeepsItsViasAndEnds) {
  Eigen::VectorXd times(3);
  times << 0, 0.4, 1.0;
  Eigen::MatrixXd positions = Eigen::MatrixXd::Zero(5, 3);
  positions.row(2) << 0, 1.0, M_PI;
  positions.row(1) << 0, 0.3, 0;
  const trajectory::WaypointSpline move(times, positions);
  OptimizationSpec spec = specFor(kEnergy2, 4);
  spec.viaTimes = {0.4};
  const trajectory::OptimizedMotion result = trajectory::optimizeMotion(fanuc(), move, {9, {{0.4, 8}}}, spec);
  EXPECT_EQ(result.report.status, "converged");
  EXPECT_LT(result.report.objectiveEnd, result.report.objectiveStart);
  EXPECT_EQ(result.motion->degree(), 9);
  EXPECT_TRUE(sameDerivatives(*result.motion, move, 0.4, 0, move));
  for (double t : {0.0, 1.0}) EXPECT_TRUE(sameDerivatives(*result.motion, move, t, 4, move));
  // Away from the vias the move did change.
  EXPECT_GT((result.motion->derivatives(0.7, 0) - move.derivatives(0.7, 0)).cwiseAbs().maxCoeff(), 1e-3);
}

// A move that starts at a joint's bound: next to the held end no correction can keep the
// margin below the limit, so the limit is imposed there at itself. Else the design distorted
// the whole move to make that margin (its ∫E^(2) came out 2.4 times the given move's).
TEST(MotionDesign, AMoveFromAJointsBoundIsDesignedAsFreelyAsWithoutTheRange) {
  Eigen::VectorXd start = Eigen::VectorXd::Zero(5), goal(5);
  start(1) = fanuc().limits[1].lower;  // joint 2 at −1.0472
  goal << 1, 0.5, 1, 0, 0;
  const PolynomialMove move = PolynomialMove::restToRest(5, 1.0, start, goal);
  const trajectory::OptimizedMotion free = trajectory::optimizeMotion(fanuc(), move, {5, {}}, specFor(kEnergy2, 2));
  OptimizationSpec spec = specFor(kEnergy2, 2);
  spec.limits.position = true;
  const trajectory::OptimizedMotion limited = trajectory::optimizeMotion(fanuc(), move, {5, {}}, spec);
  EXPECT_EQ(limited.report.status, "converged");
  EXPECT_FALSE(limited.report.worstViolation.has_value());
  EXPECT_LT(free.report.objectiveEnd, 0.8 * free.report.objectiveStart);  // a design that gains (24 %)
  EXPECT_NEAR(limited.report.objectiveEnd, free.report.objectiveEnd, 1e-4 * free.report.objectiveEnd);
  expectWithinLimits(fanuc(), *limited.motion, spec.limits);
}

// A via point on a joint's bound: the move must touch it there with zero speed, which the
// correction gives; the margin imposed next to it made the design infeasible.
TEST(MotionDesign, AWaypointOnAJointsBoundIsPassedWithinTheRange) {
  Eigen::VectorXd times(3);
  times << 0, 0.5, 1.0;
  Eigen::MatrixXd positions(5, 3);
  positions << 0, 0.5, 1, 0.5, fanuc().limits[1].lower, 0.5, 0, 0.5, 1, 0, 0, 0, 0, 0, 0;
  const trajectory::WaypointSpline move(times, positions);
  OptimizationSpec spec = specFor(kEnergy2, 4);
  spec.viaTimes = {0.5};
  spec.limits.position = true;
  const trajectory::OptimizedMotion result = trajectory::optimizeMotion(fanuc(), move, {9, {{0.5, 8}}}, spec);
  EXPECT_EQ(result.report.status, "converged");
  EXPECT_FALSE(result.report.worstViolation.has_value());
  EXPECT_LT(result.report.objectiveEnd, 0.6 * result.report.objectiveStart);  // 49.9 % less
  EXPECT_TRUE(sameDerivatives(*result.motion, move, 0.5, 0, move));
  expectWithinLimits(fanuc(), *result.motion, spec.limits);
}

// Out of evaluations between exchange rounds, the round's end leaves the ranges between its
// constrained times: the answer is the way from the given move towards it that keeps them
// (before, the given move itself: 0 % after 100 evaluations; now about 60 %).
TEST(MotionDesign, ADesignOutOfEvaluationsKeepsTheLimitsAndStillGains) {
  Eigen::VectorXd start(5), goal(5);
  start << 1.5438381540772332, 2.1142477765520393, 1.8657879704051248, -2.0944, 5.341429712118696;
  goal << -0.2414882585100342, 0.5596414030469306, 1.5047662176194372, 1.0875137707015212, 5.341429712118696;
  const PolynomialMove move = PolynomialMove::restToRest(7, 2.0, start, goal);
  OptimizationSpec spec = specFor({MotionObjective::Kind::kTorque, 0}, 2, 6);
  spec.limits.position = spec.limits.velocity = true;
  spec.maxEvaluations = 100;
  const trajectory::OptimizedMotion result = trajectory::optimizeMotion(fanuc(), move, {7, {}}, spec);
  EXPECT_EQ(result.report.status, "iteration_limit");
  EXPECT_FALSE(result.report.worstViolation.has_value());
  EXPECT_LT(result.report.objectiveEnd, 0.6 * result.report.objectiveStart);
  expectWithinLimits(fanuc(), *result.motion, spec.limits);
}

TEST(MotionDesign, ACorrectionWithoutFreedomIsRefusedByItsField) {
  const PolynomialMove seed = seedMove();
  OptimizationSpec spec = specFor(kEnergy2, 4, 0);  // degree 9, no knots: the ends take all 10 control points
  try {
    trajectory::optimizeMotion(fanuc(), seed, {5, {}}, spec);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("knots:", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace appell
