// An accelerometer on a link: what it reads along a trajectory (specific force: the
// acceleration of its point minus gravity, on its measuring axis), and the comparison with
// a measured series.
#pragma once

#include <nlohmann/json.hpp>

#include "api/trajectory_request.hpp"
#include "engine/model.hpp"

namespace appell::api {

// request["sensor"] = {"link", "point" (m, link frame), "axis" (link frame), "gravity" (default
// true), "measured": {"times", "values"} or {"csv": "time,value\n…"}}. Returns the response's
// "sensor" object: the reading at every evaluation time (m/s²) and, with a measured series,
// the model at the measured times, residuals, RMSE, correlation and the best time shift.
nlohmann::json sensorResponse(const nlohmann::json& request, const engine::Model& model,
                              const SampledTrajectory& trajectory);

}  // namespace appell::api
