#include "trajectory/polynomial.hpp"

#include <Eigen/LU>
#include <cmath>
#include <stdexcept>

namespace appell::trajectory {
namespace {

// c (c−1) … (c−k+1): the factor d^k/ds^k s^c = fallingFactorial(c, k) s^(c−k).
double fallingFactorial(int c, int k) {
  double f = 1;
  for (int i = 0; i < k; ++i) f *= c - i;
  return f;
}

}  // namespace

PolynomialMove::PolynomialMove(int degree, double duration, const Eigen::MatrixXd& start,
                               const Eigen::MatrixXd& goal)
    : duration_(duration) {
  if (degree != 5 && degree != 7 && degree != 9)
    throw std::invalid_argument("degree: expected 5, 7 or 9");
  if (!(duration > 0) || !std::isfinite(duration)) throw std::invalid_argument("duration: expected a number > 0");
  const int r = (degree + 1) / 2;
  if (start.cols() != r || goal.cols() != r || start.rows() != goal.rows() || start.rows() == 0)
    throw std::invalid_argument("start/goal: expected n × (degree + 1) / 2 boundary values");

  // Hermite system in s: d^k q/ds^k = T^k q^(k) at s = 0 and s = 1, k < r.
  Eigen::MatrixXd system = Eigen::MatrixXd::Zero(degree + 1, degree + 1);
  for (int k = 0; k < r; ++k)
    for (int c = k; c <= degree; ++c) {
      if (c == k) system(k, c) = fallingFactorial(c, k);  // at s = 0 only s^k survives
      system(r + k, c) = fallingFactorial(c, k);          // at s = 1 every power is 1
    }
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(system);
  coefficients_.resize(start.rows(), degree + 1);
  Eigen::VectorXd rhs(degree + 1);
  for (int i = 0; i < start.rows(); ++i) {
    for (int k = 0; k < r; ++k) {
      rhs(k) = start(i, k) * std::pow(duration, k);
      rhs(r + k) = goal(i, k) * std::pow(duration, k);
    }
    Eigen::VectorXd x = lu.solve(rhs);
    x += lu.solve(rhs - system * x);  // one step of iterative refinement: degree 9 is ill-conditioned
    coefficients_.row(i) = x.transpose();
  }
  for (int k = 0; k <= degree; ++k) {
    timeScale_[k] = std::pow(duration, -k);
    Eigen::MatrixXd& d = derivativeCoefficients_.emplace_back(Eigen::MatrixXd::Zero(degree + 1, start.rows()));
    for (int c = k; c <= degree; ++c) d.row(c) = coefficients_.col(c).transpose() * fallingFactorial(c, k);
  }
}

PolynomialMove PolynomialMove::restToRest(int degree, double duration, const Eigen::VectorXd& start,
                                          const Eigen::VectorXd& goal) {
  const int r = (degree + 1) / 2;
  if (degree != 5 && degree != 7 && degree != 9) throw std::invalid_argument("degree: expected 5, 7 or 9");
  if (start.size() != goal.size()) throw std::invalid_argument("start/goal: sizes differ");
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(start.size(), r), b = a;
  a.col(0) = start;
  b.col(0) = goal;
  return PolynomialMove(degree, duration, a, b);
}

void PolynomialMove::derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const {
  const double s = t / duration_;
  const int n = dof(), degree = this->degree();
  out.setZero();
  for (int k = 0; k <= std::min(maxOrder, degree); ++k) {
    const Eigen::MatrixXd& d = derivativeCoefficients_[k];
    for (int i = 0; i < n; ++i) {
      double value = 0;
      for (int c = degree; c >= k; --c) value = value * s + d(c, i);  // Horner in s
      out(i, k) = value * timeScale_[k];                               // T^−k: d/dt = (1/T) d/ds
    }
  }
}

}  // namespace appell::trajectory
