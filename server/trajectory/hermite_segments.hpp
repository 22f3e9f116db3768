// A joint trajectory as ros2_control's joint_trajectory_controller plays it: between two
// points, per joint, the lowest-degree polynomial that meets what both points give — linear
// with positions only, cubic Hermite with velocities, quintic Hermite with accelerations too
// (joint_trajectory_controller's "splines" interpolation, segment by segment). Derivatives jump at the points:
// velocity (linear), acceleration (cubic) or jerk (quintic).
//
// With h = t_{i+1} − t_i, s = (t − t_i)/h, Δ = p_{i+1} − p_i, V = v h, A = a h², each segment is
// q = Σ_k c_k s^k with
//   linear:  c = (p_i, Δ)
//   cubic:   c = (p_i, V_i, 3Δ − 2V_i − V_{i+1}, −2Δ + V_i + V_{i+1})
//   quintic: c = (p_i, V_i, A_i/2, 10Δ − 6V_i − 4V_{i+1} − (3A_i − A_{i+1})/2,
//                 −15Δ + 8V_i + 7V_{i+1} + (3A_i − 2A_{i+1})/2, 6Δ − 3V_i − 3V_{i+1} − (A_i − A_{i+1})/2)
// (the Hermite conditions q, q̇, q̈ at s = 0 and 1, solved once by hand).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "trajectory/trajectory.hpp"

namespace appell::trajectory {

class HermiteSegments final : public Trajectory {
 public:
  // times t_0 < … < t_m (m ≥ 1), positions, velocities and accelerations dof × (m + 1); fields
  // per point: 1 positions, 2 and velocities, 3 and accelerations. A segment is linear, cubic
  // or quintic by what both its points give (the controller's rule). Throws std::invalid_argument.
  HermiteSegments(const Eigen::VectorXd& times, const Eigen::MatrixXd& positions, const Eigen::MatrixXd& velocities,
                  const Eigen::MatrixXd& accelerations, const std::vector<int>& fields);

  int dof() const override { return static_cast<int>(coefficients_.front().rows()); }
  int degree() const { return degree_; }  // the highest segment's: 1, 3 or 5
  int segmentDegree(int segment) const { return static_cast<int>(coefficients_.at(segment).cols()) - 1; }
  int segments() const { return static_cast<int>(coefficients_.size()); }
  double startTime() const override { return times_.front(); }
  double endTime() const override { return times_.back(); }
  const std::vector<double>& times() const { return times_; }

  // q^(k)(t), k = 0 … maxOrder (zero above the degree); at a point the segment to its right
  // (the last segment at the end). t within 1e-9 of the span of [t_0, t_m] is clamped.
  void derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const override;
  // The same on segment `segment` (extended beyond it): one-sided limits at the points.
  Eigen::MatrixXd segmentDerivatives(int segment, double t, int maxOrder) const;

 private:
  int degree_ = 1;
  std::vector<double> times_;
  std::vector<Eigen::MatrixXd> coefficients_;  // per segment: dof × (its degree + 1), q = Σ_k c_k s^k

  void segmentInto(int segment, double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const;
};

}  // namespace appell::trajectory
