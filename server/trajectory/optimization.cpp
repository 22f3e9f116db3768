#include "trajectory/optimization.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <stdexcept>

#include "engine/evaluator.hpp"
#include "trajectory/validation.hpp"

namespace appell::trajectory {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr double kLimitMargin = 1e-6;  // limits imposed at (1 − margin)·limit, unless a held value is closer
constexpr double kFeasibility = 1e-6;  // a limit counts as met up to (1 + this)·limit
constexpr double kActive = 1e-4;       // a limit counts as active from (1 − this)·limit
constexpr int kCheckPointsPerInterval = 32;
// The quadrature nodes where the limits are imposed from the start, at most (spread evenly over
// them; the knots and ends as well): SLSQP's work grows with constraints × variables², and the
// peaks between them are added round by round. A move of 32 knots (363 nodes) took a minute.
constexpr int kMostConstrainedNodes = 64;
constexpr int kLeastCheckPoints = 256;  // over the move, however few its knot intervals
// A grid maximum is refined when it, or the parabola through it and its neighbours, comes
// within this of the limit: a peak between grid points rises above both by ~ h² |f''| / 8.
constexpr double kRefineWithin = 0.05;
// The quadrature's pieces: each knot interval is cut into pieces of at most 1/5 of the move, so
// that a design with few knots sums its objective as finely as the default 4 knots do (one
// interval over the whole move read ∫E^(2) of the seed's move 7e-4 off).
constexpr int kQuadraturePiecesPerMove = 5;
// The variables' scale is the move's size, but not below this (rad or m): a torque objective's
// best correction of a tiny move is not tiny (the arm gives way to gravity).
constexpr double kSmallestVariableScale = 1e-2;
constexpr int kExchangeRounds = 10;
constexpr int kRepairBisections = 12;  // of the way back into the limits: to 1/4096 of it
constexpr int kMaxCorrectionControlPoints = 256;
constexpr int kMaxVariables = 1200;
constexpr double kMaxJacobianEntries = 2e7;  // 160 MB of constraint gradients

// Gauss–Legendre nodes and weights on [0, 1] (Golub–Welsch: the nodes are the eigenvalues of
// the symmetric Jacobi matrix of the Legendre polynomials, the weights the squared first
// components of its unit eigenvectors).
void gaussLegendre(int n, std::vector<double>& nodes, std::vector<double>& weights) {
  Eigen::MatrixXd jacobi = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < n; ++i) jacobi(i, i - 1) = jacobi(i - 1, i) = i / std::sqrt(4.0 * i * i - 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(jacobi);
  nodes.resize(n);
  weights.resize(n);
  for (int i = 0; i < n; ++i) {
    nodes[i] = (1 + solver.eigenvalues()(i)) / 2;
    weights[i] = solver.eigenvectors()(0, i) * solver.eigenvectors()(0, i);  // 2 v² on [−1, 1], halved
  }
}

// One limit on the move: |multiplier · value + offset| ≤ limit, value = q̇, Q or dQ/dt of a
// coordinate, or its q for a position range (then limit the half range, and offset the mimic's
// offset less the range's centre, which reports add back).
struct LimitEntry {
  enum class Source { kSpeed, kForce, kForceRate, kPosition } source;
  int coordinate;
  double multiplier;
  double limit;
  std::string joint, kind;
  double offset = 0, centre = 0, lower = 0, upper = 0;  // a position's: its range as the URDF gives it
  // The ratio |value| / limit that SLSQP holds: 1 − margin, or up to 1 + feasibility where a value no
  // move changes (a held end, a via point's position) is that close to the limit already.
  double imposed = 1 - kLimitMargin;
  // The highest derivative of q its value depends on: q, q̇, Q (q̈), dQ/dt (q⃛).
  int highestDerivative() const {
    return source == Source::kPosition ? 0 : source == Source::kSpeed ? 1 : source == Source::kForce ? 2 : 3;
  }
  // The limit's value as reported: q itself, and the bound it nears, for a position.
  LimitValue reported(double time, double value) const {
    if (source != Source::kPosition) return {kind, joint, time, value, limit};
    return {kind, joint, time, value + centre, value >= 0 ? upper : lower};
  }
};

// A time where the move is evaluated: its base derivatives and how Δ's variables enter them.
struct Point {
  double time, weight;  // weight: the quadrature's (0: a constrained time only)
  bool constrained;     // the limits are imposed here
  Eigen::MatrixXd base; // dof × (K + 1): q₀^(k)(t)
  Eigen::MatrixXd phi;  // (K + 1) × f: Δ_u^(k)(t) = Σ_a phi(k, a) z_{u,a}
};

// The engine's integrand and generalized forces over many samples, kLanes at a time.
class Sampler {
 public:
  Sampler(const engine::Model& model, const MotionObjective& objective, int forceOrder)
      : model_(model), objective_(objective),
        evaluator_(model, objective.kind == MotionObjective::Kind::kEnergy ? objective.order : 0, forceOrder, options()),
        forceOrder_(forceOrder), qk_(engine::kLanes, Eigen::MatrixXd(model.nq, evaluator_.derivativeOrder() + 1)),
        user_(model.dof, evaluator_.derivativeOrder() + 1), force_(model.dof) {}

  int derivativeOrder() const { return evaluator_.derivativeOrder(); }
  // Per sample: f, then d^oQ_u/dt^o at row 1 + o·dof + u, o = 0 … forceOrder.
  int outputs() const { return 1 + model_.dof * (forceOrder_ + 1); }

  // out (outputs × count): the outputs of sample i, its user-order derivatives set by input(i, U).
  template <class Input>
  void run(int count, const Input& input, Eigen::MatrixXd& out) {
    out.resize(outputs(), count);
    const int order = derivativeOrder();
    for (int first = 0; first < count; first += engine::kLanes) {
      const int lanes = std::min(engine::kLanes, count - first);
      for (int l = 0; l < lanes; ++l) {
        input(first + l, user_);
        for (int k = 0; k <= order; ++k) engine::toJointValues(model_, user_.col(k), k, qk_[l].col(k));
      }
      evaluator_.evaluateLanes(qk_.data(), lanes);
      for (int l = 0; l < lanes; ++l) {
        const engine::SampleResult& r = evaluator_.result(l);
        auto column = out.col(first + l);
        for (int o = 0; o <= forceOrder_; ++o) {
          engine::toCoordinateForces(model_, r.generalizedForce.col(o), force_);
          column.segment(1 + o * model_.dof, model_.dof) = force_;
        }
        switch (objective_.kind) {
          case MotionObjective::Kind::kEnergy: column(0) = r.energy(objective_.order); break;
          case MotionObjective::Kind::kTorque: column(0) = column.segment(1, model_.dof).squaredNorm(); break;
          case MotionObjective::Kind::kTorqueChange: column(0) = column.segment(1 + model_.dof, model_.dof).squaredNorm(); break;
        }
      }
    }
  }

 private:
  static engine::EvaluatorOptions options() {
    engine::EvaluatorOptions o;
    o.highestParts = false;
    return o;
  }
  const engine::Model& model_;
  MotionObjective objective_;
  engine::Evaluator evaluator_;
  int forceOrder_;
  std::vector<Eigen::MatrixXd> qk_;
  Eigen::MatrixXd user_;
  Eigen::VectorXd force_;
};

// The distinct times of a knot vector, its ends included: the knot intervals' bounds.
std::vector<double> distinctKnots(const std::vector<double>& knots) {
  std::vector<double> out;
  for (double t : knots)
    if (out.empty() || t > out.back()) out.push_back(t);
  return out;
}

class Problem {
 public:
  Problem(const engine::Model& model, const Trajectory& base, const PiecewiseShape& shape, const OptimizationSpec& spec,
          const StopRequested& stop)
      : model_(model), base_(base), spec_(spec), stop_(stop), dof_(model.dof),
        sampler_(model, spec.objective, forceOrderFor(spec)) {
    duration_ = base.endTime();
    const int hold = spec.hold;
    if (hold < 1 || hold > 4) throw std::invalid_argument("hold: expected 1..4, got " + std::to_string(hold));
    if (spec.knots < 0 || spec.knots > 32) throw std::invalid_argument("knots: expected 0..32, got " + std::to_string(spec.knots));
    degree_ = std::max({7, shape.degree, 2 * hold + 1});
    buildLimits();
    // The integrand needs q^(k) bounded: q C^(k−1) at the move's own breakpoints.
    const int needed = std::max(spec.objective.highestDerivative(), fdOrdersFor(spec)) - 1;
    for (const Breakpoint& b : shape.breakpoints)
      if (b.continuity < needed)
        throw std::invalid_argument("move: at t = " + formatNumber(b.time, 6) + " s the move is only C^" + std::to_string(b.continuity) +
                                    " (a repeated knot), and the objective and limits need q^(" + std::to_string(needed + 1) +
                                    ") bounded, C^" + std::to_string(needed) + ": repeat that knot fewer times");
    buildCorrection(shape);
    const int order = sampler_.derivativeOrder();
    fdOrders_ = std::min(order, std::max(spec.objective.highestDerivative(), fdOrdersFor(spec)));
    // Quadrature: D − k + 7 Gauss–Legendre nodes on each knot interval (see the header).
    std::vector<double> nodes, weights;
    gaussLegendre(degree_ - spec.objective.highestDerivative() + 7, nodes, weights);
    const std::vector<double> breaks = distinctKnots(correction_->knots());
    for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
      const int pieces = std::max(1, static_cast<int>(std::ceil(kQuadraturePiecesPerMove * (breaks[i + 1] - breaks[i]) / duration_ - 1e-9)));
      const double h = (breaks[i + 1] - breaks[i]) / pieces;
      for (int k = 0; k < pieces; ++k)
        for (std::size_t j = 0; j < nodes.size(); ++j) addPoint(breaks[i] + h * (k + nodes[j]), h * weights[j]);
    }
    quadraturePoints_ = static_cast<int>(points_.size());
    if (!limits_.empty())
      for (int k = 0, chosen = std::min(quadraturePoints_, kMostConstrainedNodes); k < chosen; ++k)
        points_[static_cast<std::size_t>(k) * quadraturePoints_ / chosen].constrained = true;
    if (!limits_.empty())
      for (double t : breaks) addPoint(t, 0);  // the knots and both ends are constrained too
    // What SLSQP holds: a dense constraint Jacobian (constraints × variables), copied.
    if (variables() > kMaxVariables || static_cast<double>(constraints()) * variables() > kMaxJacobianEntries)
      throw std::invalid_argument("budget: the design has " + std::to_string(variables()) + " variables and " +
                                  std::to_string(constraints()) + " limit constraints (at most " + std::to_string(kMaxVariables) +
                                  " variables and " + formatNumber(kMaxJacobianEntries, 3) +
                                  " constraint gradients): fewer knots, limits or joints");
    // Steps of the central differences per derivative order, from the given move's scale.
    steps_.resize(fdOrders_ + 1);
    for (int k = 0; k <= fdOrders_; ++k) {
      double scale = 0;
      for (const Point& p : points_) scale = std::max(scale, p.base.col(k).cwiseAbs().maxCoeff());
      if (!(scale > 0)) scale = std::pow(duration_, -k);
      steps_[k] = 6e-6 * scale;
    }
    if (!limits_.empty()) imposeNearHeldValues();
  }

  int variables() const { return dof_ * free_; }
  // The size of the move: the largest distance of a joint from its start (rad or m), at least kSmallestVariableScale.
  double variableScale() const {
    double scale = kSmallestVariableScale;
    for (const Point& p : points_) scale = std::max(scale, (p.base.col(0) - points_.front().base.col(0)).cwiseAbs().maxCoeff());
    return scale;
  }
  bool limited() const { return !limits_.empty(); }
  int constraints() const {
    const auto constrained = std::count_if(points_.begin(), points_.end(), [](const Point& p) { return p.constrained; });
    return 2 * static_cast<int>(limits_.size()) * static_cast<int>(constrained);
  }

  // J and, with `gradient`, ∂J/∂z; the constraint values c (≤ 0 within the limits) and their
  // gradients (row-major, constraints × variables) when asked for. Cached per z.
  double objective(const double* z, double* gradient) {
    update(z, gradient != nullptr);
    if (gradient) std::copy(gradientJ_.data(), gradientJ_.data() + variables(), gradient);
    return J_ / scale_;
  }
  void constraintValues(const double* z, double* values, double* gradient) {
    update(z, gradient != nullptr);
    std::copy(c_.data(), c_.data() + c_.size(), values);
    if (gradient) std::copy(gradientC_.data(), gradientC_.data() + gradientC_.size(), gradient);
  }

  double startObjective() {
    const std::vector<double> zero(variables(), 0.0);
    update(zero.data(), false);
    scale_ = J_ > 0 && std::isfinite(J_) ? J_ : 1;
    return J_;
  }

  // A limit the held ends exceed whatever Δ is (positions always, speeds once H ≥ 1, Q once
  // H ≥ 2, dQ/dt once H ≥ 3), or a via point's position: the worst, if any.
  const std::optional<LimitValue>& heldEndViolation() const { return heldViolation_; }

  struct Peak {
    int limit;
    double time, ratio, value;  // ratio = |value| / limit
  };
  // Adds the times of the peaks where a limit exceeds its imposed bound; false when there are none.
  bool addViolatedTimes(const std::vector<Peak>& peaks) {
    if (2.0 * static_cast<double>(constraints()) * variables() > 2 * kMaxJacobianEntries) return false;
    const int before = constraints(), perTime = 2 * static_cast<int>(limits_.size());
    for (const Peak& p : peaks)  // within the budget of constraint gradients
      if (exceedsImposed(p) && static_cast<double>(constraints() + perTime) * variables() <= kMaxJacobianEntries) addTime(p.time);
    cached_ = false;
    if (constraints() == before) return false;
    lowestJ_ = std::numeric_limits<double>::infinity();  // steps count anew against the limits now imposed
    return true;
  }
  // Whether every peak keeps its imposed bound, to half the margin (SLSQP's iterates are within
  // its tolerance of it), and the limit to the report's tolerance: a round's end that may be the answer.
  bool withinLimits(const std::vector<Peak>& peaks) const {
    return std::all_of(peaks.begin(), peaks.end(), [&](const Peak& p) {
      return p.ratio <= std::min(limits_[p.limit].imposed + kLimitMargin / 2, 1 + kFeasibility);
    });
  }
  // Whether every peak keeps its limit to the report's tolerance: the given move as the report would judge it.
  static bool keepsLimits(const std::vector<Peak>& peaks) {
    return std::all_of(peaks.begin(), peaks.end(), [](const Peak& p) { return p.ratio <= 1 + kFeasibility; });
  }
  // Beyond the imposed bound by half the margin; at the limit itself, beyond it at all.
  bool exceedsImposed(const Peak& p) const {
    const double imposed = limits_[p.limit].imposed;
    return p.ratio > (imposed < 1 ? imposed + kLimitMargin / 2 : imposed);
  }

  // The local maxima of each limit's ratio on the check grid (kCheckPointsPerInterval points
  // per knot interval, kLeastCheckPoints over the move at least, and the end); those that may
  // reach the limit (kRefineWithin) refined by golden-section search between the grid neighbours.
  std::vector<Peak> limitPeaks(const Eigen::VectorXd& z) {
    const std::vector<double> breaks = distinctKnots(correction_->knots());
    const int intervals = static_cast<int>(breaks.size()) - 1;
    const int perInterval = std::max(kCheckPointsPerInterval, (kLeastCheckPoints + intervals - 1) / intervals);
    std::vector<double> grid;
    for (int i = 0; i < intervals; ++i)
      for (int j = 0; j < perInterval; ++j) grid.push_back(breaks[i] + (breaks[i + 1] - breaks[i]) * j / perInterval);
    grid.push_back(breaks.back());
    const Eigen::MatrixXd values = limitValues(z, grid);
    const int count = static_cast<int>(grid.size());
    std::vector<Peak> peaks;
    for (int e = 0; e < static_cast<int>(limits_.size()); ++e) {
      const auto ratio = [&](int i) { return std::abs(values(e, i)) / limits_[e].limit; };
      for (int i = 0; i < count; ++i) {
        const double r = ratio(i);
        if ((i > 0 && ratio(i - 1) > r) || (i + 1 < count && ratio(i + 1) >= r)) continue;
        double reach = r;  // the parabola's vertex through the neighbours (equal spacing assumed)
        if (i > 0 && i + 1 < count) {
          const double before = ratio(i - 1), after = ratio(i + 1), bend = 2 * r - before - after;
          if (bend > 0) reach = r + (after - before) * (after - before) / (8 * bend);
        }
        Peak peak{e, grid[i], r, values(e, i)};
        if (reach > 1 - kRefineWithin) refine(z, peak, grid[std::max(i - 1, 0)], grid[std::min(i + 1, count - 1)]);
        peaks.push_back(peak);
      }
    }
    return peaks;
  }

  // The largest value of each limit over the move (from limitPeaks), as LimitValues, with its ratio.
  std::vector<LimitValue> largestValues(const Eigen::VectorXd& z, std::vector<double>& ratios) {
    std::vector<LimitValue> out(limits_.size());
    ratios.assign(limits_.size(), -1);
    for (const Peak& p : limitPeaks(z))
      if (p.ratio > ratios[p.limit]) {
        ratios[p.limit] = p.ratio;
        out[p.limit] = limits_[p.limit].reported(p.time, p.value);
      }
    return out;
  }

  // The move q₀ + Δ(z) as one B-spline: Δ's knots hold q₀ exactly (its breakpoints are among
  // them, at the degree's multiplicity), so q₀'s control points are found by least squares on
  // D + 1 nodes per interval, exact to rounding (or taken as they are from a B-spline on the same knots).
  std::shared_ptr<const BSpline> motion(const Eigen::VectorXd& z) const {
    const Eigen::MatrixXd correction = (basis_ * zMatrix(z.data()).transpose()).transpose();  // dof × m
    return std::make_shared<BSpline>(degree_, correction_->knots(), baseControlPoints() + correction);
  }

  // J of any move over [0, T] by this quadrature.
  double integral(const Trajectory& motion) {
    Eigen::MatrixXd out;
    sampler_.run(quadraturePoints_, [&](int i, Eigen::MatrixXd& u) { motion.derivativesInto(points_[i].time, u.cols() - 1, u); }, out);
    double J = 0;
    for (int g = 0; g < quadraturePoints_; ++g) J += points_[g].weight * out(0, g);
    return J;
  }

  // Steps: evaluations that lowered J below every earlier one within the limits (the given
  // move's J, the first evaluation, is where they start). The best z of a round is kept.
  int iterations = 0, evaluations = 0;
  double bestJ = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best;
  void resetBest() { bestJ = std::numeric_limits<double>::infinity(); best.resize(0); }

 private:
  const engine::Model& model_;
  const Trajectory& base_;
  const OptimizationSpec& spec_;
  StopRequested stop_;
  int dof_, degree_ = 7, free_ = 0, fdOrders_ = 0, quadraturePoints_ = 0;
  double duration_ = 1, scale_ = 1;
  Sampler sampler_;
  std::shared_ptr<BSpline> correction_;  // Δ's knots (its control points unused)
  Eigen::MatrixXd basis_;                // m × f: B
  std::vector<LimitEntry> limits_;
  std::optional<LimitValue> heldViolation_;  // imposeNearHeldValues
  std::vector<Point> points_;
  std::vector<double> steps_;
  // The cache of update().
  bool cached_ = false, cachedGradient_ = false;
  Eigen::VectorXd z_, gradientJ_, c_;
  RowMatrix gradientC_;
  double J_ = 0;
  double lowestJ_ = std::numeric_limits<double>::infinity();  // of the evaluations within the limits, all rounds

  // The highest derivative the limited generalized forces contain.
  static int fdOrdersFor(const OptimizationSpec& spec) {
    return !spec.limits.forceRate.empty() ? 3 : !spec.limits.force.empty() ? 2 : 0;
  }

  static int forceOrderFor(const OptimizationSpec& spec) {
    const bool rate = spec.objective.kind == MotionObjective::Kind::kTorqueChange || !spec.limits.forceRate.empty();
    return rate ? 1 : 0;
  }

  Eigen::Map<const RowMatrix> zMatrix(const double* z) const {
    return {z, dof_, free_};  // row u: joint u's variables
  }

  // Δ's knots (K even ones and q₀'s breakpoints, merged) and the basis B of its control points
  // that vanish with H derivatives at the ends and at the via times.
  void buildCorrection(const PiecewiseShape& shape) {
    const double T = duration_;
    std::vector<std::pair<double, int>> inside;  // time, multiplicity
    for (int i = 1; i <= spec_.knots; ++i) inside.emplace_back(T * i / (spec_.knots + 1), 1);
    for (const Breakpoint& b : shape.breakpoints)
      inside.emplace_back(b.time, std::clamp(degree_ - b.continuity, 1, degree_));
    std::sort(inside.begin(), inside.end());
    std::vector<double> knots;
    for (std::size_t i = 0; i < inside.size();) {
      std::size_t j = i;
      int multiplicity = 0;
      while (j < inside.size() && inside[j].first - inside[i].first <= 1e-12 * T) multiplicity = std::max(multiplicity, inside[j++].second);
      if (inside[i].first > 1e-12 * T && inside[i].first < T * (1 - 1e-12)) knots.insert(knots.end(), multiplicity, inside[i].first);
      i = j;
    }
    const int m = static_cast<int>(knots.size()) + degree_ + 1;
    if (m > kMaxCorrectionControlPoints)
      throw std::invalid_argument("knots: the correction would have " + std::to_string(m) + " control points per joint (at most " +
                                  std::to_string(kMaxCorrectionControlPoints) + "): fewer knots or waypoints");
    correction_ = std::make_shared<BSpline>(degree_, BSpline::clampedKnots(degree_, 0, T, knots), Eigen::MatrixXd::Zero(1, m));
    // Clamped, Δ^(k)(0) depends on the first k + 1 control points only (and Δ^(k)(T) on the last
    // k + 1), triangularly: holding H derivatives at the ends is zeroing the first and last H + 1.
    // The via conditions on the others, one row each scaled to unit length, leave the null space B.
    const int hold = spec_.hold, inner = m - 2 * (hold + 1);
    if (inner <= 0) throw std::invalid_argument(noFreedom());
    Eigen::MatrixXd vias(spec_.viaTimes.size(), inner), value(1, m);
    for (std::size_t v = 0; v < spec_.viaTimes.size(); ++v) {
      correction_->basisInto(spec_.viaTimes[v], 0, value);
      vias.row(v) = value.middleCols(hold + 1, inner).normalized();
    }
    Eigen::MatrixXd innerBasis = Eigen::MatrixXd::Identity(inner, inner);
    if (vias.rows() > 0) {
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(vias, Eigen::ComputeFullV);
      svd.setThreshold(1e-10);
      innerBasis = svd.matrixV().rightCols(inner - svd.rank());
    }
    free_ = static_cast<int>(innerBasis.cols());
    if (free_ <= 0) throw std::invalid_argument(noFreedom());
    basis_ = Eigen::MatrixXd::Zero(m, free_);
    basis_.middleRows(hold + 1, inner) = innerBasis;
  }

  std::string noFreedom() const {
    return "knots: with " + std::to_string(spec_.knots) + " knots, hold " + std::to_string(spec_.hold) +
           (spec_.viaTimes.empty() ? "" : " and " + std::to_string(spec_.viaTimes.size()) + " via points") +
           " the move cannot change: give more knots";
  }

  void buildLimits() {
    const MotionLimits& l = spec_.limits;
    const std::vector<std::string> names = engine::coordinateNames(model_);
    std::vector<engine::JointLimits> jointLimits(dof_);
    engine::toCoordinateOrder(model_, model_.limits, jointLimits);
    if (!l.force.empty() && static_cast<int>(l.force.size()) != dof_)
      throw std::invalid_argument("limits: generalized_force needs " + std::to_string(dof_) + " values");
    if (!l.forceRate.empty() && static_cast<int>(l.forceRate.size()) != dof_)
      throw std::invalid_argument("limits: generalized_force_rate needs " + std::to_string(dof_) + " values");
    using Source = LimitEntry::Source;
    // a position range [lower, upper] as |m q + o − centre| ≤ half of it
    const auto addRange = [&](int u, double m, double o, const engine::JointLimits& r, const std::string& joint) {
      if (!std::isfinite(r.lower) || !std::isfinite(r.upper) || !(r.upper > r.lower)) return;
      const double centre = (r.lower + r.upper) / 2;
      limits_.push_back({Source::kPosition, u, m, (r.upper - r.lower) / 2, joint, "position", o - centre, centre, r.lower, r.upper});
    };
    for (int u = 0; u < dof_; ++u) {
      if (l.position) addRange(u, 1, 0, jointLimits[u], names[u]);
      if (l.velocity && std::isfinite(jointLimits[u].velocity))
        limits_.push_back({Source::kSpeed, u, 1, jointLimits[u].velocity, names[u], "velocity"});
      if (!l.force.empty() && l.force[u]) limits_.push_back({Source::kForce, u, 1, *l.force[u], names[u], "generalized_force"});
      if (!l.forceRate.empty() && l.forceRate[u])
        limits_.push_back({Source::kForceRate, u, 1, *l.forceRate[u], names[u], "generalized_force_rate"});
    }
    for (const engine::MimicJoint& mimic : engine::mimicJoints(model_)) {
      if (l.position) addRange(mimic.coordinate, mimic.multiplier, mimic.offset, mimic.limits, mimic.joint);
      if (l.velocity && std::isfinite(mimic.limits.velocity))  // a mimic joint moves |m| times as fast as its leader
        limits_.push_back({Source::kSpeed, mimic.coordinate, mimic.multiplier, mimic.limits.velocity, mimic.joint, "velocity"});
    }
  }

  // A constrained time, unless one is there already.
  void addTime(double t) {
    const auto known = std::find_if(points_.begin(), points_.end(), [&](const Point& p) { return std::abs(p.time - t) <= 1e-9 * duration_; });
    if (known == points_.end()) addPoint(t, 0);
    else known->constrained = true;
  }

  // A point of the quadrature (weight > 0, constrained as the constructor decides) or a constrained time.
  void addPoint(double t, double weight) {
    const int order = sampler_.derivativeOrder();
    Point p{t, weight, weight == 0, base_.derivatives(t, order), {}};
    Eigen::MatrixXd basis(order + 1, basis_.rows());
    correction_->basisInto(t, order, basis);
    p.phi = basis * basis_;
    points_.push_back(std::move(p));
  }

  // q^(k) at point p for the variables z.
  void motionAt(const Point& p, const double* z, Eigen::MatrixXd& u) const { u = p.base + zMatrix(z) * p.phi.transpose(); }

  double limitValue(const LimitEntry& e, const Eigen::MatrixXd& u, const Eigen::Ref<const Eigen::VectorXd>& out) const {
    switch (e.source) {
      case LimitEntry::Source::kPosition: return e.multiplier * u(e.coordinate, 0) + e.offset;
      case LimitEntry::Source::kSpeed: return e.multiplier * u(e.coordinate, 1);
      case LimitEntry::Source::kForce: return out(1 + e.coordinate);
      case LimitEntry::Source::kForceRate: return out(1 + dof_ + e.coordinate);
    }
    return 0;
  }

  void update(const double* z, bool withGradient) {
    const int n = variables();
    if (cached_ && (cachedGradient_ || !withGradient) && std::equal(z, z + n, z_.data())) return;
    if (stop_ && stop_()) throw nlopt::forced_stop();
    ++evaluations;
    z_ = Eigen::Map<const Eigen::VectorXd>(z, n);
    const int count = static_cast<int>(points_.size());
    const int inputs = dof_ * (fdOrders_ + 1), perPoint = withGradient ? 1 + 2 * inputs : 1;
    std::vector<Eigen::MatrixXd> motion(count);
    for (int g = 0; g < count; ++g) motionAt(points_[g], z, motion[g]);
    Eigen::MatrixXd out;
    sampler_.run(count * perPoint, [&](int i, Eigen::MatrixXd& u) {
      const int g = i / perPoint, r = i % perPoint;
      u = motion[g];
      if (r == 0) return;
      const int input = (r - 1) / 2, k = input / dof_, joint = input % dof_;
      u(joint, k) += (r % 2 == 1 ? 1 : -1) * steps_[k];
    }, out);

    // J and its gradient: Σ_g w_g f_g, Σ_g w_g (∂f/∂U_g) Φ_g.
    J_ = 0;
    RowMatrix gradient = RowMatrix::Zero(dof_, free_);  // the layout of z
    Eigen::MatrixXd partial(dof_, fdOrders_ + 1);
    // The partial derivatives of output o at point g with respect to U_g (dof × orders).
    const auto partialOf = [&](int g, int o, Eigen::MatrixXd& d) {
      for (int k = 0; k <= fdOrders_; ++k)
        for (int u = 0; u < dof_; ++u) {
          const int column = g * perPoint + 1 + 2 * (k * dof_ + u);
          d(u, k) = (out(o, column) - out(o, column + 1)) / (2 * steps_[k]);
        }
    };
    for (int g = 0; g < quadraturePoints_; ++g) {
      J_ += points_[g].weight * out(0, g * perPoint);
      if (!withGradient) continue;
      partialOf(g, 0, partial);
      gradient += points_[g].weight * partial * points_[g].phi.topRows(fdOrders_ + 1);
    }
    if (!std::isfinite(J_)) J_ = std::numeric_limits<double>::max();
    gradientJ_ = Eigen::Map<const Eigen::VectorXd>(gradient.data(), n) / scale_;

    // Constraints: ±value/limit − imposed ≤ 0 for each limit at each constrained time.
    const int limits = static_cast<int>(limits_.size());
    c_.resize(constraints());
    if (withGradient) gradientC_.setZero(c_.size(), n);
    RowMatrix d(dof_, free_);  // one constraint's gradient, in the layout of z
    for (int g = 0, constrained = 0; g < count; ++g) {
      if (!points_[g].constrained) continue;
      for (int e = 0; e < limits; ++e) {
        const LimitEntry& entry = limits_[e];
        const int row = 2 * (constrained * limits + e);
        if (heldAt(points_[g], entry)) {  // no move changes it (heldEndViolation reports it): no constraint
          c_(row) = c_(row + 1) = -1;
          continue;
        }
        const double value = limitValue(entry, motion[g], out.col(g * perPoint)) / entry.limit;
        c_(row) = value - entry.imposed;
        c_(row + 1) = -value - entry.imposed;
        if (!withGradient) continue;
        if (entry.source == LimitEntry::Source::kSpeed || entry.source == LimitEntry::Source::kPosition) {
          d.setZero();
          d.row(entry.coordinate) = entry.multiplier * points_[g].phi.row(entry.source == LimitEntry::Source::kSpeed ? 1 : 0);
        } else {
          partialOf(g, 1 + (entry.source == LimitEntry::Source::kForceRate ? dof_ : 0) + entry.coordinate, partial);
          d.noalias() = partial * points_[g].phi.topRows(fdOrders_ + 1);
        }
        const Eigen::Map<const Eigen::RowVectorXd> flat(d.data(), n);
        gradientC_.row(row) = flat / entry.limit;
        gradientC_.row(row + 1) = -flat / entry.limit;
      }
      ++constrained;
    }
    cached_ = true;
    cachedGradient_ = withGradient;
    // A step counts when it meets the imposed bounds (as SLSQP's iterates do, to its tolerance).
    if (c_.size() == 0 || c_.maxCoeff() <= 1e-9) {
      if (J_ < bestJ) {
        bestJ = J_;
        best = z_;
      }
      if (J_ < lowestJ_) {
        if (evaluations > 1) ++iterations;
        lowestJ_ = J_;
      }
    }
  }

  // Whether the correction leaves the limit's value at point p as it is (a held end, a via
  // point's position): what the limit depends on, q to q^(k), does not move there.
  static bool heldAt(const Point& p, const LimitEntry& e) {
    using Source = LimitEntry::Source;
    const Eigen::Index first = e.source == Source::kSpeed ? 1 : 0;
    const Eigen::Index last = e.highestDerivative();
    if (last >= p.phi.rows()) return false;
    return p.phi.middleRows(first, last - first + 1).cwiseAbs().maxCoeff() <= 1e-12;
  }

  // The values no move changes: each limit at the ends (positions always, speeds once H ≥ 1, Q
  // once H ≥ 2, dQ/dt once H ≥ 3) and a position at the via points. One beyond the limit makes
  // the design infeasible (heldViolation_); one within the margin of it (a move that starts at a
  // joint's bound) raises that limit's imposed bound to the limit, since Δ, held there with its
  // first H derivatives, cannot move the values next to it inside by the margin but by
  // distorting the whole move.
  void imposeNearHeldValues() {
    std::vector<double> times = {0.0, duration_};
    times.insert(times.end(), spec_.viaTimes.begin(), spec_.viaTimes.end());
    const Eigen::MatrixXd values = limitValues(Eigen::VectorXd::Zero(variables()), times);
    double worstRatio = 1 + kFeasibility;
    for (std::size_t e = 0; e < limits_.size(); ++e) {
      LimitEntry& entry = limits_[e];
      using Source = LimitEntry::Source;
      if (spec_.hold < entry.highestDerivative()) continue;
      const std::size_t kept = entry.source == Source::kPosition ? times.size() : 2;  // a via point keeps its position only
      for (std::size_t i = 0; i < kept; ++i) {
        const double ratio = std::abs(values(e, i)) / entry.limit;
        if (ratio > entry.imposed) entry.imposed = std::min(std::max(ratio, 1.0), 1 + kFeasibility);
        if (ratio > worstRatio) {
          worstRatio = ratio;
          heldViolation_ = entry.reported(times[i], values(e, i));
        }
      }
    }
  }

  // The value of every limit (rows) at each of `times` (columns) for the variables z.
  Eigen::MatrixXd limitValues(const Eigen::VectorXd& z, const std::vector<double>& times) {
    if (stop_ && stop_()) throw OptimizationStopped("stopped: whoever asked has gone");
    const int order = sampler_.derivativeOrder();
    Eigen::MatrixXd basis(order + 1, basis_.rows());
    std::vector<Eigen::MatrixXd> motion(times.size());
    for (std::size_t i = 0; i < times.size(); ++i) {
      correction_->basisInto(times[i], order, basis);
      motion[i] = base_.derivatives(times[i], order) + zMatrix(z.data()) * (basis * basis_).transpose();
    }
    Eigen::MatrixXd out, values(limits_.size(), times.size());
    sampler_.run(static_cast<int>(times.size()), [&](int i, Eigen::MatrixXd& u) { u = motion[i]; }, out);
    for (std::size_t e = 0; e < limits_.size(); ++e)
      for (std::size_t i = 0; i < times.size(); ++i) values(e, i) = limitValue(limits_[e], motion[i], out.col(i));
    return values;
  }

  // Golden-section search for the largest ratio of peak.limit in [a, b] (to 10⁻⁹ of b − a).
  void refine(const Eigen::VectorXd& z, Peak& peak, double a, double b) {
    const double golden = (std::sqrt(5.0) - 1) / 2;
    const auto at = [&](double t) {
      const double value = limitValues(z, {t})(peak.limit, 0);
      if (std::abs(value) / limits_[peak.limit].limit > peak.ratio) peak = {peak.limit, t, std::abs(value) / limits_[peak.limit].limit, value};
      return std::abs(value);
    };
    double x1 = b - golden * (b - a), x2 = a + golden * (b - a), f1 = at(x1), f2 = at(x2);
    for (int i = 0; i < 44; ++i) {
      if (f1 < f2) {
        a = x1, x1 = x2, f1 = f2, x2 = a + golden * (b - a), f2 = at(x2);
      } else {
        b = x2, x2 = x1, f2 = f1, x1 = b - golden * (b - a), f1 = at(x1);
      }
    }
  }

  Eigen::MatrixXd baseControlPoints() const {
    if (const auto* spline = dynamic_cast<const BSpline*>(&base_))
      if (spline->degree() == degree_ && spline->knots() == correction_->knots()) return spline->controlPoints();
    const std::vector<double> breaks = distinctKnots(correction_->knots());
    std::vector<double> nodes, weights;
    gaussLegendre(degree_ + 1, nodes, weights);
    const int m = static_cast<int>(basis_.rows()), rows = static_cast<int>((breaks.size() - 1) * nodes.size());
    Eigen::MatrixXd collocation(rows, m), values(rows, dof_), basis(1, m), q(dof_, 1);
    int row = 0;
    for (std::size_t i = 0; i + 1 < breaks.size(); ++i)
      for (double s : nodes) {
        const double t = breaks[i] + (breaks[i + 1] - breaks[i]) * s;
        correction_->basisInto(t, 0, basis);
        base_.derivativesInto(t, 0, q);
        collocation.row(row) = basis;
        values.row(row++) = q.col(0).transpose();
      }
    return collocation.colPivHouseholderQr().solve(values).transpose();
  }
};

// What NLopt works on: y = z / scale, so that the variables are of order one whatever the
// size of the move (L-BFGS's first step and SLSQP's tolerances assume that).
struct ScaledProblem {
  Problem& problem;
  double scale;
  std::vector<double> z;
};

double objectiveCallback(unsigned n, const double* y, double* gradient, void* data) {
  auto& s = *static_cast<ScaledProblem*>(data);
  for (unsigned i = 0; i < n; ++i) s.z[i] = s.scale * y[i];
  const double J = s.problem.objective(s.z.data(), gradient);
  if (gradient)
    for (unsigned i = 0; i < n; ++i) gradient[i] *= s.scale;
  return J;
}

void constraintCallback(unsigned m, double* values, unsigned n, const double* y, double* gradient, void* data) {
  auto& s = *static_cast<ScaledProblem*>(data);
  for (unsigned i = 0; i < n; ++i) s.z[i] = s.scale * y[i];
  s.problem.constraintValues(s.z.data(), values, gradient);
  if (gradient)
    for (std::size_t i = 0; i < std::size_t{m} * n; ++i) gradient[i] *= s.scale;
}

}  // namespace

OptimizedMotion optimizeMotion(const engine::Model& model, const Trajectory& base, const PiecewiseShape& shape,
                               const OptimizationSpec& spec, const StopRequested& stop) {
  const auto started = std::chrono::steady_clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(); };
  const double T = base.endTime();
  for (std::size_t v = 0; v < spec.viaTimes.size(); ++v)
    if (!(spec.viaTimes[v] > 0 && spec.viaTimes[v] < T))
      throw std::invalid_argument("via times: " + formatNumber(spec.viaTimes[v]) + " s is not inside the move");
  Problem problem(model, base, shape, spec, stop);
  OptimizationReport report;
  report.variables = problem.variables();
  const int budget = spec.maxEvaluations >= 0 ? spec.maxEvaluations : evaluationsFor(problem.variables());
  report.budget = budget;
  try {
    report.objectiveStart = problem.startObjective();
  } catch (const nlopt::forced_stop&) {
    throw OptimizationStopped("stopped: whoever asked has gone");
  }
  if (!std::isfinite(report.objectiveStart))
    throw std::invalid_argument("objective: not finite for the given move (it is too large for double precision)");
  Eigen::VectorXd z = Eigen::VectorXd::Zero(problem.variables());
  report.objectiveStart = problem.integral(*problem.motion(z));  // by the route objectiveEnd takes: equal when the move stays
  nlopt::result result = nlopt::SUCCESS;
  const std::optional<LimitValue>& heldEnds = problem.heldEndViolation();
  // The answer is the move of least J among those that keep every limit between the samples
  // too (limitPeaks): the given move, when it does, and each round's end. A round that runs
  // out of evaluations or time, or stops short, then never gives a move that breaks a limit
  // or one worse than the given move.
  Eigen::VectorXd kept;
  double keptJ = std::numeric_limits<double>::infinity();
  bool lastWithin = true;  // the last round's end keeps the limits
  const auto consider = [&](const Eigen::VectorXd& candidate, double J, bool withinLimits) {
    if (withinLimits && J < keptJ) kept = candidate, keptJ = J;
  };
  if (!heldEnds) consider(z, report.objectiveStart, !problem.limited() || Problem::keepsLimits(problem.limitPeaks(z)));
  if (budget > 0 && !heldEnds) {
    double tolerance = spec.tolerance;
    lastWithin = false;
    for (int round = 0; round < kExchangeRounds; ++round) {
      const int remaining = budget - problem.evaluations;
      const double time = spec.maxSeconds - seconds();
      if (remaining <= 0 || time <= 0) {
        result = remaining <= 0 ? nlopt::MAXEVAL_REACHED : nlopt::MAXTIME_REACHED;
        break;
      }
      nlopt::opt opt(problem.limited() ? nlopt::LD_SLSQP : nlopt::LD_LBFGS, problem.variables());
      ScaledProblem scaled{problem, problem.variableScale(), std::vector<double>(problem.variables())};
      opt.set_min_objective(objectiveCallback, &scaled);
      if (problem.limited())
        opt.add_inequality_mconstraint(constraintCallback, &scaled, std::vector<double>(problem.constraints(), 1e-10));
      opt.set_ftol_rel(tolerance);
      opt.set_maxeval(remaining);
      opt.set_maxtime(time);
      problem.resetBest();
      std::vector<double> x(z.size());
      for (Eigen::Index i = 0; i < z.size(); ++i) x[i] = z(i) / scaled.scale;
      double value = 0;
      try {
        result = opt.optimize(x, value);
      } catch (const nlopt::forced_stop&) {
        if (stop && stop()) throw OptimizationStopped("stopped: whoever asked has gone");
        throw;
      } catch (const nlopt::roundoff_limited&) {
        result = nlopt::FTOL_REACHED;  // no further progress possible in double precision
      } catch (const std::runtime_error&) {
        result = nlopt::FAILURE;  // kept: the best move seen so far
      }
      // The best move that met the limits (all of them, for L-BFGS); else where the optimizer ended.
      const bool metImposed = problem.best.size() > 0;
      z = metImposed ? problem.best : (scaled.scale * Eigen::Map<const Eigen::VectorXd>(x.data(), x.size())).eval();
      const std::vector<Problem::Peak> peaks = problem.limited() ? problem.limitPeaks(z) : std::vector<Problem::Peak>{};
      lastWithin = problem.withinLimits(peaks);
      consider(z, problem.integral(*problem.motion(z)), lastWithin);  // every candidate's J by the one route
      if (!problem.limited()) break;
      // SLSQP stops by the objective's change alone: stopped while still outside the limits (a
      // loose tolerance), it resumes with a tighter one.
      const bool stoppedShort = !metImposed && (result == nlopt::FTOL_REACHED || result == nlopt::XTOL_REACHED);
      if (stoppedShort) tolerance = std::max(tolerance * 1e-2, 1e-15);
      if (!problem.addViolatedTimes(peaks) && !stoppedShort) break;
    }
  }
  // The last round's end breaks a limit (out of evaluations or time between exchange rounds):
  // the way from the best kept move towards it, as far as the limits allow, found by bisection
  // (speeds and positions are linear in z, so the moves within them on it are one stretch from
  // the kept end), is the answer when it lowers the objective.
  const bool stoppedOutside = problem.limited() && !lastWithin && kept.size() > 0;
  if (stoppedOutside) {
    const Eigen::VectorXd from = kept, towards = z - kept;
    double inside = 0, outside = 1;
    for (int step = 0; step < kRepairBisections; ++step) {
      const double middle = (inside + outside) / 2;
      (problem.withinLimits(problem.limitPeaks(from + middle * towards)) ? inside : outside) = middle;
    }
    const Eigen::VectorXd repaired = from + inside * towards;
    if (inside > 0) consider(repaired, problem.integral(*problem.motion(repaired)), true);
  }
  if (kept.size() > 0) z = kept;
  OptimizedMotion out;
  out.motion = problem.motion(z);
  report.objectiveEnd = budget == 0 ? report.objectiveStart : problem.integral(*out.motion);
  report.evaluations = problem.evaluations;
  report.iterations = budget == 0 ? 0 : problem.iterations;
  report.limitsMetOnce = !heldEnds && (!problem.limited() || kept.size() > 0);
  report.status = budget == 0 || result == nlopt::MAXEVAL_REACHED ? "iteration_limit"
                  : result == nlopt::MAXTIME_REACHED                         ? "time_limit"
                  : result == nlopt::FAILURE || stoppedOutside              ? "stalled"
                                                                             : "converged";
  if (heldEnds) {
    report.status = "infeasible";
    report.worstViolation = heldEnds;
  } else if (problem.limited()) {
    std::vector<double> ratios;
    const std::vector<LimitValue> peaks = problem.largestValues(z, ratios);
    double worst = 0;
    for (std::size_t e = 0; e < peaks.size(); ++e) {
      if (ratios[e] >= 1 - kActive && ratios[e] <= 1 + kFeasibility) report.activeLimits.push_back(peaks[e]);
      if (ratios[e] > 1 + kFeasibility && ratios[e] > worst) {
        worst = ratios[e];
        report.worstViolation = peaks[e];
      }
    }
    // Out of evaluations or time before any move kept the limits: the status says so (more may find one).
    if (report.worstViolation && report.status != "iteration_limit" && report.status != "time_limit") report.status = "infeasible";
  }
  report.seconds = seconds();
  out.report = std::move(report);
  return out;
}

DesignEvaluation evaluateDesign(const engine::Model& model, const Trajectory& base, const PiecewiseShape& shape,
                                const OptimizationSpec& spec, const Eigen::VectorXd& z) {
  Problem problem(model, base, shape, spec, {});
  if (z.size() != problem.variables())
    throw std::invalid_argument("z: expected " + std::to_string(problem.variables()) + " variables, got " + std::to_string(z.size()));
  DesignEvaluation out;
  out.gradient.resize(z.size());
  out.objective = problem.objective(z.data(), out.gradient.data());
  out.constraints.resize(problem.constraints());
  RowMatrix gradients(problem.constraints(), z.size());
  problem.constraintValues(z.data(), out.constraints.data(), gradients.data());
  out.constraintGradients = gradients;
  out.motion = problem.motion(z);
  return out;
}

}  // namespace appell::trajectory
