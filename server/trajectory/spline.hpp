// Interpolating spline through timed via points (waypoints), continuous up to snap.
//
// Construction: the complete (clamped) interpolating spline of degree 9.
//
//   Knots t_0 < t_1 < … < t_m, m pieces. On piece i, with h_i = t_{i+1} − t_i and the local
//   variable s = (t − t_i)/h_i ∈ [0, 1], each joint is a polynomial of degree 9 in s:
//       q(t) = p_i(s) = Σ_{c=0}^{9} a_{i,c} s^c,        q^(k)(t) = h_i^{−k} p_i^(k)(s).
//   Conditions (per joint):
//       p_i(0) = q_i, p_i(1) = q_{i+1}                      interpolation          2m
//       q^(r) continuous at t_1 … t_{m−1}, r = 1 … 8          C^8 at interior knots  8(m − 1)
//       q^(k)(t_0), q^(k)(t_m) given, k = 1 … 4               end conditions         8
//   That is 10m equations for 10m coefficients. It is the odd-degree (2·5 − 1) analogue of
//   the complete cubic spline: among all functions with square-integrable fifth derivative
//   that pass through the waypoints with the given end derivatives 1 … 4, it is the unique
//   minimiser of ∫ (q^(5))² dt, which is why the system is square and always solvable for
//   strictly increasing times (Schoenberg's theorem on complete spline interpolation).
//   Degree 9 is the lowest odd degree whose complete end conditions reach order 4, so a
//   rest-to-rest spline starts and stops with zero velocity, acceleration, jerk and snap;
//   with two waypoints it is exactly the degree-9 profile σ of MATH.md §10. Derivatives
//   1 … 8 are continuous (C^8 ⊇ C^4: snap and therefore E^(3) are continuous); only q^(9)
//   jumps at interior knots.
//
// Solution: every piece is written as the degree-9 Hermite interpolant of the values and
// derivatives 0 … 4 at its two ends, so positions and derivatives 1 … 4 are continuous by
// construction. The unknowns are the derivatives 1 … 4 at the m − 1 interior knots; the
// remaining conditions, continuity of q^(5) … q^(8) at each interior knot, are 4(m − 1)
// equations: a block-tridiagonal system (4 × 4 blocks, one matrix shared by all joints, a
// right-hand side per joint) solved with a sparse LU. For conditioning each unknown is
// scaled as h̄_j^k q^(k)(t_j), h̄_j the mean of the two neighbouring steps, and each
// continuity equation of order r by h̄_j^r.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "trajectory/trajectory.hpp"

namespace appell::trajectory {

class WaypointSpline final : public Trajectory {
 public:
  // times: t_0 < … < t_m (s), m ≥ 1, all finite. positions: n × (m + 1), column j = q(t_j).
  // Rest to rest: derivatives 1 … 4 are zero at both ends.
  // Throws std::invalid_argument with a message that starts with the offending argument
  // ("times: …", "positions: …").
  WaypointSpline(const Eigen::VectorXd& times, const Eigen::MatrixXd& positions);

  // General end conditions: startDerivatives / endDerivatives are n × r with 0 ≤ r ≤ 4,
  // column k − 1 = q^(k) at t_0 / t_m (velocity, acceleration, jerk, snap); orders not
  // given (columns beyond r) are zero. An empty matrix (0 × 0) means rest.
  WaypointSpline(const Eigen::VectorXd& times, const Eigen::MatrixXd& positions,
                 const Eigen::MatrixXd& startDerivatives, const Eigen::MatrixXd& endDerivatives);

  int dof() const override { return static_cast<int>(dof_); }
  int pieces() const { return static_cast<int>(times_.size()) - 1; }
  double startTime() const override { return times_.front(); }
  double endTime() const override { return times_.back(); }
  const std::vector<double>& times() const { return times_; }

  // Column k of the result = q^(k)(t), k = 0 … maxOrder (maxOrder ≥ 0; zero above 9), exact
  // polynomial evaluation within the piece that contains t. At an interior knot the piece
  // to its right is used (the left and right limits agree up to order 8). t must lie in
  // [t_0, t_m]; a t outside by at most 1e-9 (t_m − t_0) (rounding of a sampling grid) is
  // clamped to the end; farther outside, or non-finite, throws std::out_of_range.
  void derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const override;

  // As derivatives(), but evaluated on piece `piece` (0 … m − 1) even outside it: used to
  // take one-sided limits at a knot (piece i − 1 at t_i gives the left limit).
  Eigen::MatrixXd pieceDerivatives(int piece, double t, int maxOrder) const;

 private:
  Eigen::Index dof_ = 0;
  std::vector<double> times_;
  // Piece i occupies columns 20 i … 20 i + 19: coefficients_(joint, 20 i + c) = a_{i,c} with
  // q = Σ a_{i,c} s^c, and coefficients_(joint, 20 i + 10 + c) = ã_{i,c} with q = Σ ã_{i,c} (1 − s)^c
  // (the same polynomial expanded at t_{i+1}; each end is evaluated from its own expansion).
  Eigen::MatrixXd coefficients_;

  void pieceDerivativesInto(int piece, double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const;
};

}  // namespace appell::trajectory
