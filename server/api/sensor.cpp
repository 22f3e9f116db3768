#include "api/sensor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "api/csv_table.hpp"

#include "api/json_fields.hpp"
#include "api/trajectory_request.hpp"
#include "engine/evaluator.hpp"

namespace appell::api {
namespace {

// The accelerometer's readings at `times` (within the trajectory), kLanes samples per kernel call.
class Readings {
 public:
  Readings(const SensorSpec& s, const engine::Model& model, const SampledTrajectory& trajectory)
      : model_(model),
        trajectory_(trajectory),
        evaluator_(model, 0, 0, {.highestParts = false, .accelerometers = {{s.body, s.point, s.axis, s.gravity}}}),
        user_(model.dof, evaluator_.derivativeOrder() + 1),
        qk_(engine::kLanes, Eigen::MatrixXd(model.nq, evaluator_.derivativeOrder() + 1)) {}

  // m/s², one per time
  Eigen::VectorXd at(const Eigen::VectorXd& times) {
    const int count = static_cast<int>(times.size()), order = evaluator_.derivativeOrder();
    Eigen::VectorXd out(count);
    for (int first = 0; first < count; first += engine::kLanes) {
      const int lanes = std::min(engine::kLanes, count - first);
      for (int l = 0; l < lanes; ++l) {
        trajectory_.motion->derivativesInto(times(first + l), order, user_);
        for (int k = 0; k <= order; ++k) engine::toJointValues(model_, user_.col(k), k, qk_[l].col(k));
      }
      evaluator_.evaluateLanes(qk_.data(), lanes);
      for (int l = 0; l < lanes; ++l) out(first + l) = evaluator_.result(l).accelerometer(0);
    }
    return out;
  }

 private:
  const engine::Model& model_;
  const SampledTrajectory& trajectory_;
  engine::Evaluator evaluator_;
  Eigen::MatrixXd user_;              // one sample in user joint order
  std::vector<Eigen::MatrixXd> qk_;   // kLanes samples in model order
};

// "measured": {"times", "values"} or {"csv"} (time, value; or a logger's CSV with "columns":
// {"time": NAME, "value": NAME} and "units": {"time"}): N × 2 (time in s, value).
Eigen::MatrixXd readMeasured(const json& m, const std::string& ptr, const TrajectoryLimits& limits) {
  expectKeys(m, ptr, {"times", "values", "csv", "columns", "units"});
  Eigen::MatrixXd series;
  if (const json* csv = member(m, ptr, "csv")) {
    if (member(m, ptr, "times") != nullptr || member(m, ptr, "values") != nullptr)
      invalidValue(ptr + "/csv", "give either \"csv\" or \"times\" with \"values\", not both");
    const json* columns = member(m, ptr, "columns");
    const CsvTable table = readCsvTable(readString(*csv, ptr + "/csv"), ptr + "/csv", columns ? -1 : 2, "time, value", limits.maxSamples);
    series = table.rows;
    CsvUnits units = readCsvUnits(member(m, ptr, "units"), ptr + "/units", false);
    if (columns) {  // a logger's file: the columns named, each a number in every row
      const std::string at = ptr + "/columns";
      expectKeys(expectObject(*columns, at), at, {"time", "value"});
      const std::string& time = readString(required(*columns, at, "time"), at + "/time");
      series.resize(table.rows.rows(), 2);
      series.col(0) = csvFiniteColumn(table, csvColumn(table, time, at + "/time"), ptr + "/csv");
      series.col(1) = csvFiniteColumn(table, csvColumn(table, readString(required(*columns, at, "value"), at + "/value"), at + "/value"),
                                      ptr + "/csv");
      if (const double named = csvTimeUnitOfName(time); !units.timeGiven && named > 0) units.time = named;
    }
    series.col(0) *= units.time;
  } else {
    if (m.contains("columns") || m.contains("units")) invalidValue(ptr + "/columns", "\"columns\" and \"units\" apply to \"csv\" only");
    const Eigen::VectorXd times = readVector(required(m, ptr, "times"), ptr + "/times");
    if (times.size() > limits.maxSamples)
      invalidValue(ptr + "/times", "more than " + std::to_string(limits.maxSamples) + " samples");
    series.resize(times.size(), 2);
    series.col(0) = times;
    series.col(1) = readVector(required(m, ptr, "values"), ptr + "/values", static_cast<int>(times.size()), "one per time");
  }
  if (series.rows() < 3) invalidValue(ptr, "expected at least 3 measured samples");
  readTimes(series.col(0), member(m, ptr, "csv") ? ptr + "/csv" : ptr + "/times", 3, limits.maxSamples);
  return series;
}

double rms(const Eigen::VectorXd& x) { return std::sqrt(x.squaredNorm() / static_cast<double>(x.size())); }

double correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::ArrayXd da = a.array() - a.mean(), db = b.array() - b.mean();
  const double denominator = std::sqrt((da * da).sum() * (db * db).sum());
  return denominator > 0 ? (da * db).sum() / denominator : 0.0;
}

}  // namespace

SensorSpec readSensor(const json& field, const engine::Model& model, const TrajectoryLimits& limits) {
  const std::string ptr = "/sensor";
  expectKeys(field, ptr, {"link", "point", "axis", "gravity", "measured"});
  SensorSpec s;
  s.link = readString(required(field, ptr, "link"), ptr + "/link");
  const engine::Frame* frame = engine::findFrame(model, s.link);
  if (frame == nullptr) invalidValue(ptr + "/link", "no link named \"" + s.link + "\" in the model");
  if (frame->body < 0) invalidValue(ptr + "/link", "link \"" + s.link + "\" is fixed to the base: it reads gravity only");
  s.body = frame->body;
  const Eigen::Vector3d point = readVector(required(field, ptr, "point"), ptr + "/point", 3, "x, y, z");
  const Eigen::Vector3d axis = readVector(required(field, ptr, "axis"), ptr + "/axis", 3, "x, y, z");
  if (axis.norm() < 1e-12) invalidValue(ptr + "/axis", "expected a non-zero measuring axis");
  s.point = frame->placement * point;
  s.axis = frame->placement.linear() * axis.stableNormalized();
  if (const json* g = member(field, ptr, "gravity")) {
    if (!g->is_boolean()) throw ApiError(400, "invalid_field", ptr + "/gravity", "expected true or false");
    s.gravity = g->get<bool>();
  }
  if (const json* m = member(field, ptr, "measured")) s.measured = readMeasured(*m, ptr + "/measured", limits);
  return s;
}

json sensorResponse(const SensorSpec& s, const engine::Model& model, const SampledTrajectory& trajectory) {
  Readings readings(s, model, trajectory);
  const Eigen::VectorXd reading = readings.at(Eigen::Map<const Eigen::VectorXd>(trajectory.time.data(), trajectory.time.size()));
  // The motion's own results are finite (they were checked first): a reading that is not comes from the point.
  if (!reading.allFinite())
    throw ApiError(422, "non_finite_result", "/sensor/point", "the reading is not finite: the point is too far for double precision");
  json out = {{"link", s.link},
              {"gravity", s.gravity},
              {"reading", std::vector<double>(reading.data(), reading.data() + reading.size())},
              {"unit", "m/s^2"}};
  if (!s.measured) return out;

  const std::string ptr = "/sensor/measured";
  const Eigen::VectorXd given = s.measured->col(0), values = s.measured->col(1);
  const double start = trajectory.motion->startTime(), end = trajectory.motion->endTime();
  const double slack = 1e-9 * std::max(1.0, end - start);
  const auto within = [&](const Eigen::VectorXd& t, double shift, double tolerance) {
    return (t.array() >= start + shift - tolerance).all() && (t.array() <= end + shift + tolerance).all();
  };
  // A trajectory read from a log or from stamps has its times relative to its first (its
  // fit.time_offset): measured times that lie in its span only on the log's clock (the same
  // logger's) are taken relative to that first time too. On that clock a time near 1.7e9 s
  // carries its rounding (a few 1e-7 s), allowed for, and the times are then clamped to the span.
  const double offset = trajectory.fit.is_object() ? trajectory.fit.value("time_offset", 0.0) : 0.0;
  const double clockSlack = slack + 8 * std::numeric_limits<double>::epsilon() * std::abs(offset);
  const bool onLogClock = offset != 0 && !within(given, 0, slack) && within(given, offset, clockSlack);
  Eigen::VectorXd times = given;
  if (onLogClock) times = (given.array() - offset).cwiseMax(start).cwiseMin(end);
  for (Eigen::Index i = 0; i < times.size(); ++i)
    if (times(i) < start - slack || times(i) > end + slack)
      invalidValue(ptr, "measured time " + json(given(i)).dump() + " s is outside the trajectory [" + json(start).dump() +
                            ", " + json(end).dump() + "] s" +
                            (offset != 0 ? " (and outside [" + json(start + offset).dump() + ", " + json(end + offset).dump() +
                                               "] s, that span on the clock of the trajectory's log: fit.time_offset added)"
                                         : ""));
  // The model delayed by `shift` at the measured times in [from, to] whose delayed time lies in
  // the trajectory, and those measurements.
  auto modelAt = [&](double shift, double from, double to) {
    Eigen::VectorXd t(times.size()), y(times.size());
    Eigen::Index used = 0;
    for (Eigen::Index i = 0; i < times.size(); ++i) {
      if (times(i) < from || times(i) > to || times(i) - shift < start - slack || times(i) - shift > end + slack) continue;
      t(used) = std::clamp(times(i) - shift, start, end);
      y(used++) = values(i);
    }
    return std::pair<Eigen::VectorXd, Eigen::VectorXd>{readings.at(t.head(used)), y.head(used)};
  };
  const double infinity = std::numeric_limits<double>::infinity();
  const auto [predicted, measured] = modelAt(0.0, -infinity, infinity);
  const Eigen::VectorXd residual = measured - predicted;
  // Best delay of the measurement behind the model: the RMSE minimum over shifts within a
  // quarter of the span, on a grid of 401 shifts searched coarse to fine: every tenth, then the
  // ten on either side of the best of those (42 evaluations of the series instead of 401), then
  // refined between the grid's points. The shifts are compared on the same measurements, those
  // inside the trajectory at every shift tried (the middle half of the span): a shift that moved
  // some past an end would be judged without them, and could hide an outlier there. Its RMSE is
  // then taken on every measurement inside the trajectory at that shift, and the shift kept if
  // that is lower than the RMSE without one.
  const double span = times(times.size() - 1) - times(0), reach = 0.25 * span;
  const double from = times(0) + reach, to = times(times.size() - 1) - reach;
  const auto compared = [&](double shift) {
    const auto [m, y] = modelAt(shift, from, to);
    return rms(y - m);
  };
  double bestShift = 0;
  if (modelAt(0.0, from, to).first.size() >= 3) {
    double best = compared(0.0);
    int bestStep = 0;
    const auto consider = [&](int step) {
      const double shift = reach * step / 200.0, e = compared(shift);
      if (e < best) best = e, bestShift = shift, bestStep = step;
    };
    for (int step = -200; step <= 200; step += 10) consider(step);
    const int coarse = bestStep;
    for (int step = std::max(-200, coarse - 9); step <= std::min(200, coarse + 9); ++step)
      if (step % 10 != 0) consider(step);
    // Then between the grid's neighbours of the best: golden-section search, 25 evaluations (to
    // 1e-5 of a grid step), keeping a shift only where the RMSE is lower still.
    const auto rmseAt = [&](double shift) {
      const double e = compared(shift);
      if (e < best) best = e, bestShift = shift;
      return e;
    };
    const double h = reach / 200.0, golden = (std::sqrt(5.0) - 1) / 2;
    double a = bestShift - h, b = bestShift + h, x1 = b - golden * (b - a), x2 = a + golden * (b - a);
    double f1 = rmseAt(x1), f2 = rmseAt(x2);
    for (int i = 0; i < 23; ++i) {
      if (f1 < f2) b = x2, x2 = x1, f2 = f1, x1 = b - golden * (b - a), f1 = rmseAt(x1);
      else a = x1, x1 = x2, f1 = f2, x2 = a + golden * (b - a), f2 = rmseAt(x2);
    }
  }
  const auto [atBest, measuredAtBest] = modelAt(bestShift, -infinity, infinity);
  double bestRmse = rms(measuredAtBest - atBest);
  if (!(bestRmse < rms(residual))) bestShift = 0, bestRmse = rms(residual);  // no better than none
  if (!residual.allFinite() || !std::isfinite(rms(residual)) || !std::isfinite(correlation(predicted, measured)))
    throw ApiError(422, "non_finite_result", ptr,
                   "the comparison with the measured values is not finite: they are too large for double precision");
  out["measured"] = {{"time", std::vector<double>(times.data(), times.data() + times.size())},
                     {"time_offset", onLogClock ? offset : 0.0},  // taken from the measured times given
                     {"value", std::vector<double>(values.data(), values.data() + values.size())},
                     {"model", std::vector<double>(predicted.data(), predicted.data() + predicted.size())},
                     {"residual", std::vector<double>(residual.data(), residual.data() + residual.size())},
                     {"rmse", rms(residual)},
                     {"correlation", correlation(predicted, measured)},
                     {"best_time_shift", bestShift},
                     {"rmse_at_best_shift", bestRmse},
                     {"note", "best_time_shift δ: the measurement at t matches the model at t − δ"}};
  return out;
}

}  // namespace appell::api
