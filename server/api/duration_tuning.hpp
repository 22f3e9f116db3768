// The shortest duration of a polynomial move that keeps within given limits.
#pragma once

#include <nlohmann/json.hpp>

#include "engine/model.hpp"

namespace appell::api {

// request["tune_duration"] = {"velocity": true (the model's speed limits), "generalized_force":
// [per joint, null = none], "generalized_force_rate": [...], "energy": {"p": max E^(p)}}.
// Only for "polynomial" trajectories. Returns the request with trajectory.duration set to the
// shortest feasible duration, and fills `tuning` with {"duration", "binding": {kind, joint?,
// order?, value, limit}}. Without "tune_duration" the request is returned unchanged.
nlohmann::json tuneDuration(const nlohmann::json& request, const engine::Model& model, int samplesLimit,
                            nlohmann::json& tuning);

}  // namespace appell::api
