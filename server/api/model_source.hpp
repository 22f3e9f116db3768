// The robot of a request: `model` (a .urdf path; bundled ids come with the catalogue) or
// `urdf` (inline URDF text), with an optional `gravity` override.
#pragma once

#include <nlohmann/json.hpp>

#include "engine/model.hpp"

namespace appell::api {

engine::Model resolveModel(const nlohmann::json& request);

}  // namespace appell::api
