// An accelerometer on a link: what it reads along a trajectory (specific force: the
// acceleration of its point minus gravity, on its measuring axis), and the comparison with
// a measured series.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "api/trajectory_request.hpp"
#include "engine/model.hpp"

namespace appell::api {

struct SensorSpec {
  std::string link;
  int body = -1;               // the moving body the link belongs to
  Eigen::Vector3d point;       // m, body frame
  Eigen::Vector3d axis;        // body frame, unit
  bool gravity = true;         // read gravity too (what an accelerometer does)
  std::optional<Eigen::MatrixXd> measured;  // N × 2: time (s), value (m/s²)
};

// request["sensor"] = {"link", "point" (m, link frame), "axis" (link frame), "gravity" (default
// true), "measured": {"times", "values"} or {"csv": "time,value\n…"}}. Throws ApiError naming the field.
SensorSpec readSensor(const nlohmann::json& field, const engine::Model& model, const TrajectoryLimits& limits);

// The response's "sensor" object: the reading at every evaluation time (m/s²) and, with a
// measured series, the model at the measured times, residuals, RMSE, correlation and the best
// time shift.
nlohmann::json sensorResponse(const SensorSpec& sensor, const engine::Model& model, const SampledTrajectory& trajectory);

}  // namespace appell::api
