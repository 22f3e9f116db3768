// A clamped B-spline per joint: how optimized moves come back, and how planners that work in
// B-splines hand moves over.
//
//   q(t) = Σ_i N_{i,d}(t) P_i,   i = 0 … m − 1,
//
// N_{i,d} the B-spline basis of degree d on the knots u_0 ≤ … ≤ u_{m+d} (Cox–de Boor
// recursion). Clamped: the first d + 1 knots are the start time and the last d + 1 the end
// time, so q(u_0) = P_0 and q(u_{m+d}) = P_{m−1}. A knot of multiplicity μ inside leaves q
// C^(d−μ) there. Derivatives are exact: q^(k) = Σ_i N_{i,d}^(k)(t) P_i, with the basis
// derivatives from the same recursion (de Boor, "A Practical Guide to Splines", ch. X).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "trajectory/trajectory.hpp"

namespace appell::trajectory {

// A time where a piecewise-polynomial motion's pieces meet, and the highest derivative that
// is continuous there.
struct Breakpoint {
  double time;     // s
  int continuity;  // q^(0 … continuity) continuous
};

class BSpline final : public Trajectory {
 public:
  static constexpr int kMaxDegree = 11;

  // degree 1 … kMaxDegree; knots clamped (see above), non-decreasing, start < end, each inside
  // knot of multiplicity ≤ degree; controlPoints: dof × (knots − degree − 1). Throws
  // std::invalid_argument naming the argument ("degree: …", "knots: …", "control points: …").
  BSpline(int degree, std::vector<double> knots, Eigen::MatrixXd controlPoints);

  int dof() const override { return static_cast<int>(controlPoints_.rows()); }
  int degree() const { return degree_; }
  const std::vector<double>& knots() const { return knots_; }
  const Eigen::MatrixXd& controlPoints() const { return controlPoints_; }
  double startTime() const override { return knots_.front(); }
  double endTime() const override { return knots_.back(); }

  // The distinct inside knots with the continuity there.
  std::vector<Breakpoint> breakpoints() const;

  // q^(k)(t), k = 0 … maxOrder (zero above the degree). At an inside knot the piece to its
  // right is used. t within 1e-9 (end − start) of [start, end] is clamped to it; farther
  // outside, or not finite, throws std::out_of_range.
  void derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const override;

  // The basis functions' derivatives at t: column i of `out` (maxOrder + 1 rows, one per order
  // k, and controlPoints().cols() columns) = N_i^(k)(t). Same t as derivativesInto.
  void basisInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const;

  // The clamped knots of degree `degree` on [start, end] with `interior` inside knots (each
  // repeated per its multiplicity, increasing, strictly inside).
  static std::vector<double> clampedKnots(int degree, double start, double end, const std::vector<double>& interior);

  // The knot span [u_s, u_{s+1}) that holds t (d ≤ s ≤ m − 1), and the derivatives of the d + 1
  // basis functions that are nonzero there: ders[k][j] = N_{s−d+j}^(k)(t), k ≤ min(maxOrder, d).
  // Same t as derivativesInto.
  int spanAndBasis(double t, int maxOrder, double (&ders)[kMaxDegree + 1][kMaxDegree + 1]) const;

 private:
  int degree_;
  std::vector<double> knots_;
  Eigen::MatrixXd controlPoints_;  // dof × m
};

}  // namespace appell::trajectory
