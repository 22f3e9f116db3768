// Waypoint splines (degree 9, C^8) and smoothing splines of measured samples: interpolation,
// continuity, end conditions, polynomial reproduction, finite differences, noise, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <ctime>
#include <random>
#include <string>

#include "support/checks.hpp"
#include "trajectory/polynomial.hpp"
#include "trajectory/smoothing_spline.hpp"
#include "trajectory/spline.hpp"

namespace appell {
namespace {

using trajectory::PolynomialMove;
using trajectory::SmoothingOptions;
using trajectory::SmoothingSpline;
using trajectory::WaypointSpline;

// max over [a, b] (2001 points) of |q^(k)| per order k = 0 … maxOrder, at least 1: the scale
// against which errors of q^(k) are judged.
template <class Curve>
Eigen::VectorXd peaks(const Curve& curve, double a, double b, int maxOrder) {
  Eigen::VectorXd peak = Eigen::VectorXd::Ones(maxOrder + 1);
  for (int i = 0; i <= 2000; ++i) {
    const Eigen::MatrixXd d = curve(a + (b - a) * i / 2000.0);
    for (int k = 0; k <= maxOrder; ++k) peak(k) = std::max(peak(k), d.col(k).cwiseAbs().maxCoeff());
  }
  return peak;
}

// Strictly increasing times t_0 = start, steps uniform in [lo, hi].
Eigen::VectorXd unevenTimes(int m, double start, double lo, double hi, std::mt19937& rng) {
  std::uniform_real_distribution<double> step(lo, hi);
  Eigen::VectorXd t(m + 1);
  t(0) = start;
  for (int j = 1; j <= m; ++j) t(j) = t(j - 1) + step(rng);
  return t;
}

// ---------------------------------------------------------------------------------------------
// WaypointSpline

TEST(WaypointSpline, TwoWaypointsAreTheDegree9RestToRestProfile) {
  const double t0 = 0.3, duration = 0.811;
  const Eigen::Vector2d start(0.2, -1.0), goal(M_PI, 0.5);
  const WaypointSpline spline((Eigen::VectorXd(2) << t0, t0 + duration).finished(),
                              (Eigen::MatrixXd(2, 2) << start, goal).finished());
  const PolynomialMove move = PolynomialMove::restToRest(9, duration, start, goal);
  const Eigen::VectorXd scale = peaks([&](double t) { return move.derivatives(t, 9); }, 0, duration, 9);
  for (double s : {0.0, 0.13, 0.5, 0.77, 1.0}) {
    const Eigen::MatrixXd got = spline.derivatives(t0 + s * duration, 10), expected = move.derivatives(s * duration, 9);
    for (int k = 0; k <= 9; ++k)
      EXPECT_LE((got.col(k) - expected.col(k)).cwiseAbs().maxCoeff(), 1e-11 * scale(k)) << "k " << k << ", s " << s;
    EXPECT_EQ(got.col(10).norm(), 0.0);  // degree 9
  }
}

class WaypointFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    std::mt19937 rng(11);
    times = unevenTimes(12, -0.4, 0.05, 0.4, rng);
    std::uniform_real_distribution<double> u(-2, 2);
    positions.resize(3, times.size());
    for (Eigen::Index j = 0; j < positions.size(); ++j) positions.data()[j] = u(rng);
  }
  Eigen::VectorXd times;
  Eigen::MatrixXd positions;
};

TEST_F(WaypointFixture, InterpolatesEveryWaypointAndIsC8AtEveryInteriorKnot) {
  const WaypointSpline spline(times, positions);
  EXPECT_EQ(spline.dof(), 3);
  EXPECT_EQ(spline.pieces(), 12);
  EXPECT_EQ(spline.startTime(), times(0));
  EXPECT_EQ(spline.endTime(), times(12));
  const Eigen::VectorXd scale = peaks([&](double t) { return spline.derivatives(t, 9); }, times(0), times(12), 9);
  double jump9 = 0;
  for (int j = 0; j <= 12; ++j) {
    EXPECT_TRUE(test::relativelyNear(spline.derivatives(times(j), 0).col(0), positions.col(j), 1e-13)) << "knot " << j;
    if (j == 0 || j == 12) continue;
    const Eigen::MatrixXd left = spline.pieceDerivatives(j - 1, times(j), 9);
    const Eigen::MatrixXd right = spline.pieceDerivatives(j, times(j), 9);
    for (int k = 0; k <= 8; ++k)  // position … q^(8): left and right limits agree
      EXPECT_LE((left.col(k) - right.col(k)).cwiseAbs().maxCoeff(), 1e-11 * scale(k)) << "knot " << j << ", k " << k;
    jump9 = std::max(jump9, (left.col(9) - right.col(9)).cwiseAbs().maxCoeff() / scale(9));
  }
  EXPECT_GT(jump9, 0.05);  // only q^(9) jumps, by a sizeable fraction of its range (measured 1.0)
}

TEST_F(WaypointFixture, MeetsRestAndGivenEndConditions) {
  const WaypointSpline rest(times, positions);
  const Eigen::VectorXd scale = peaks([&](double t) { return rest.derivatives(t, 5); }, times(0), times(12), 5);
  for (double t : {times(0), times(12)}) {
    const Eigen::MatrixXd d = rest.derivatives(t, 5);
    for (int k = 1; k <= 4; ++k) EXPECT_LE(d.col(k).cwiseAbs().maxCoeff(), 1e-12 * scale(k)) << "t " << t << ", k " << k;
    EXPECT_GT(d.col(5).cwiseAbs().maxCoeff(), 1e-3 * scale(5));  // q^(5) is free at the ends
  }

  std::mt19937 rng(5);
  const Eigen::MatrixXd start = test::randomState(3, 3, rng, 3.0);  // orders 1 … 4
  const Eigen::MatrixXd end = test::randomState(3, 1, rng, 3.0);    // orders 1, 2; jerk and snap zero
  const WaypointSpline given(times, positions, start, end);
  const Eigen::MatrixXd atStart = given.derivatives(times(0), 4), atEnd = given.derivatives(times(12), 4);
  EXPECT_TRUE(test::relativelyNear(atStart.rightCols(4), start, 1e-11));
  EXPECT_TRUE(test::relativelyNear(atEnd.middleCols(1, 2), end, 1e-11));
  EXPECT_LE(atEnd.rightCols(2).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE(test::relativelyNear(atStart.col(0), positions.col(0), 1e-13));
}

TEST(WaypointSpline, ReproducesAGlobalDegree9PolynomialGivenItsEndDerivatives) {
  // P(t) = Σ_k r_k ((t − c)/L)^k, degree 9, r_k random: in the spline space and meeting every
  // condition, so by uniqueness the spline is P. (L comparable to the pieces, so that every
  // order matters on them: with L ≫ h the high derivatives would drown in the rounding of q.)
  std::mt19937 rng(3);
  const double c = 0.6, length = 0.5;
  Eigen::MatrixXd a = test::randomState(2, 9, rng, 1.0);  // as taylorPathAt's q^(k)(c) = r_k k!/L^k
  for (int k = 0; k <= 9; ++k) a.col(k) *= std::tgamma(k + 1.0) / std::pow(length, k);
  auto exact = [&](double t) { return test::taylorPathAt(a, t - c); };
  const Eigen::VectorXd times = unevenTimes(7, 0.0, 0.05, 0.4, rng);
  Eigen::MatrixXd positions(2, times.size());
  for (Eigen::Index j = 0; j < times.size(); ++j) positions.col(j) = exact(times(j)).col(0);
  const Eigen::MatrixXd start = exact(times(0)).middleCols(1, 4), end = exact(times(7)).middleCols(1, 4);
  const WaypointSpline spline(times, positions, start, end);
  const Eigen::VectorXd scale = peaks(exact, times(0), times(7), 9);
  Eigen::VectorXd worst = Eigen::VectorXd::Zero(10);
  for (int i = 0; i <= 100; ++i) {
    const double t = times(0) + (times(7) - times(0)) * i / 100.0;
    const Eigen::MatrixXd got = spline.derivatives(t, 9), expected = exact(t);
    for (int k = 0; k <= 9; ++k)
      worst(k) = std::max(worst(k), (got.col(k) - expected.col(k)).cwiseAbs().maxCoeff() / scale(k));
  }
  // Measured 3e-13 … 1.3e-11 up to snap, then about ×10 per order (9e-11 … 1.3e-6 for q^(5) …
  // q^(9)): the rounding of the positions, amplified by (L/h)^k on the shortest piece (h = 0.05).
  for (int k = 0; k <= 9; ++k) EXPECT_LE(worst(k), k <= 4 ? 1e-10 : 1e-9 * std::pow(10.0, k - 5)) << "k " << k;
}

// Two times a thousand (to a million) times closer than the others (a log's stray stamp; a
// table with one short step): a ramp, which the spline space holds, comes back to 1e-8 (measured
// 1e-11 … 9e-9 of its values, speed and acceleration). Solved for the knot derivatives directly,
// with equations scaled by (h̄/h)^8, it came back 2,000 rad off at a gap of 0.002 s.
TEST(WaypointSpline, UnevenTimesKeepARamp) {
  for (double gap : {1e-1, 1e-2, 2e-3, 1e-4, 1e-6}) {
    SCOPED_TRACE(gap);
    Eigen::VectorXd times(5);
    times << 0, 1 - gap, 1, 2, 3;
    Eigen::MatrixXd positions(1, 5), slope = Eigen::MatrixXd::Constant(1, 1, 2.0);
    for (int j = 0; j < 5; ++j) positions(0, j) = 1 + 2 * times(j);
    const WaypointSpline spline(times, positions, slope, slope);
    double worst = 0;
    for (int i = 0; i <= 3000; ++i) {
      const double t = times(4) * i / 3000.0;
      const Eigen::MatrixXd d = spline.derivatives(t, 2);
      worst = std::max({worst, std::abs(d(0, 0) - (1 + 2 * t)) / 7, std::abs(d(0, 1) - 2) / 2, std::abs(d(0, 2)) / 2});
    }
    EXPECT_LE(worst, 1e-7);
  }
}

TEST_F(WaypointFixture, FiniteDifferencesOfEachDerivativeGiveTheNext) {
  const WaypointSpline spline(times, positions);
  const Eigen::VectorXd scale = peaks([&](double t) { return spline.derivatives(t, 9); }, times(0), times(12), 9);
  for (int j = 0; j < 12; ++j)
    for (double s : {0.21, 0.5, 0.83}) {  // inside piece j, away from its knots
      const double t = times(j) + s * (times(j + 1) - times(j)), h = 1e-3 * (times(j + 1) - times(j));
      const Eigen::MatrixXd d = spline.derivatives(t, 9);
      for (int k = 0; k <= 8; ++k) {
        const Eigen::VectorXd fd =
            test::centralFirstDerivative([&](double e) -> Eigen::VectorXd { return spline.derivatives(t + e, k).col(k); }, h);
        EXPECT_LE((fd - d.col(k + 1)).cwiseAbs().maxCoeff(), 1e-9 * scale(k + 1)) << "piece " << j << ", k " << k;
      }
    }
}

// Hundreds of waypoints (speed is for the benchmarks; here the accuracy of a large system).
TEST(WaypointSpline, HandlesHundredsOfWaypoints) {
  std::mt19937 rng(8);
  const Eigen::VectorXd times = unevenTimes(400, 0.0, 0.02, 0.2, rng);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd positions(6, times.size());
  for (Eigen::Index j = 0; j < positions.size(); ++j) positions.data()[j] = u(rng);
  const WaypointSpline spline(times, positions);
  const Eigen::VectorXd scale = peaks([&](double t) { return spline.derivatives(t, 8); }, times(0), times(400), 8);
  double worst = 0;
  for (int j = 1; j < 400; ++j) {
    const Eigen::MatrixXd left = spline.pieceDerivatives(j - 1, times(j), 8), right = spline.pieceDerivatives(j, times(j), 8);
    EXPECT_TRUE(test::relativelyNear(right.col(0), positions.col(j), 1e-12));
    for (int k = 0; k <= 8; ++k) worst = std::max(worst, (left.col(k) - right.col(k)).cwiseAbs().maxCoeff() / scale(k));
  }
  EXPECT_LE(worst, 1e-11);  // measured 4e-13
}

TEST(WaypointSpline, RejectsBadInputWithFieldNamedMessages) {
  const Eigen::MatrixXd p = Eigen::MatrixXd::Zero(2, 5);
  const Eigen::VectorXd repeated = (Eigen::VectorXd(5) << 0, 0.5, 1, 1, 2).finished();
  EXPECT_EQ(test::invalidArgument([&] { WaypointSpline(repeated, p); }),
            "times: expected strictly increasing values, got t[3] = 1 <= t[2] = 1");
  EXPECT_EQ(test::invalidArgument([&] { WaypointSpline(Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Zero(2, 1)); }),
            "times: expected at least 2 values, got 1");
  const Eigen::VectorXd times = Eigen::VectorXd::LinSpaced(5, 0, 2);
  Eigen::VectorXd nan = times;
  nan(2) = std::nan("");
  EXPECT_EQ(test::invalidArgument([&] { WaypointSpline(nan, p); }).rfind("times: expected finite values, got t[2] = ", 0), 0u);
  EXPECT_EQ(test::invalidArgument([&] { WaypointSpline(times, Eigen::MatrixXd::Zero(2, 4)); }),
            "positions: expected n × (m+1) with n >= 1 joints and m+1 = 5 columns (one per time), got 2 × 4");
  EXPECT_NE(test::invalidArgument([&] { WaypointSpline(times, Eigen::MatrixXd::Zero(0, 5)); }), "");
  Eigen::MatrixXd inf = p;
  inf(1, 2) = INFINITY;
  EXPECT_EQ(test::invalidArgument([&] { WaypointSpline(times, inf); }), "positions: expected finite values, got positions(1, 2) = inf");
  EXPECT_EQ(test::invalidArgument([&] { WaypointSpline(times, p, Eigen::MatrixXd::Zero(2, 5), Eigen::MatrixXd()); }),
            "startDerivatives: expected n × r with n = 2 joints and r <= 4 (columns: orders 1..4), got 2 × 5");
  EXPECT_EQ(test::invalidArgument([&] { WaypointSpline(times, p, Eigen::MatrixXd(), Eigen::MatrixXd::Zero(3, 2)); })
                .rfind("endDerivatives: expected n × r with n = 2 joints", 0),
            0u);
  Eigen::MatrixXd nanEnd = Eigen::MatrixXd::Zero(2, 1);
  nanEnd(0, 0) = std::nan("");
  EXPECT_EQ(test::invalidArgument([&] { WaypointSpline(times, p, nanEnd, Eigen::MatrixXd()); })
                .rfind("startDerivatives: expected finite values", 0),
            0u);

  const WaypointSpline spline(times, p);
  EXPECT_THROW(spline.derivatives(2.1, 2), std::out_of_range);
  EXPECT_THROW(spline.derivatives(-0.1, 2), std::out_of_range);
  EXPECT_THROW(spline.derivatives(std::nan(""), 2), std::out_of_range);
  EXPECT_THROW(spline.derivatives(1.0, -1), std::invalid_argument);
  EXPECT_EQ(spline.derivatives(2.0 + 1e-12, 4), spline.derivatives(2.0, 4));  // rounding of a sampling grid
}

// ---------------------------------------------------------------------------------------------
// SmoothingSpline

// N samples over [0, T], jittered by ±40 % of the mean step (ends fixed).
Eigen::VectorXd jitteredTimes(int samples, double duration, std::mt19937& rng) {
  std::uniform_real_distribution<double> jitter(-0.4, 0.4);
  Eigen::VectorXd t(samples);
  for (int i = 0; i < samples; ++i)
    t(i) = duration * (i + (i > 0 && i + 1 < samples ? jitter(rng) : 0.0)) / (samples - 1);
  return t;
}

template <class Curve>
Eigen::MatrixXd sample(const Curve& curve, const Eigen::VectorXd& t, double sigma, std::mt19937& rng) {
  std::normal_distribution<double> noise(0, sigma > 0 ? sigma : 1);
  Eigen::MatrixXd y(curve(t(0)).rows(), t.size());
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    y.col(i) = curve(t(i)).col(0);
    if (sigma > 0)
      for (Eigen::Index j = 0; j < y.rows(); ++j) y(j, i) += noise(rng);
  }
  return y;
}

// Largest error of q^(k), relative to the exact peak of q^(k), over [a, b] (401 points).
template <class Exact>
Eigen::VectorXd relativeErrors(const SmoothingSpline& fit, const Exact& exact, double a, double b, int maxOrder,
                               const Eigen::VectorXd& scale) {
  Eigen::VectorXd err = Eigen::VectorXd::Zero(maxOrder + 1);
  for (int i = 0; i <= 400; ++i) {
    const double t = a + (b - a) * i / 400.0;
    const Eigen::MatrixXd got = fit.derivatives(t, maxOrder), expected = exact(t);
    for (int k = 0; k <= maxOrder; ++k)
      err(k) = std::max(err(k), (got.col(k) - expected.col(k)).cwiseAbs().maxCoeff() / scale(k));
  }
  return err;
}

struct Reproduction {
  int moveDegree, fitDegree;
};

class SmoothingReproduction : public ::testing::TestWithParam<Reproduction> {};

TEST_P(SmoothingReproduction, ExactSamplesOfAPolynomialMoveGiveItsDerivativesBack) {
  const auto [moveDegree, fitDegree] = GetParam();
  const double duration = 0.811;
  const PolynomialMove move =
      PolynomialMove::restToRest(moveDegree, duration, Eigen::Vector2d(0, 0.3), Eigen::Vector2d(M_PI, -0.7));
  auto exact = [&](double t) { return move.derivatives(t, 4); };
  std::mt19937 rng(7);
  const Eigen::VectorXd t = jitteredTimes(400, duration, rng);
  const Eigen::MatrixXd y = sample(exact, t, 0, rng);
  const Eigen::VectorXd scale = peaks(exact, 0, duration, 4);
  SmoothingOptions options;
  options.degree = fitDegree;
  // Cross-validated (the default), then given smoothing from near-interpolation to strong.
  for (double smoothing : {-1.0, 2.0, 10.0, 50.0}) {
    options.smoothing = smoothing;
    const SmoothingSpline fit(t, y, options);
    EXPECT_EQ(fit.degree(), fitDegree);
    EXPECT_EQ(fit.penaltyOrder(), fitDegree + 1);
    EXPECT_LE(fit.residualRms().maxCoeff(), 1e-12);
    const Eigen::VectorXd err = relativeErrors(fit, exact, 0, duration, 4, scale);
    const double bound = smoothing < 0 ? 1e-10 : 2e-5;
    for (int k = 0; k <= 4; ++k) EXPECT_LE(err(k), bound) << "smoothing " << smoothing << ", k " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(MovesAndDegrees, SmoothingReproduction,
                         ::testing::Values(Reproduction{5, 7}, Reproduction{7, 7}, Reproduction{5, 5},
                                           Reproduction{9, 9}));

TEST(SmoothingSpline, TheClassicalNaturalPenaltyWouldLoseTheSnapAtTheEnds) {
  // Why the default penalty is of order d + 1: with ∫ (q^(4))² the septic is forced to
  // q^(4) = 0 at t_1 and t_N, although the quintic move's snap is at its largest there.
  const double duration = 0.811;
  const PolynomialMove move = PolynomialMove::restToRest(5, duration, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, M_PI));
  auto exact = [&](double t) { return move.derivatives(t, 4); };
  std::mt19937 rng(7);
  const Eigen::VectorXd t = jitteredTimes(400, duration, rng);
  const Eigen::MatrixXd y = sample(exact, t, 0, rng);
  const double snapPeak = peaks(exact, 0, duration, 4)(4);
  SmoothingOptions natural;
  natural.penaltyOrder = 4;
  natural.smoothing = 2;
  const SmoothingSpline fit(t, y, natural);
  EXPECT_LE(std::abs(fit.derivatives(0, 4)(0, 4)), 1e-2 * snapPeak);           // forced to ~0 …
  EXPECT_GE(std::abs(exact(0)(0, 4)), 0.9 * snapPeak);                         // … where it is largest
  EXPECT_LE(std::abs(fit.derivatives(duration / 2, 4)(0, 4) - exact(duration / 2)(0, 4)), 1e-4 * snapPeak);
}

// q(t) = 0.5 sin(ω₁ t) + 0.3 cos(ω₂ t), not a polynomial.
Eigen::MatrixXd sinusoid(double t, int maxOrder) {
  const double w1 = 2 * M_PI * 1.3, w2 = 2 * M_PI * 0.4;
  Eigen::MatrixXd d(1, maxOrder + 1);
  for (int k = 0; k <= maxOrder; ++k)
    d(0, k) = 0.5 * std::pow(w1, k) * std::sin(w1 * t + k * M_PI / 2) + 0.3 * std::pow(w2, k) * std::cos(w2 * t + k * M_PI / 2);
  return d;
}

TEST(SmoothingSpline, NoisySamplesDegradeGracefullyAndReportTheNoise) {
  // 2000 samples over 2 s (about 1 kHz, jittered) of a sinusoid, σ = 0, 0.1 and 1 mrad.
  // Bounds at σ = 1 mrad: the worst of 20 seeds measured when this was written, times 3
  // (interior = the middle 80 %; the whole span includes the ends, where q^(3), q^(4) are
  // estimated from one side only). Optimal smoothing makes the error of q^(k) grow like
  // σ^((2r − 2k)/(2r + 1)), r = 8 (slower than σ for k ≥ 1): the bounds scale as √σ.
  const double duration = 2.0, sigma = 1e-3;
  auto exact = [](double t) { return sinusoid(t, 4); };
  const Eigen::VectorXd scale = peaks(exact, 0, duration, 4);
  const double interiorBound[5] = {1e-3, 3e-3, 8e-3, 3e-2, 9e-2};  // worst of 20: 3e-4 9e-4 2.6e-3 8.6e-3 2.9e-2
  const double wholeBound[5] = {1.5e-3, 4e-2, 0.25, 1.0, 3.0};      // worst of 20: 5e-4 1.3e-2 8e-2 0.35 1.04
  Eigen::VectorXd previous;
  for (double s : {0.0, 1e-4, 1e-3}) {
    Eigen::VectorXd worstInterior = Eigen::VectorXd::Zero(5);
    for (int seed : {1, 2, 3, 4, 9}) {  // with plain GCV (γ = 1) seed 9 is undersmoothed: q^(4) off by 38 %
      std::mt19937 rng(seed);
      const Eigen::VectorXd t = jitteredTimes(2000, duration, rng);
      const SmoothingSpline fit(t, sample(exact, t, s, rng));
      if (s > 0) {
        EXPECT_NEAR(fit.residualRms()(0), s, 0.06 * s) << "seed " << seed;
        EXPECT_GT(fit.smoothing()(0), 10.0);
      } else {
        EXPECT_LE(fit.residualRms()(0), 1e-9);
      }
      const Eigen::VectorXd interior = relativeErrors(fit, exact, 0.1 * duration, 0.9 * duration, 4, scale);
      const Eigen::VectorXd whole = relativeErrors(fit, exact, 0, duration, 4, scale);
      worstInterior = worstInterior.cwiseMax(interior);
      const double factor = std::sqrt(s / sigma);
      for (int k = 0; k <= 4; ++k) {  // exact samples (σ = 0): measured 1e-8 and 5e-5 for q^(4)
        EXPECT_LE(interior(k), interiorBound[k] * factor + 1e-7) << "σ " << s << ", seed " << seed << ", k " << k;
        EXPECT_LE(whole(k), wholeBound[k] * factor + 5e-4) << "σ " << s << ", seed " << seed << ", k " << k;
      }
    }
    // Graceful: ten times the noise multiplies the error of q^(k) by about 10^((16 − 2k)/17)
    // (measured 9.0, 6.6, 4.0, 4.7, 3.4 for k = 0 … 4); allow 1.5 times that.
    if (s == 1e-3) {
      for (int k = 0; k <= 4; ++k)
        EXPECT_LT(worstInterior(k), 1.5 * std::pow(10.0, (16.0 - 2 * k) / 17) * previous(k)) << "k " << k;
    }
    previous = worstInterior;
  }
}

TEST(SmoothingSpline, NoisyQuinticMoveAsInTheSeed) {
  const double duration = 0.811, sigma = 1e-3;
  const PolynomialMove move = PolynomialMove::restToRest(5, duration, Eigen::Vector2d(0, 0.3), Eigen::Vector2d(M_PI, -0.7));
  auto exact = [&](double t) { return move.derivatives(t, 4); };
  std::mt19937 rng(7);
  const Eigen::VectorXd t = jitteredTimes(400, duration, rng);
  const SmoothingSpline fit(t, sample(exact, t, sigma, rng));
  for (int j = 0; j < 2; ++j) EXPECT_NEAR(fit.residualRms()(j), sigma, 0.08 * sigma);
  const Eigen::VectorXd scale = peaks(exact, 0, duration, 4);
  const Eigen::VectorXd whole = relativeErrors(fit, exact, 0, duration, 4, scale);
  const double bound[5] = {3e-4, 1e-2, 6e-2, 0.1, 0.15};  // measured 8e-5, 2.5e-3, 2.1e-2, 3.1e-2, 5.5e-2
  for (int k = 0; k <= 4; ++k) EXPECT_LE(whole(k), bound[k]) << "k " << k;
}

TEST(SmoothingSpline, ClusteredSamplesAndAGap) {
  // Times warped (dense at the start, sparse at the end) and none in [0.40 T, 0.55 T].
  const double duration = 0.811;
  const PolynomialMove move = PolynomialMove::restToRest(7, duration, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, 2.0));
  auto exact = [&](double t) { return move.derivatives(t, 4); };
  std::vector<double> kept;
  for (int i = 0; i < 600; ++i) {
    const double x = i / 599.0, t = duration * x * x;
    if (t < 0.40 * duration || t > 0.55 * duration) kept.push_back(t);
  }
  const Eigen::VectorXd t = Eigen::Map<Eigen::VectorXd>(kept.data(), static_cast<Eigen::Index>(kept.size()));
  std::mt19937 rng(2);
  const Eigen::VectorXd scale = peaks(exact, 0, duration, 4);
  const SmoothingSpline exactFit(t, sample(exact, t, 0, rng));
  const Eigen::VectorXd err = relativeErrors(exactFit, exact, 0, duration, 4, scale);
  for (int k = 0; k <= 4; ++k) EXPECT_LE(err(k), 1e-9) << "k " << k;

  const SmoothingSpline noisyFit(t, sample(exact, t, 1e-3, rng));
  EXPECT_NEAR(noisyFit.residualRms()(0), 1e-3, 1e-4);
  const Eigen::VectorXd noisy = relativeErrors(noisyFit, exact, 0, duration, 4, scale);
  const double bound[5] = {1e-3, 1e-2, 0.1, 0.2, 0.2};  // measured 1.4e-4, 1.9e-3, 1.9e-2, 4.7e-2, 3.3e-2
  for (int k = 0; k <= 4; ++k) EXPECT_LE(noisy(k), bound[k]) << "k " << k;
}

TEST(SmoothingSpline, IsC6AtItsKnotsAndItsSeventhDerivativeJumps) {
  std::mt19937 rng(4);
  const Eigen::VectorXd t = jitteredTimes(2000, 2.0, rng);
  const SmoothingSpline fit(t, sample([](double x) { return sinusoid(x, 0); }, t, 1e-3, rng));
  const int intervals = fit.knotIntervals()(0);
  ASSERT_GT(intervals, 4);
  const double spacing = 2.0 / intervals, e = 1e-9 * spacing;
  const Eigen::VectorXd scale = peaks([&](double x) { return fit.derivatives(x, 7); }, 0, 2.0, 7);
  double jump7 = 0;
  for (int j = 1; j < intervals; ++j) {
    const double knot = j * spacing;
    const Eigen::MatrixXd left = fit.derivatives(knot - e, 7), right = fit.derivatives(knot + e, 7);
    for (int k = 0; k <= 6; ++k)
      EXPECT_LE(std::abs(left(0, k) - right(0, k)), 2e-8 * scale(k)) << "knot " << j << ", k " << k;  // ≈ 2e q^(k+1)
    jump7 = std::max(jump7, std::abs(left(0, 7) - right(0, 7)) / scale(7));
  }
  EXPECT_GT(jump7, 0.05);  // measured 0.38
  // Finite differences of q^(k) give q^(k+1) inside an interval.
  for (double x : {0.3 * spacing, 0.37, 1.21}) {
    const Eigen::MatrixXd d = fit.derivatives(x, 5);
    for (int k = 0; k <= 4; ++k) {
      const double fd = test::centralFirstDerivative([&](double h) { return fit.derivatives(x + h, k)(0, k); }, 1e-3 * spacing);
      EXPECT_LE(std::abs(fd - d(0, k + 1)), 1e-10 * scale(k + 1)) << "t " << x << ", k " << k;
    }
  }
}

TEST(SmoothingSpline, SmoothingIsInvariantUnderAChangeOfTimeUnitAndOrigin) {
  // The same samples with t → 10 t + 3 and the same smoothing: q^(k) scales by 10^(−k).
  std::mt19937 rng(9);
  const Eigen::VectorXd t = jitteredTimes(500, 1.0, rng);
  const Eigen::MatrixXd y = sample([](double x) { return sinusoid(x, 0); }, t, 1e-3, rng);
  const Eigen::VectorXd stretched = (10 * t.array() + 3).matrix();
  for (double smoothing : {-1.0, 30.0}) {
    SmoothingOptions options;
    options.smoothing = smoothing;
    const SmoothingSpline a(t, y, options), b(stretched, y, options);
    EXPECT_NEAR(a.smoothing()(0), b.smoothing()(0), 1e-9 * a.smoothing()(0));
    for (double x : {0.0, 0.31, 0.5, 1.0}) {
      const Eigen::MatrixXd da = a.derivatives(x, 4), db = b.derivatives(10 * x + 3, 4);
      for (int k = 0; k <= 4; ++k)
        EXPECT_TRUE(test::relativelyNear(db(0, k) * std::pow(10.0, k), da(0, k), 1e-8)) << "x " << x << ", k " << k;
    }
  }
}

TEST(SmoothingSpline, ASmallWeightSilencesAnOutlier) {
  std::mt19937 rng(6);
  const Eigen::VectorXd t = jitteredTimes(400, 1.0, rng);
  Eigen::MatrixXd y = sample([](double x) { return sinusoid(x, 0); }, t, 1e-3, rng);
  SmoothingOptions options;
  options.smoothing = 30;
  const SmoothingSpline clean(t, y, options);
  y(0, 200) += 0.5;
  const SmoothingSpline spoiled(t, y, options);
  options.weights = Eigen::VectorXd::Ones(400);
  options.weights(200) = 1e-10;
  const SmoothingSpline weighted(t, y, options);
  const double x = t(200);
  const double spoilage = std::abs(spoiled.derivatives(x, 0)(0, 0) - clean.derivatives(x, 0)(0, 0));
  EXPECT_GT(spoilage, 3e-3);
  EXPECT_LT(std::abs(weighted.derivatives(x, 0)(0, 0) - clean.derivatives(x, 0)(0, 0)), 1e-3 * spoilage);
}

TEST(SmoothingSpline, TenThousandSamples) {
  const double duration = 5.0, sigma = 1e-3;
  std::mt19937 rng(12);
  const Eigen::VectorXd t = jitteredTimes(10000, duration, rng);
  const PolynomialMove move = PolynomialMove::restToRest(7, duration, Eigen::Vector2d(0, 1), Eigen::Vector2d(2, -1));
  Eigen::MatrixXd y = sample([&](double x) { return move.derivatives(x, 0); }, t, sigma, rng);
  y.row(1) += sample([](double x) { return sinusoid(x, 0); }, t, 0, rng);  // joint 1: not a polynomial
  const SmoothingSpline fit(t, y);
  for (int j = 0; j < 2; ++j) EXPECT_NEAR(fit.residualRms()(j), sigma, 0.03 * sigma);
}

TEST(SmoothingSpline, RejectsBadInputWithFieldNamedMessages) {
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(20, 0, 1);
  const Eigen::MatrixXd y = Eigen::MatrixXd::Zero(2, 20);
  Eigen::VectorXd repeated = t;
  repeated(4) = repeated(3);
  EXPECT_EQ(test::invalidArgument([&] { SmoothingSpline(repeated, y); }).rfind("times: expected strictly increasing values, got t[4] = ", 0), 0u);
  EXPECT_EQ(test::invalidArgument([&] { SmoothingSpline(t.head(7), y.leftCols(7)); }),
            "times: expected at least 8 samples (penalty order 8), got 7");
  Eigen::VectorXd nan = t;
  nan(0) = std::nan("");
  EXPECT_EQ(test::invalidArgument([&] { SmoothingSpline(nan, y); }).rfind("times: expected finite values, got t[0] = ", 0), 0u);
  EXPECT_EQ(test::invalidArgument([&] { SmoothingSpline(t, Eigen::MatrixXd::Zero(2, 19)); }),
            "values: expected n × N with n >= 1 joints and N = 20 columns (one per time), got 2 × 19");
  Eigen::MatrixXd inf = y;
  inf(1, 3) = -INFINITY;
  EXPECT_EQ(test::invalidArgument([&] { SmoothingSpline(t, inf); }), "values: expected finite values, got values(1, 3) = -inf");
  SmoothingOptions options;
  options.degree = 6;
  EXPECT_EQ(test::invalidArgument([&] { SmoothingSpline(t, y, options); }), "degree: expected 5, 7 or 9, got 6");
  options = SmoothingOptions();
  options.penaltyOrder = 8;
  EXPECT_EQ(test::invalidArgument([&] { SmoothingSpline(t, y, options); }),
            "penaltyOrder: expected 0 (degree + 1) or 1..7, got 8");
  options = SmoothingOptions();
  options.smoothing = std::nan("");
  EXPECT_EQ(test::invalidArgument([&] { SmoothingSpline(t, y, options); }).rfind("smoothing: expected a finite number", 0), 0u);
  options = SmoothingOptions();
  options.weights = Eigen::VectorXd::Ones(19);
  EXPECT_EQ(test::invalidArgument([&] { SmoothingSpline(t, y, options); }), "weights: expected N = 20 values, got 19");
  options.weights = Eigen::VectorXd::Ones(20);
  options.weights(5) = 0;
  EXPECT_EQ(test::invalidArgument([&] { SmoothingSpline(t, y, options); }), "weights: expected finite values > 0, got w[5] = 0");

  // Cross-validation needs more than 1.4 (d + 1) samples: 11.2 for the default septic.
  const auto samplesOf = [](int n) {
    const Eigen::VectorXd times = Eigen::VectorXd::LinSpaced(n, 0, 1);
    return std::pair<Eigen::VectorXd, Eigen::MatrixXd>(times, times.array().square().matrix().transpose());
  };
  const auto [t11, y11] = samplesOf(11);
  EXPECT_EQ(test::invalidArgument([&] { SmoothingSpline(t11, y11); }),
            "11 samples are too few for cross-validation to choose the smoothing of a degree-7 fit (it needs more than "
            "1.4 (degree + 1) = 11.2); give more samples, a lower degree or a smoothing");
  const auto [t12, y12] = samplesOf(12);
  EXPECT_NEAR(SmoothingSpline(t12, y12).derivatives(0.5, 2)(0, 2), 2.0, 1e-6);  // q = t² comes back
  options = SmoothingOptions();
  options.smoothing = 2;
  EXPECT_NEAR(SmoothingSpline(t11, y11, options).derivatives(0.5, 2)(0, 2), 2.0, 1e-6);

  const SmoothingSpline fit(t, y);
  EXPECT_THROW(fit.derivatives(1.01, 1), std::out_of_range);
  EXPECT_THROW(fit.derivatives(1.0, -1), std::invalid_argument);
  EXPECT_EQ(fit.derivatives(1.0, 4).norm(), 0.0);  // zero data, zero fit
}

}  // namespace
}  // namespace appell
