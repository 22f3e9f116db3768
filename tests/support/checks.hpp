// Comparisons and random states shared by the test suites.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace appell::test {

// |a − b| <= tol · max(1, |a|, |b|): relative for large values, absolute near zero.
inline ::testing::AssertionResult relativelyNear(double a, double b, double tol) {
  const double scale = std::max({1.0, std::abs(a), std::abs(b)});
  if (std::abs(a - b) <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << a << " vs " << b << " (difference " << a - b << ", tolerance "
                                       << tol * scale << ")";
}

// ‖a − b‖∞ <= tol · max(1, ‖a‖∞, ‖b‖∞).
inline ::testing::AssertionResult relativelyNear(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return ::testing::AssertionFailure() << "sizes differ";
  const double scale = std::max({1.0, a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff()});
  const double diff = (a - b).cwiseAbs().maxCoeff();
  if (diff <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "max difference " << diff << " > " << tol * scale << "\n a = "
                                       << a.transpose() << "\n b = " << b.transpose();
}

// A random instant of a motion: column k = q^(k), entries uniform in [−range, range].
inline Eigen::MatrixXd randomState(int n, int order, std::mt19937& rng, double range = 1.0) {
  std::uniform_real_distribution<double> u(-range, range);
  Eigen::MatrixXd qk(n, order + 1);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k <= order; ++k) qk(i, k) = u(rng);
  return qk;
}

// Derivatives at t = h of the polynomial path q(t) = Σ_k qk.col(k) t^k / k! (exact).
inline Eigen::MatrixXd taylorPathAt(const Eigen::MatrixXd& qk, double h) {
  const int order = static_cast<int>(qk.cols()) - 1;
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(qk.rows(), qk.cols());
  for (int k = 0; k <= order; ++k) {
    double factor = 1;  // h^(m−k) / (m−k)!
    for (int m = k; m <= order; ++m) {
      out.col(k) += factor * qk.col(m);
      factor *= h / (m - k + 1);
    }
  }
  return out;
}

// Fourth-order central differences of a function of h at 0: first and second derivative.
// (The result is evaluated into a value: an Eigen expression would outlive its operands.)
template <class F>
auto centralFirstDerivative(F f, double h) {
  using Value = std::decay_t<decltype(f(0.0))>;
  Value d = (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h);
  return d;
}
template <class F>
auto centralSecondDerivative(F f, double h) {
  using Value = std::decay_t<decltype(f(0.0))>;
  Value d = (-f(2 * h) + 16 * f(h) - 30 * f(0.0) + 16 * f(-h) - f(-2 * h)) / (12 * h * h);
  return d;
}

// The message of the std::invalid_argument that f throws ("" if it throws none).
template <class F>
std::string invalidArgument(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace appell::test
