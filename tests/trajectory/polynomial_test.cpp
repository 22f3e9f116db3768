// Point-to-point polynomials: the closed forms of MATH.md §10 and general boundary values.
#include <gtest/gtest.h>

#include <cmath>

#include "support/checks.hpp"
#include "trajectory/polynomial.hpp"

namespace appell {
namespace {

using trajectory::PolynomialMove;

// σ(s) and its derivatives in s, from the table of MATH.md §10 (coefficients of s^0..s^9).
std::vector<double> profile(int degree) {
  switch (degree) {
    case 5: return {0, 0, 0, 10, -15, 6};
    case 7: return {0, 0, 0, 0, 35, -84, 70, -20};
    default: return {0, 0, 0, 0, 0, 126, -420, 540, -315, 70};
  }
}
double sigmaDerivative(int degree, int k, double s) {
  const std::vector<double> c = profile(degree);
  double sum = 0;
  for (int p = k; p < static_cast<int>(c.size()); ++p) {
    double f = c[p];
    for (int i = 0; i < k; ++i) f *= p - i;
    sum += f * std::pow(s, p - k);
  }
  return sum;
}

class RestToRest : public ::testing::TestWithParam<int> {};

TEST_P(RestToRest, MatchesTheTabulatedProfileAndItsDerivatives) {
  const int degree = GetParam();
  const double duration = 0.811;
  const Eigen::Vector2d start(0.2, -1.0), goal(M_PI, 0.5);
  const PolynomialMove move = PolynomialMove::restToRest(degree, duration, start, goal);
  for (int k = 0; k <= degree + 1; ++k) {
    // Errors are judged against the size of q^(k) over the move.
    double peak = 0;
    for (int i = 0; i <= 100; ++i) peak = std::max(peak, std::abs(sigmaDerivative(degree, k, i / 100.0)));
    const double scale = std::max(1.0, (goal - start).cwiseAbs().maxCoeff() * peak / std::pow(duration, k));
    for (double s : {0.0, 0.13, 0.5, 0.77, 1.0}) {
      const Eigen::Vector2d expected =
          (k == 0 ? start : Eigen::Vector2d::Zero()) + (goal - start) * sigmaDerivative(degree, k, s) / std::pow(duration, k);
      const Eigen::Vector2d got = move.derivatives(s * duration, degree + 1).col(k);
      EXPECT_LE((got - expected).cwiseAbs().maxCoeff(), 1e-12 * scale) << "degree " << degree << ", k " << k << ", s " << s;
    }
  }
  // Zero velocity, acceleration (and jerk, snap for degree 7, 9) at both ends.
  for (double t : {0.0, duration})
    for (int k = 1; k < (degree + 1) / 2; ++k) EXPECT_NEAR(move.derivatives(t, k).col(k).norm(), 0.0, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Degrees, RestToRest, ::testing::Values(5, 7, 9));

TEST(PolynomialMove, MeetsGeneralBoundaryValues) {
  const double duration = 1.7;
  Eigen::MatrixXd start(2, 4), goal(2, 4);
  start << 0.1, 0.5, -0.3, 2.0, -0.4, 0.0, 1.0, 0.0;
  goal << 1.2, -0.2, 0.4, -1.0, 0.3, 0.1, 0.0, 3.0;
  const PolynomialMove move(7, duration, start, goal);
  EXPECT_TRUE(test::relativelyNear(move.derivatives(0, 3), start, 1e-11));
  EXPECT_TRUE(test::relativelyNear(move.derivatives(duration, 3), goal, 1e-11));
  // Derivatives are consistent with each other: central differences of q^(k) give q^(k+1).
  const double t = 0.6, h = 1e-5;
  const Eigen::MatrixXd plus = move.derivatives(t + h, 8), minus = move.derivatives(t - h, 8);
  const Eigen::MatrixXd mid = move.derivatives(t, 8);
  for (int k = 0; k < 7; ++k) EXPECT_TRUE(test::relativelyNear((plus.col(k) - minus.col(k)) / (2 * h), mid.col(k + 1), 1e-6));
  EXPECT_EQ(mid.col(8).norm(), 0.0);  // above the degree
}

TEST(PolynomialMove, RejectsBadArguments) {
  const Eigen::VectorXd a = Eigen::VectorXd::Zero(2), b = Eigen::VectorXd::Ones(2);
  EXPECT_THROW(PolynomialMove::restToRest(6, 1.0, a, b), std::invalid_argument);
  EXPECT_THROW(PolynomialMove::restToRest(5, -1.0, a, b), std::invalid_argument);
  EXPECT_THROW(PolynomialMove::restToRest(5, 0.0, a, b), std::invalid_argument);
  EXPECT_THROW(PolynomialMove::restToRest(5, 1.0, a, Eigen::VectorXd::Ones(3)), std::invalid_argument);
}

}  // namespace
}  // namespace appell
