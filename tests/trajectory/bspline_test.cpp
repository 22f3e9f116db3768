// Clamped B-splines (trajectory/bspline.hpp): polynomials reproduced exactly with their
// derivatives, partition of unity, continuity at repeated knots, derivatives against central
// differences, bad input.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <random>

#include "support/checks.hpp"
#include "trajectory/bspline.hpp"

namespace appell {
namespace {

using trajectory::BSpline;

// The control points of the spline on (degree, knots) nearest (least squares) to the values
// (dof × samples) at `times`: exact for a function that lies in the spline space.
Eigen::MatrixXd fittedControlPoints(int degree, const std::vector<double>& knots, const std::vector<double>& times,
                                    const Eigen::MatrixXd& values) {
  const int m = static_cast<int>(knots.size()) - degree - 1;
  const BSpline shape(degree, knots, Eigen::MatrixXd::Zero(1, m));
  Eigen::MatrixXd collocation(times.size(), m), basis(1, m);
  for (std::size_t i = 0; i < times.size(); ++i) {
    shape.basisInto(times[i], 0, basis);
    collocation.row(i) = basis;
  }
  return collocation.colPivHouseholderQr().solve(values.transpose()).transpose();
}

// p(t) = Σ_c a_c t^c and its derivatives, exactly.
double polynomialDerivative(const Eigen::VectorXd& a, double t, int k) {
  double sum = 0;
  for (int c = k; c < a.size(); ++c) {
    double factor = 1;
    for (int j = 0; j < k; ++j) factor *= c - j;
    sum += a(c) * factor * std::pow(t, c - k);
  }
  return sum;
}

TEST(BSpline, ReproducesAPolynomialOfItsDegreeWithEveryDerivative) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int degree : {5, 7, 9}) {
    const double T = 1.3;
    // Inside knots of multiplicity 1, 2 and 3: the polynomial lies in the space all the same.
    const std::vector<double> knots = BSpline::clampedKnots(degree, 0, T, {0.2, 0.5, 0.5, 0.9, 0.9, 0.9, 1.1});
    Eigen::MatrixXd a(2, degree + 1);  // two joints' coefficients
    for (int i = 0; i < a.size(); ++i) a.data()[i] = u(rng);
    std::vector<double> times;
    Eigen::MatrixXd values(2, 400);
    for (int i = 0; i < 400; ++i) {
      times.push_back(T * (i + 0.5) / 400);
      for (int j = 0; j < 2; ++j) values(j, i) = polynomialDerivative(a.row(j).transpose(), times.back(), 0);
    }
    const BSpline spline(degree, knots, fittedControlPoints(degree, knots, times, values));
    for (int s = 0; s <= 50; ++s) {
      const double t = T * s / 50;
      const Eigen::MatrixXd d = spline.derivatives(t, degree + 1);
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k <= degree + 1; ++k) {
          const double exact = polynomialDerivative(a.row(j).transpose(), t, k);
          EXPECT_NEAR(d(j, k), exact, 1e-9 * std::max(1.0, std::abs(exact)) * std::pow(10.0, k / 2)) << "degree " << degree << " joint " << j << " order " << k << " t " << t;
        }
    }
  }
}

TEST(BSpline, TheBasisIsAPartitionOfUnity) {
  const std::vector<double> knots = BSpline::clampedKnots(7, 0, 2, {0.3, 0.3, 1.0, 1.7});
  const BSpline shape(7, knots, Eigen::MatrixXd::Zero(1, static_cast<int>(knots.size()) - 8));
  Eigen::MatrixXd basis(8, shape.controlPoints().cols());
  for (double t : {0.0, 0.1, 0.3, 0.65, 1.0, 1.99, 2.0}) {
    shape.basisInto(t, 7, basis);
    EXPECT_NEAR(basis.row(0).sum(), 1, 1e-14) << t;
    EXPECT_GE(basis.row(0).minCoeff(), -1e-15);
    for (int k = 1; k <= 7; ++k) EXPECT_NEAR(basis.row(k).sum(), 0, 1e-9 * std::pow(10.0, k)) << "order " << k << " at " << t;
  }
  // Clamped: the ends are the first and last control points.
  shape.basisInto(0, 0, basis.topRows(1));
  EXPECT_EQ(basis(0, 0), 1);
  shape.basisInto(2, 0, basis.topRows(1));
  EXPECT_EQ(basis(0, basis.cols() - 1), 1);
}

// A random spline of degree 7 with inside knots of multiplicity 1, 2 and 3.
BSpline randomSpline(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::vector<double> knots = BSpline::clampedKnots(7, 0, 1, {0.25, 0.5, 0.5, 0.75, 0.75, 0.75});
  Eigen::MatrixXd points(3, static_cast<int>(knots.size()) - 8);
  for (int i = 0; i < points.size(); ++i) points.data()[i] = u(rng);
  return BSpline(7, knots, points);
}

// The largest |q^(k)| over the spline, per order k = 0 … 8.
Eigen::VectorXd peaks(const BSpline& spline) {
  Eigen::VectorXd peak = Eigen::VectorXd::Zero(9);
  for (int s = 0; s <= 1000; ++s)
    peak = peak.cwiseMax(spline.derivatives(s / 1000.0, 8).cwiseAbs().colwise().maxCoeff().transpose());
  return peak;
}

TEST(BSpline, DerivativesAgreeWithCentralDifferences) {
  const BSpline spline = randomSpline(3);
  const Eigen::VectorXd peak = peaks(spline);
  const double h = 1e-5;
  for (double t : {0.05, 0.3, 0.6, 0.9}) {
    for (int k = 0; k < 7; ++k) {
      const Eigen::MatrixXd up = spline.derivatives(t + h, k), down = spline.derivatives(t - h, k);
      const Eigen::VectorXd difference = (up.col(k) - down.col(k)) / (2 * h);
      const Eigen::VectorXd exact = spline.derivatives(t, k + 1).col(k + 1);
      // truncation h²/6 · q^(k+3), rounding ε · q^(k) / h
      const double tolerance = 10 * (h * h / 6 * peak(std::min(k + 3, 8)) + 1e-16 * peak(k) / h);
      EXPECT_LE((difference - exact).cwiseAbs().maxCoeff(), tolerance) << "order " << k + 1 << " at " << t;
    }
  }
}

TEST(BSpline, AKnotOfMultiplicityMuLeavesDerivativesUpToDegreeMinusMuContinuous) {
  const BSpline spline = randomSpline(5);
  const Eigen::VectorXd peak = peaks(spline);
  const double e = 1e-10;
  // knot 0.25: μ = 1 → C^6; 0.5: μ = 2 → C^5; 0.75: μ = 3 → C^4.
  const std::vector<trajectory::Breakpoint> breaks = spline.breakpoints();
  ASSERT_EQ(breaks.size(), 3u);
  for (const trajectory::Breakpoint& b : breaks) {
    const Eigen::MatrixXd left = spline.derivatives(b.time - e, 7), right = spline.derivatives(b.time, 7);
    for (int k = 0; k <= b.continuity; ++k)  // a continuous q^(k) moves by about e · q^(k+1) over e
      EXPECT_LE((left.col(k) - right.col(k)).cwiseAbs().maxCoeff(), 10 * e * peak(k + 1) + 1e-12 * peak(k)) << b.time << " order " << k;
    const double jump = (left.col(b.continuity + 1) - right.col(b.continuity + 1)).cwiseAbs().maxCoeff();
    EXPECT_GT(jump, 1e-3 * peak(b.continuity + 1)) << "q^(" << b.continuity + 1 << ") jumps at " << b.time;
  }
  EXPECT_EQ(breaks[0].continuity, 6);
  EXPECT_EQ(breaks[1].continuity, 5);
  EXPECT_EQ(breaks[2].continuity, 4);
}

TEST(BSpline, BadInputNamesItsArgument) {
  const Eigen::MatrixXd six = Eigen::MatrixXd::Zero(1, 6);
  EXPECT_EQ(test::invalidArgument([&] { BSpline(0, BSpline::clampedKnots(5, 0, 1, {}), six); }).rfind("degree:", 0), 0u);
  EXPECT_EQ(test::invalidArgument([&] { BSpline(5, {0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1}, six); }).rfind("knots:", 0), 0u);  // not clamped
  EXPECT_EQ(test::invalidArgument([&] { BSpline(5, {0, 0, 0, 0, 0, 0, 2, 1, 1, 1, 1, 1, 1}, Eigen::MatrixXd::Zero(1, 7)); }).rfind("knots:", 0), 0u);
  EXPECT_EQ(test::invalidArgument([&] { BSpline(5, BSpline::clampedKnots(5, 0, 1, {0.5, 0.5, 0.5, 0.5, 0.5, 0.5}), Eigen::MatrixXd::Zero(1, 12)); })
                .rfind("knots:", 0), 0u);  // multiplicity above the degree
  EXPECT_EQ(test::invalidArgument([&] { BSpline(5, BSpline::clampedKnots(5, 0, 1, {}), Eigen::MatrixXd::Zero(1, 5)); }).rfind("control points:", 0), 0u);
  const BSpline spline(5, BSpline::clampedKnots(5, 0, 1, {}), six);
  EXPECT_THROW(spline.derivatives(1.1, 0), std::out_of_range);
  EXPECT_NO_THROW(spline.derivatives(1 + 1e-12, 0));
}

}  // namespace
}  // namespace appell
