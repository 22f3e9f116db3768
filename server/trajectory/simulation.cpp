#include "trajectory/simulation.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <functional>

#include "engine/data.hpp"
#include "engine/evaluator.hpp"
#include "engine/forward_dynamics.hpp"
#include "engine/forward_kinematics.hpp"
#include "trajectory/spline.hpp"

namespace appell::trajectory {
namespace {

namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;

std::string seconds(double t) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g s", t);
  return text;
}

// Odeint's error checker (the error of a step relative to tolerance · (1 + |x| + dt |ẋ|),
// component-wise, its maximum) that also keeps what it found, for the report.
struct ErrorRecord {
  double last = 0;
  int rejected = 0;
};
class RecordingErrorChecker {
 public:
  using Base = odeint::default_error_checker<double, odeint::range_algebra, odeint::default_operations>;
  explicit RecordingErrorChecker(double tolerance = 1e-6, ErrorRecord* record = nullptr)
      : base_(tolerance, tolerance), record_(record) {}
  template <class X, class Deriv, class Err, class Time>
  double error(odeint::range_algebra& algebra, const X& x, const Deriv& dxdt, Err& err, Time dt) const {
    return recorded(base_.error(algebra, x, dxdt, err, dt));
  }
  template <class X, class Deriv, class Err, class Time>
  double error(const X& x, const Deriv& dxdt, Err& err, Time dt) const {
    return recorded(base_.error(x, dxdt, err, dt));
  }

 private:
  double recorded(double e) const {
    // A trial step that overflowed has no error estimate (NaN), which odeint's controller, testing
    // e > 1, would accept: it is rejected as far too large, and the step shrinks.
    if (!std::isfinite(e)) e = 1e10;
    record_->last = e;
    if (!(e <= 1)) ++record_->rejected;
    return e;
  }
  Base base_;
  ErrorRecord* record_;
};

using Stepper = odeint::dense_output_runge_kutta<
    odeint::controlled_runge_kutta<odeint::runge_kutta_dopri5<State>, RecordingErrorChecker>>;

// Derivatives 1..4 at one end of the polynomial through the nearest min(5, N) values.
Eigen::MatrixXd endDerivatives(const Eigen::VectorXd& times, const Eigen::MatrixXd& values, bool start) {
  const int n = static_cast<int>(times.size()), k = std::min(5, n);
  const int first = start ? 0 : n - k, end = start ? 0 : n - 1;
  const double te = times(end), h = times(first + k - 1) - times(first);
  Eigen::MatrixXd vandermonde(k, k), y(k, values.rows());
  for (int i = 0; i < k; ++i) {
    const double s = (times(first + i) - te) / h;
    for (int j = 0; j < k; ++j) vandermonde(i, j) = std::pow(s, j);
    y.row(i) = values.col(first + i).transpose();
  }
  const Eigen::MatrixXd c = vandermonde.fullPivLu().solve(y);  // c(j, :) s^j, s = (t − te)/h
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(values.rows(), 4);
  double factorial = 1;
  for (int m = 1; m < k && m <= 4; ++m) {
    factorial *= m;
    d.col(m - 1) = factorial * c.row(m).transpose() / std::pow(h, m);
  }
  return d;
}

}  // namespace

void TimePolynomial::derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const {
  const int degree = static_cast<int>(coefficients_.cols()) - 1;
  for (int k = 0; k <= maxOrder; ++k)
    for (int c = 0; c < dof(); ++c) {
      double value = 0;  // Horner over d^k/dt^k Σ_m a_m t^m = Σ_{m≥k} a_m m!/(m−k)! t^(m−k)
      for (int m = degree; m >= k; --m) {
        double falling = 1;
        for (int j = m - k + 1; j <= m; ++j) falling *= j;
        value = value * t + coefficients_(c, m) * falling;
      }
      out(c, k) = value;
    }
}

std::shared_ptr<const Trajectory> interpolatingLaw(const Eigen::VectorXd& times, const Eigen::MatrixXd& values) {
  if (times.size() < 2) throw std::invalid_argument("times: expected at least 2");
  for (Eigen::Index i = 1; i < times.size(); ++i)
    if (!(times(i) > times(i - 1))) throw std::invalid_argument("times: must increase strictly");
  return std::make_shared<WaypointSpline>(times, values, endDerivatives(times, values, true),
                                          endDerivatives(times, values, false));
}

SimulatedMotion::SimulatedMotion(const engine::Model& model, const SimulationSpec& spec, std::vector<double> times,
                                 int derivatives)
    : dof_(model.dof), duration_(spec.duration) {
  const int p = spec.order, n = model.dof;
  if (p < 1 || p > 3) throw std::invalid_argument("order: expected 1, 2 or 3");
  if (!(spec.duration > 0) || !std::isfinite(spec.duration)) throw std::invalid_argument("duration: expected > 0");
  if (!(spec.tolerance > 0)) throw std::invalid_argument("tolerance: expected > 0");
  if (spec.initial.rows() != n || spec.initial.cols() != p + 1)
    throw std::invalid_argument("initial: expected dof × (order + 1) values");
  if (spec.law && (spec.law->dof() != n || spec.law->startTime() > 0 ||
                   spec.law->endTime() < spec.duration * (1 - 1e-12)))
    throw std::invalid_argument("law: it must give every coordinate over [0, duration]");
  const int kept = std::max(derivatives, 2);  // q̈ at least, for the kinetic energy
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  times_ = times;

  // The law d^(p−1)τ/dt^(p−1) and its derivatives 0..order at t (clamped into the law's span).
  Eigen::MatrixXd law = Eigen::MatrixXd::Zero(n, kept + 1);
  const auto lawAt = [&](double t, int order) {
    if (!spec.law) return;
    t = std::clamp(t, spec.law->startTime(), spec.law->endTime());
    spec.law->derivativesInto(t, order, law.leftCols(order + 1));
  };

  // State (u^(0..p); τ^(0..p−2); W), column-major blocks of n.
  const int motionSize = n * (p + 1), forceStart = motionSize, workIndex = motionSize + n * (p - 1);
  State x0(workIndex + 1, 0.0);
  Eigen::Map<Eigen::MatrixXd>(x0.data(), n, p + 1) = spec.initial;
  if (p >= 2) {  // τ^(k)(0), k ≤ p − 2, from the initial state (d^kQ/dt^k reads u^(0..k+2))
    engine::Evaluator inverse(model, 0, p - 2);
    Eigen::MatrixXd joints(model.nq, p + 1);
    for (int k = 0; k <= p; ++k) engine::toJointValues(model, spec.initial.col(k), k, joints.col(k));
    inverse.evaluate(joints);
    for (int k = 0; k <= p - 2; ++k) {
      Eigen::VectorXd force(n);
      engine::toCoordinateForces(model, inverse.result(0).generalizedForce.col(k), force);
      Eigen::Map<Eigen::VectorXd>(x0.data() + forceStart + n * k, n) = force;
      report_.initialForce.push_back(force);
    }
  }

  engine::ForwardDynamics dynamics(model, p);
  const auto solve = [&](engine::ForwardDynamics& fd, const Eigen::Ref<const Eigen::MatrixXd>& u,
                         const Eigen::Ref<const Eigen::VectorXd>& force, double t) -> const Eigen::VectorXd& {
    try {
      return fd.solve(u, force);
    } catch (const engine::SingularMassMatrix& e) {
      throw SimulationError(std::string(e.what()) + " at t = " + seconds(t), t, e.coordinate);
    }
  };
  const auto equations = [&](const State& x, State& dxdt, double t) {
    lawAt(t, 0);
    const Eigen::Map<const Eigen::MatrixXd> u(x.data(), n, p + 1);
    const Eigen::VectorXd& highest = solve(dynamics, u, law.col(0), t);
    std::copy(x.begin() + n, x.begin() + motionSize, dxdt.begin());
    std::copy(highest.data(), highest.data() + n, dxdt.begin() + n * p);
    for (int k = 0; k <= p - 2; ++k) {
      double* rate = dxdt.data() + forceStart + n * k;
      if (k < p - 2) std::copy(x.begin() + forceStart + n * (k + 1), x.begin() + forceStart + n * (k + 2), rate);
      else std::copy(law.data(), law.data() + n, rate);
    }
    const double* tau = p == 1 ? law.data() : x.data() + forceStart;
    double power = 0;
    for (int c = 0; c < n; ++c) power += tau[c] * x[n + c];
    dxdt[workIndex] = power;
  };

  // Limits of every moving joint: q_i = m_i u_c + o_i, |q̇_i| = |m_i u̇_c|.
  std::vector<bool> positionEvent(model.nq, false), speedEvent(model.nq, false);
  const auto violations = [&](const State& x, int i) {
    const engine::JointLimits& limit = model.limits[i];
    const double q = model.multiplier[i] * x[model.coordinate[i]] + model.offset[i];
    const double speed = std::abs(model.multiplier[i] * x[n + model.coordinate[i]]);
    const double range = std::isfinite(limit.upper - limit.lower) ? limit.upper - limit.lower : 1.0;
    return std::pair<bool, bool>{q > limit.upper + 1e-12 * range || q < limit.lower - 1e-12 * range,
                                 speed > limit.velocity * (1 + 1e-12)};
  };

  ErrorRecord record;
  Stepper stepper{odeint::controlled_runge_kutta<odeint::runge_kutta_dopri5<State>, RecordingErrorChecker>(
      RecordingErrorChecker(spec.tolerance, &record))};
  const double end = spec.duration;
  // The first step, 1 ms, or shorter where the initial state moves fast: a hundredth of a
  // radian (or metre) by its speed, then by its acceleration (a first trial step that moves a
  // joint by 1e7 rad can be accepted by the relative error test and overflow in the next).
  double firstStep = std::min(end, 1e-3);
  for (int c = 0; c < n; ++c) {
    const double speed = std::abs(x0[n + c]), acceleration = p >= 2 ? std::abs(x0[2 * n + c]) : 0.0;
    if (speed > 0) firstStep = std::min(firstStep, 1e-2 / speed);
    if (acceleration > 0) firstStep = std::min(firstStep, std::sqrt(2e-2 / acceleration));
  }
  stepper.initialize(x0, 0.0, firstStep);

  State scratch(x0.size());
  const auto checkLimits = [&](double before, double after, const State& x) {
    for (int i = 0; i < model.nq; ++i) {
      const auto [position, speed] = violations(x, i);
      for (const auto& [crossed, seen, kind] :
           {std::tuple{position, &positionEvent, "position_limit"}, std::tuple{speed, &speedEvent, "velocity_limit"}}) {
        if (!crossed || (*seen)[i]) continue;
        (*seen)[i] = true;
        double lo = before, hi = after;  // the first violation lies in (lo, hi]
        while (hi - lo > 1e-9 * end) {
          const double mid = 0.5 * (lo + hi);
          stepper.calc_state(mid, scratch);
          const auto [p2, s2] = violations(scratch, i);
          (std::string(kind) == "position_limit" ? p2 : s2) ? hi = mid : lo = mid;
        }
        const engine::JointLimits& limit = model.limits[i];
        if (hi > before) stepper.calc_state(hi, scratch);
        const State& at = hi > before ? scratch : x;  // before any step (t = 0) only x is known
        const double q = model.multiplier[i] * at[model.coordinate[i]] + model.offset[i];
        const double bound = std::string(kind) == "velocity_limit" ? limit.velocity : q > limit.upper ? limit.upper : limit.lower;
        report_.events.push_back({i, kind, hi, bound});
      }
    }
  };
  const auto blownUp = [&](const State& x, double t) {
    int worst = -1;
    double largest = 0;
    for (int k = 0; k <= p; ++k)
      for (int c = 0; c < n; ++c) {
        const double v = std::abs(x[n * k + c]);
        if (!std::isfinite(v) || v > 1e100) {
          throw SimulationError("the motion blew up at t = " + seconds(t) + " (a derivative of order " +
                                    std::to_string(k) + " is " + (std::isfinite(v) ? "above 1e100" : "not finite") + ")",
                                t, c);
        }
        if (v > largest) largest = v, worst = c;
      }
    return worst;
  };

  // The states at the sample times, as the steps pass them.
  std::vector<State> states(times_.size());
  std::size_t next = 0;
  const auto emitUpTo = [&](double t, bool last) {
    for (; next < times_.size() && (times_[next] <= t || last); ++next) {
      // At or before the start (times within rounding of it) the state is the initial one.
      if (times_[next] <= 0) states[next] = x0;
      else if (times_[next] == stepper.current_time()) states[next] = stepper.current_state();
      else {
        states[next].resize(x0.size());
        stepper.calc_state(times_[next], states[next]);
      }
    }
  };
  checkLimits(0, 0, x0);
  emitUpTo(0, false);
  State inside(x0.size());
  while (end - stepper.current_time() > 1e-12 * end) {
    const double t = stepper.current_time();
    if (t + stepper.current_time_step() > end) stepper.initialize(stepper.current_state(), t, end - t);
    if (report_.steps >= spec.maxSteps)
      throw SimulationError("the integration needed more than " + std::to_string(spec.maxSteps) + " steps and stopped at t = " +
                                seconds(t) + " of " + seconds(end) + "; loosen \"tolerance\" or shorten \"duration\"",
                            t, blownUp(stepper.current_state(), t));
    try {
      stepper.do_step(equations);
    } catch (const odeint::step_adjustment_error&) {
      throw SimulationError("no step size met the tolerance at t = " + seconds(t) + "; the motion is too fast or stiff there", t,
                            blownUp(stepper.current_state(), t));
    }
    ++report_.steps;
    report_.worstError = std::max(report_.worstError, record.last);
    blownUp(stepper.current_state(), stepper.current_time());
    // Limits at four points of the step's dense output: a joint that leaves and comes back
    // within one step is caught unless it does so within a quarter of it.
    const double before = stepper.previous_time(), after = stepper.current_time();
    for (int quarter = 1; quarter <= 4; ++quarter) {
      const double at = quarter == 4 ? after : before + (after - before) * quarter / 4;
      if (quarter < 4) stepper.calc_state(at, inside);
      checkLimits(before + (after - before) * (quarter - 1) / 4, at, quarter < 4 ? inside : stepper.current_state());
    }
    emitUpTo(stepper.current_time(), false);
  }
  emitUpTo(end, true);
  report_.rejected = record.rejected;

  // Each sample: u^(0..p) from the integration, then u^(k+1) = M⁻¹(τ^(k−1) − b_k) for k = p..kept−1.
  std::vector<std::unique_ptr<engine::ForwardDynamics>> above;
  for (int k = p + 1; k < kept; ++k) above.push_back(std::make_unique<engine::ForwardDynamics>(model, k));
  // The energy balance: E^(0) + V − (E^(0) + V)(0) = W, V = −Σ m_i g·c_i.
  engine::Evaluator kinetic(model, 0, 0);
  engine::Data data(model);
  Eigen::MatrixXd joints = Eigen::MatrixXd::Zero(model.nq, 3);
  const auto mechanicalEnergy = [&](const double* u) {  // u, u̇ of the coordinates
    for (int k = 0; k < 2; ++k)
      engine::toJointValues(model, Eigen::Map<const Eigen::VectorXd>(u + n * k, n), k, joints.col(k));
    kinetic.evaluate(joints);
    engine::forwardKinematics(model, data, joints.col(0));
    double potential = 0;
    for (int i = 0; i < model.nq; ++i)
      potential -= model.body[i].mass * model.gravity.dot(data.bodyPose[i] * model.body[i].com);
    return std::pair<double, double>{kinetic.result(0).energy(0), potential};
  };
  const auto [kinetic0, potential0] = mechanicalEnergy(x0.data());
  samples_.reserve(times_.size());
  for (std::size_t s = 0; s < times_.size(); ++s) {
    const double t = times_[s];
    Eigen::MatrixXd u(n, kept + 1);
    u.leftCols(p + 1) = Eigen::Map<const Eigen::MatrixXd>(states[s].data(), n, p + 1);
    lawAt(t, kept - p);
    for (int k = p; k < kept; ++k)
      u.col(k + 1) = k == p ? solve(dynamics, u.leftCols(p + 1), law.col(0), t)
                            : solve(*above[k - p - 1], u.leftCols(k + 1), law.col(k - p), t);
    const auto [kineticNow, potentialNow] = mechanicalEnergy(states[s].data());
    const double work = states[s][workIndex];
    report_.energyResidual =
        std::max(report_.energyResidual, std::abs(kineticNow + potentialNow - kinetic0 - potential0 - work));
    report_.energyScale = std::max({report_.energyScale, std::abs(work), kineticNow, std::abs(potentialNow - potential0)});
    samples_.push_back(u.leftCols(derivatives + 1));
  }
}

void SimulatedMotion::derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const {
  const auto at = std::lower_bound(times_.begin(), times_.end(), t);
  if (at == times_.end() || *at != t)
    throw std::out_of_range("a simulated motion is known at its sample times only, not at t = " + seconds(t));
  const Eigen::MatrixXd& sample = samples_[at - times_.begin()];
  const int given = std::min<int>(maxOrder + 1, static_cast<int>(sample.cols()));
  out.leftCols(given) = sample.leftCols(given);
  out.rightCols(maxOrder + 1 - given).setZero();
}

}  // namespace appell::trajectory
