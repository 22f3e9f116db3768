#include "api/sensor.hpp"

#include <cmath>

#include "api/csv_table.hpp"

#include "api/json_fields.hpp"
#include "engine/motion_derivatives.hpp"

namespace appell::api {
namespace {

// The reading at time t: (ẍ − g) · R a, with x = c + R (p − c_body) the sensor's point.
// `user` and `qk` are buffers: nq × 3, the motion in user and in model joint order.
double readingAt(const engine::Model& model, engine::Data& data, const SensorSpec& s, const SampledTrajectory& trajectory,
                 double t, Eigen::MatrixXd& user, Eigen::MatrixXd& qk) {
  trajectory.motion->derivativesInto(t, 2, user);
  for (int i = 0; i < model.nq; ++i) qk.row(i) = user.row(model.userIndex[i]);
  engine::motionDerivatives(model, data, qk);
  const Eigen::Matrix3d& r = data.rotationDerivative[s.body][0];
  const Eigen::Vector3d offset = s.point - model.body[s.body].com;
  Eigen::Vector3d accel = data.comDerivative[s.body][2] + data.rotationDerivative[s.body][2] * offset;
  if (s.gravity) accel -= model.gravity;
  return accel.dot(r * s.axis);
}

// "measured": {"times", "values"} or {"csv"}: N × 2 (time, value).
Eigen::MatrixXd readMeasured(const json& m, const std::string& ptr, const TrajectoryLimits& limits) {
  expectKeys(m, ptr, {"times", "values", "csv"});
  Eigen::MatrixXd series;
  if (const json* csv = member(m, ptr, "csv")) {
    if (member(m, ptr, "times") != nullptr || member(m, ptr, "values") != nullptr)
      invalidValue(ptr + "/csv", "give either \"csv\" or \"times\" with \"values\", not both");
    series = readCsvTable(readString(*csv, ptr + "/csv"), ptr + "/csv", 2, "time, value", limits.maxSamples).rows;
  } else {
    const Eigen::VectorXd times = readVector(required(m, ptr, "times"), ptr + "/times");
    if (times.size() > limits.maxSamples)
      invalidValue(ptr + "/times", "more than " + std::to_string(limits.maxSamples) + " samples");
    series.resize(times.size(), 2);
    series.col(0) = times;
    series.col(1) = readVector(required(m, ptr, "values"), ptr + "/values", static_cast<int>(times.size()));
  }
  if (series.rows() < 3) invalidValue(ptr, "expected at least 3 measured samples");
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
  const engine::Frame* frame = nullptr;
  for (const engine::Frame& f : model.frames)
    if (f.name == s.link) frame = &f;
  if (frame == nullptr) invalidValue(ptr + "/link", "no link named \"" + s.link + "\" in the model");
  if (frame->body < 0) invalidValue(ptr + "/link", "link \"" + s.link + "\" is fixed to the base: it reads gravity only");
  s.body = frame->body;
  const Eigen::Vector3d point = readVector(required(field, ptr, "point"), ptr + "/point", 3);
  const Eigen::Vector3d axis = readVector(required(field, ptr, "axis"), ptr + "/axis", 3);
  if (axis.norm() < 1e-12) invalidValue(ptr + "/axis", "expected a non-zero measuring axis");
  s.point = frame->placement * point;
  s.axis = frame->placement.linear() * axis.normalized();
  if (const json* g = member(field, ptr, "gravity")) {
    if (!g->is_boolean()) throw ApiError(400, "invalid_field", ptr + "/gravity", "expected true or false");
    s.gravity = g->get<bool>();
  }
  if (const json* m = member(field, ptr, "measured")) s.measured = readMeasured(*m, ptr + "/measured", limits);
  return s;
}

json sensorResponse(const SensorSpec& s, const engine::Model& model, const SampledTrajectory& trajectory) {
  engine::Data data(model, 2);
  Eigen::MatrixXd user(model.nq, 3), qk(model.nq, 3);
  std::vector<double> reading;
  reading.reserve(trajectory.time.size());
  for (double t : trajectory.time) reading.push_back(readingAt(model, data, s, trajectory, t, user, qk));
  json out = {{"link", s.link}, {"gravity", s.gravity}, {"reading", reading}, {"unit", "m/s^2"}};
  if (!s.measured) return out;

  const std::string ptr = "/sensor/measured";
  const Eigen::VectorXd times = s.measured->col(0), values = s.measured->col(1);
  const double start = trajectory.motion->startTime(), end = trajectory.motion->endTime();
  const double slack = 1e-9 * std::max(1.0, end - start);
  for (Eigen::Index i = 0; i < times.size(); ++i)
    if (times(i) < start - slack || times(i) > end + slack)
      invalidValue(ptr, "measured time " + json(times(i)).dump() + " s is outside the trajectory [" + json(start).dump() +
                            ", " + json(end).dump() + "] s");
  auto modelAt = [&](double shift) {  // the model delayed by `shift`, at the measured times inside the trajectory
    Eigen::VectorXd m(times.size()), y(times.size());
    Eigen::Index used = 0;
    for (Eigen::Index i = 0; i < times.size(); ++i) {
      const double t = times(i) - shift;
      if (t < start || t > end) continue;
      m(used) = readingAt(model, data, s, trajectory, t, user, qk);
      y(used++) = values(i);
    }
    return std::pair<Eigen::VectorXd, Eigen::VectorXd>{m.head(used), y.head(used)};
  };
  const auto [predicted, measured] = modelAt(0.0);
  const Eigen::VectorXd residual = measured - predicted;
  // Best delay of the measurement behind the model: the RMSE minimum over shifts within a
  // quarter of the span (keeping at least half of the samples), on a grid of 401 shifts.
  const double span = times(times.size() - 1) - times(0);
  double bestShift = 0, bestRmse = rms(residual);
  for (int k = -200; k <= 200; ++k) {
    const double shift = 0.25 * span * k / 200.0;
    const auto [m, y] = modelAt(shift);
    if (2 * m.size() < times.size()) continue;
    const double e = rms(y - m);
    if (e < bestRmse) bestRmse = e, bestShift = shift;
  }
  out["measured"] = {{"time", std::vector<double>(times.data(), times.data() + times.size())},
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
