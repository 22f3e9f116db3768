// Motion design: the move between fixed ends that minimizes a dynamic smoothness objective,
// within speed and generalized-force limits.
//
// The move is q(t) = q₀(t) + Δ(t): q₀ the given move (a piecewise polynomial of degree ≤ 9),
// Δ one clamped B-spline per joint of degree D = max(7, deg q₀, 2H + 1) whose knots are K
// evenly spaced ones and q₀'s own breakpoints. Δ and its first H derivatives vanish at both
// ends (and Δ at via times), so start, goal, their first H derivatives, the vias and the
// duration stay as given: Δ's control points are c = B z per joint, B an orthonormal basis of
// the control points that meet those conditions, and z the optimizer's variables.
//
// Objectives (J = ∫₀ᵀ f dt): f = E^(p) (energy_p, p = 1, 2, 3), |dQ/dt|² (torque_change: the
// minimum torque-change model of Uno, Kawato and Suzuki, Biol. Cybern. 61, 1989) or |Q|²
// (torque); Q includes gravity and the payload, the energies do not depend on them.
// J is summed by Gauss–Legendre quadrature on each of Δ's knot intervals with D − k + 7 nodes
// (k the highest derivative in f): D − k + 1 make it exact for the square of a degree-D
// spline's k-th derivative, f's leading term; the others are for its terms of higher degree
// (q̇⁶, 9 q̇² q̈², … in E^(2)): on the seed's gentlest move the sum agrees with one of 5× as
// many nodes to 10⁻¹⁰ (with D − k + 3 nodes it was 2·10⁻⁶ low).
//
// Gradient: q is linear in z, so with U_g = (q, q̇, …)(t_g) at node g and Φ_g(k, ·) = the k-th
// derivatives of Δ's basis at t_g times B,  ∂J/∂z_u = Σ_g w_g Σ_k ∂f/∂q_u^(k)(t_g) Φ_g(k, ·).
// The partial derivatives ∂f/∂q^(k) at each node come from central differences of the engine's
// f with steps h_k = 6·10⁻⁶ · max_{g,u} |q_u^(k)(t_g)| (roundoff ~ε/h, truncation ~h²); the
// rest is exact. The same holds for the limited generalized forces.
//
// Optimizer: NLopt (Johnson, "The NLopt nonlinear-optimization package"): L-BFGS without limits;
// SLSQP with limits, each |value| ≤ (1 − 10⁻⁶)·limit imposed at the quadrature nodes, the knots
// and the ends. After a solve each limit's local maxima on 32 points per knot interval are
// refined by golden-section search; those above the imposed bound join the constrained times
// and the solve resumes (an exchange method for the semi-infinite constraint), up to 10 rounds.
// A limit counts as met up to (1 + 10⁻⁶)·limit, and as active from (1 − 10⁻⁴)·limit.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/model.hpp"
#include "trajectory/bspline.hpp"
#include "trajectory/trajectory.hpp"

namespace appell::trajectory {

struct MotionObjective {
  enum class Kind { kEnergy, kTorqueChange, kTorque } kind = Kind::kEnergy;
  int order = 2;  // p of energy_p

  // The highest derivative of q the integrand contains.
  int highestDerivative() const { return kind == Kind::kEnergy ? order + 1 : kind == Kind::kTorqueChange ? 3 : 2; }
};

// Limits per coordinate (the model's joints that mimic none, in the URDF's order).
struct MotionLimits {
  bool position = false;                                 // the model's position ranges (mimic joints too)
  bool velocity = false;                                 // the model's speed limits (mimic joints too)
  std::vector<std::optional<double>> force, forceRate;  // |Q_u| ≤, |dQ_u/dt| ≤ (N·m or N, per s); empty: none
  bool any() const { return position || velocity || !force.empty() || !forceRate.empty(); }
};

// The given move's shape: what the correction's knots and degree must respect.
struct PiecewiseShape {
  int degree = 5;                       // of each piece
  std::vector<Breakpoint> breakpoints;  // inside the move
};

// The evaluations a design may take unless it says (max_iterations): 20 per variable, 500 to
// 10,000. SLSQP within limits needed about 19 per variable (the seed's move within its Q limits:
// 939 evaluations at 8 knots, 1,709 at 16), where 500 left the design infeasible.
inline int evaluationsFor(int variables) { return variables * 20 < 500 ? 500 : variables * 20 > 10'000 ? 10'000 : variables * 20; }

struct OptimizationSpec {
  MotionObjective objective;
  int knots = 4;                 // K: evenly spaced inside knots of the correction
  int hold = 2;                  // H: derivatives of the ends held (1 … 4)
  std::vector<double> viaTimes;  // inside times where the move keeps its value (s)
  MotionLimits limits;
  int maxEvaluations = -1;       // of J and its gradient; 0: J of the given move only; -1: evaluationsFor(variables)
  double tolerance = 1e-8;       // relative change of J at which the optimizer stops
  double maxSeconds = 60;
};

// A limit's value at one time.
struct LimitValue {
  std::string kind;   // "position", "velocity", "generalized_force", "generalized_force_rate"
  std::string joint;  // its name
  double time = 0, value = 0, limit = 0;
};

struct OptimizationReport {
  double objectiveStart = 0, objectiveEnd = 0;
  int iterations = 0;   // evaluations that lowered J while within the limits (steps taken)
  int evaluations = 0;  // of J (with or without its gradient)
  int budget = 0;       // the evaluations it was allowed (max_iterations, or evaluationsFor)
  int variables = 0;    // dof × free control points per joint
  double seconds = 0;
  // "converged" (J changed by less than the tolerance), "iteration_limit", "time_limit",
  // "stalled" (the optimizer stopped short of the tolerance), "infeasible" (a limit is exceeded,
  // e.g. where the held ends fix it: then nothing is solved).
  std::string status;
  bool limitsMetOnce = false;              // some move tried kept every limit, between the samples too (the answer is one)
  std::vector<LimitValue> activeLimits;    // limits reached within 10⁻⁴ at the end, one per limit (its largest)
  std::optional<LimitValue> worstViolation;  // "infeasible": the limit exceeded most
};

struct OptimizedMotion {
  std::shared_ptr<const BSpline> motion;  // the move, exactly q₀ + Δ, in user joint order
  OptimizationReport report;
};

// True once whoever asked has gone: the optimizer stops (OptimizationStopped).
using StopRequested = std::function<bool()>;
struct OptimizationStopped : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Optimizes `base` (dof = model.dof, over [0, T]) for `model`. Throws std::invalid_argument
// naming the spec's field ("knots: …", "hold: …", "limits: …") when the correction has no
// freedom or the request does not fit the move, "move: …" when the move itself is too rough for
// the objective (a breakpoint below C^(k−1)), "budget: …" when the design is too large.
OptimizedMotion optimizeMotion(const engine::Model& model, const Trajectory& base, const PiecewiseShape& shape,
                               const OptimizationSpec& spec, const StopRequested& stop = {});

// What the optimizer sees at the variables z (z.size() = the report's `variables`): J and
// its gradient by the scheme above, the constraint values (≤ 0 within the limits: two per
// limit and constrained time) and their gradients (a row each), and the move q₀ + Δ(z).
struct DesignEvaluation {
  double objective = 0;
  Eigen::VectorXd gradient, constraints;
  Eigen::MatrixXd constraintGradients;
  std::shared_ptr<const BSpline> motion;
};
DesignEvaluation evaluateDesign(const engine::Model& model, const Trajectory& base, const PiecewiseShape& shape,
                                const OptimizationSpec& spec, const Eigen::VectorXd& z);

}  // namespace appell::trajectory
