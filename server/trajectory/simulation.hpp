// A motion found by integrating the equations of motion of order p = 1, 2, 3 forward in time
// (engine/forward_dynamics.hpp) from initial positions, velocities and — from order 2 on —
// accelerations (and jerks), driven by a law of d^(p−1)τ/dt^(p−1): torques at order 1, torque
// rates at order 2, their rates at order 3.
//
// Integration: Boost.Odeint's Dormand–Prince 5(4) with step-size control (absolute and relative
// error `tolerance` per step) and dense output at the requested times. The state is
// (u, u̇, …, u^(p); τ, …, τ^(p−2); W): the coordinates' derivatives, the applied generalized
// force's lower derivatives (integrated from the law, starting at the values the initial
// state implies) and the work W = ∫ τ·u̇ dt that the energy balance is checked against.
// Above u^(p), the samples' derivatives come from the equations of the orders above:
// u^(k+1) = M⁻¹(d^(k−1)τ/dt^(k−1) − b_k), k = p, …, with the law's derivatives.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/model.hpp"
#include "trajectory/trajectory.hpp"

namespace appell::trajectory {

// τ_c(t) = Σ_k coefficients(c, k) t^k per coordinate (t in s), for every t.
class TimePolynomial final : public Trajectory {
 public:
  explicit TimePolynomial(Eigen::MatrixXd coefficients) : coefficients_(std::move(coefficients)) {}
  int dof() const override { return static_cast<int>(coefficients_.rows()); }
  double startTime() const override { return -std::numeric_limits<double>::infinity(); }
  double endTime() const override { return std::numeric_limits<double>::infinity(); }
  void derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const override;

 private:
  Eigen::MatrixXd coefficients_;  // dof × (degree + 1)
};

// A law through given values: WaypointSpline's C^8 spline of degree 9, its end derivatives 1…4
// those of the polynomial through the nearest min(5, N) values at each end, so that values of a
// polynomial of degree ≤ min(4, N − 1) (a constant, a ramp) give that polynomial back.
// times: N ≥ 2 strictly increasing (s); values: dof × N. Throws std::invalid_argument as
// WaypointSpline does ("times: …").
std::shared_ptr<const Trajectory> interpolatingLaw(const Eigen::VectorXd& times, const Eigen::MatrixXd& values);

struct SimulationSpec {
  int order = 1;                           // p = 1, 2 or 3
  double duration = 1;                     // s; the motion runs over [0, duration]
  Eigen::MatrixXd initial;                 // dof × (p + 1): u^(0..p) at t = 0, coordinates
  std::shared_ptr<const Trajectory> law;   // d^(p−1)τ/dt^(p−1) over [0, duration]; null: zero
  double tolerance = 1e-9;                 // per step, absolute and relative
  int maxSteps = 100'000;                  // accepted steps at most
};

// The first time a joint (any moving joint, mimics included) leaves its position or speed limits.
struct LimitEvent {
  int joint = -1;       // model order
  std::string kind;     // "position_limit" or "velocity_limit"
  double time = 0;      // s, to 1e-9 of the duration
  double limit = 0;     // the limit it crosses, rad or m (per s)
};

struct SimulationReport {
  int steps = 0;                 // accepted steps
  int rejected = 0;              // steps the error control took again with a smaller size
  double worstError = 0;         // the largest error estimate of an accepted step, in tolerances (≤ 1)
  double energyResidual = 0;     // max |E^(0) + V − E^(0)(0) − V(0) − W| over the samples, J
  double energyScale = 0;        // max of |W|, |E^(0)|, |V − V(0)| over the samples, J
  std::vector<Eigen::VectorXd> initialForce;  // τ^(k)(0), k = 0..p−2, implied by the initial state
  std::vector<LimitEvent> events;
};

// Why a simulation stopped: a step failed, the state blew up or M became singular.
class SimulationError : public std::runtime_error {
 public:
  SimulationError(const std::string& message, double time, int coordinate)
      : std::runtime_error(message), time(time), coordinate(coordinate) {}
  double time;      // s
  int coordinate;   // the coordinate concerned, -1 if none
};

class SimulatedMotion final : public Trajectory {
 public:
  // Integrates `spec` for `model` and keeps u^(0..derivatives) at `times` (each within
  // [0, duration] up to rounding, any order; before 0 the initial state). Throws std::invalid_argument for a bad spec (sizes, order,
  // tolerance ≤ 0, a law that does not cover the duration) and SimulationError.
  SimulatedMotion(const engine::Model& model, const SimulationSpec& spec, std::vector<double> times, int derivatives);

  int dof() const override { return dof_; }
  double startTime() const override { return 0; }
  double endTime() const override { return duration_; }
  // Only at the times given (exactly); other t throw std::out_of_range.
  void derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const override;

  const SimulationReport& report() const { return report_; }

 private:
  int dof_;
  double duration_;
  std::vector<double> times_;           // sorted
  std::vector<Eigen::MatrixXd> samples_;  // per sorted time: dof × (derivatives + 1)
  SimulationReport report_;
};

}  // namespace appell::trajectory
