// Point-to-point polynomial moves (MATH.md §10): one polynomial per joint in s = t/T.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "trajectory/trajectory.hpp"

namespace appell::trajectory {

class PolynomialMove final : public Trajectory {
 public:
  // degree 5, 7 or 9; duration T > 0 (s). start/goal are n × r with r = (degree + 1) / 2:
  // column k holds the k-th time derivative at that end (positions, velocities, …), so a
  // degree-5 move fixes q, q̇, q̈ at both ends. Throws std::invalid_argument.
  PolynomialMove(int degree, double duration, const Eigen::MatrixXd& start, const Eigen::MatrixXd& goal);

  // Rest to rest: every derivative up to order r − 1 zero at both ends.
  static PolynomialMove restToRest(int degree, double duration, const Eigen::VectorXd& start,
                                   const Eigen::VectorXd& goal);

  int dof() const override { return static_cast<int>(coefficients_.rows()); }
  int degree() const { return static_cast<int>(coefficients_.cols()) - 1; }
  double duration() const { return duration_; }
  double startTime() const override { return 0; }
  double endTime() const override { return duration_; }

  // q^(k)(t), k = 0..maxOrder, for t in [0, T] (exact; zero above the degree; the polynomial
  // is evaluated outside [0, T] too).
  void derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const override;

 private:
  double duration_;
  Eigen::MatrixXd coefficients_;  // n × (degree + 1): q_i(s) = Σ_c coefficients_(i, c) s^c, s = t/T
  // [k]: (degree + 1) × n, row c = coefficients_.col(c) · c (c−1) … (c−k+1), the coefficients of
  // d^k q/ds^k (rows below k unused): a joint's a column, contiguous for Horner's rule.
  std::vector<Eigen::MatrixXd> derivativeCoefficients_;
  double timeScale_[10] = {};     // T^−k, k ≤ degree
};

}  // namespace appell::trajectory
