// The shortest duration of a polynomial move that keeps within given limits.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <utility>
#include <vector>

#include "api/trajectory_request.hpp"
#include "engine/model.hpp"
#include "trajectory/optimization.hpp"

namespace appell::api {

struct DurationLimits {
  trajectory::MotionLimits motion;            // speed and generalized-force limits
  std::vector<std::pair<int, double>> energy;  // (order p, maximum of E^(p))
};

// The members "velocity": true, "generalized_force": [per joint, null = none] and
// "generalized_force_rate": [...] of `field` (at JSON pointer `ptr`; its other keys are the
// caller's to check). Throws ApiError naming the field.
trajectory::MotionLimits readMotionLimits(const nlohmann::json& field, const std::string& ptr, int dof);

// request["tune_duration"] = the motion limits and "energy": {"p": max E^(p)}. Throws ApiError
// naming the field.
DurationLimits readDurationLimits(const nlohmann::json& field, int dof);

// The polynomial `trajectory` at the shortest duration that keeps within `limits`, sampled by
// its own rule (which must be "samples", not "at"); `tuning` receives {"duration", "binding":
// {kind, joint?, order?, value, limit}}. Throws ApiError (field /tune_duration) when the
// trajectory is not a polynomial or no duration fits.
SampledTrajectory tuneDuration(const SampledTrajectory& trajectory, const DurationLimits& limits,
                               const engine::Model& model, nlohmann::json& tuning);

}  // namespace appell::api
