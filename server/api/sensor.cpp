#include "api/sensor.hpp"

#include <cmath>
#include <sstream>

#include "api/json_fields.hpp"
#include "engine/motion_derivatives.hpp"

namespace appell::api {
namespace {

struct Sensor {
  int body = -1;
  Eigen::Vector3d point;  // body frame
  Eigen::Vector3d axis;   // body frame, unit
  bool gravity = true;
};

Sensor readSensor(const json& field, const engine::Model& model) {
  const std::string ptr = "/sensor";
  expectObject(field, ptr);
  const std::string& link = readString(required(field, ptr, "link"), ptr + "/link");
  const engine::Frame* frame = nullptr;
  for (const engine::Frame& f : model.frames)
    if (f.name == link) frame = &f;
  if (frame == nullptr) invalidValue(ptr + "/link", "no link named \"" + link + "\" in the model");
  if (frame->body < 0) invalidValue(ptr + "/link", "link \"" + link + "\" is fixed to the base: it reads gravity only");
  Sensor s;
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
  return s;
}

// The reading at time t: (ẍ − g) · R a, with x = c + R (p − c_body) the sensor's point.
double readingAt(const engine::Model& model, engine::Data& data, const Sensor& s, const SampledTrajectory& trajectory,
                 double t) {
  const Eigen::MatrixXd user = trajectory.at(t);
  Eigen::MatrixXd qk(model.nq, 3);
  for (int i = 0; i < model.nq; ++i) qk.row(i) = user.row(model.userIndex[i]).head(3);
  engine::motionDerivatives(model, data, qk);
  const Eigen::Matrix3d& r = data.rotationDerivative[s.body][0];
  const Eigen::Vector3d offset = s.point - model.body[s.body].com;
  Eigen::Vector3d accel = data.comDerivative[s.body][2] + data.rotationDerivative[s.body][2] * offset;
  if (s.gravity) accel -= model.gravity;
  return accel.dot(r * s.axis);
}

void readMeasured(const json& m, const std::string& ptr, Eigen::VectorXd& times, Eigen::VectorXd& values) {
  expectObject(m, ptr);
  if (const json* csv = member(m, ptr, "csv")) {
    std::vector<double> t, v;
    std::istringstream lines(readString(*csv, ptr + "/csv"));
    std::string line;
    for (int number = 1; std::getline(lines, line); ++number) {
      if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
      double a, b;
      char comma;
      std::istringstream fields(line);
      if (!(fields >> a >> comma >> b) || comma != ',') {
        if (t.empty()) continue;  // a header line
        invalidValue(ptr + "/csv", "line " + std::to_string(number) + ": expected \"time,value\"");
      }
      t.push_back(a);
      v.push_back(b);
    }
    times = Eigen::Map<Eigen::VectorXd>(t.data(), static_cast<Eigen::Index>(t.size()));
    values = Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  } else {
    times = readVector(required(m, ptr, "times"), ptr + "/times");
    values = readVector(required(m, ptr, "values"), ptr + "/values", static_cast<int>(times.size()));
  }
  if (times.size() < 3) invalidValue(ptr, "expected at least 3 measured samples");
  for (Eigen::Index i = 0; i < times.size(); ++i)
    if (!std::isfinite(times(i)) || !std::isfinite(values(i))) invalidValue(ptr, "sample " + std::to_string(i) + " is not finite");
}

double rms(const Eigen::VectorXd& x) { return std::sqrt(x.squaredNorm() / static_cast<double>(x.size())); }

double correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::ArrayXd da = a.array() - a.mean(), db = b.array() - b.mean();
  const double denominator = std::sqrt((da * da).sum() * (db * db).sum());
  return denominator > 0 ? (da * db).sum() / denominator : 0.0;
}

}  // namespace

json sensorResponse(const json& request, const engine::Model& model, const SampledTrajectory& trajectory) {
  const json* field = member(request, "", "sensor");
  if (field == nullptr) return nullptr;
  const Sensor s = readSensor(*field, model);
  engine::Data data(model, 2);
  std::vector<double> reading;
  reading.reserve(trajectory.time.size());
  for (double t : trajectory.time) reading.push_back(readingAt(model, data, s, trajectory, t));
  json out = {{"link", (*field)["link"]}, {"gravity", s.gravity}, {"reading", reading}, {"unit", "m/s^2"}};

  const json* measuredField = member(*field, "/sensor", "measured");
  if (measuredField == nullptr) return out;
  const std::string ptr = "/sensor/measured";
  Eigen::VectorXd times, values;
  readMeasured(*measuredField, ptr, times, values);
  const double slack = 1e-9 * std::max(1.0, trajectory.end - trajectory.start);
  for (Eigen::Index i = 0; i < times.size(); ++i)
    if (times(i) < trajectory.start - slack || times(i) > trajectory.end + slack)
      invalidValue(ptr, "measured time " + json(times(i)).dump() + " s is outside the trajectory [" + json(trajectory.start).dump() +
                            ", " + json(trajectory.end).dump() + "] s");
  auto modelAt = [&](double shift) {  // the model delayed by `shift`, at the measured times inside the trajectory
    Eigen::VectorXd m(times.size()), y(times.size());
    Eigen::Index used = 0;
    for (Eigen::Index i = 0; i < times.size(); ++i) {
      const double t = times(i) - shift;
      if (t < trajectory.start || t > trajectory.end) continue;
      m(used) = readingAt(model, data, s, trajectory, t);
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
