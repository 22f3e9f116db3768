// The robot of a request: `model` (a bundled id, or a .urdf path) or `urdf` (inline URDF
// text), with the optional `gravity` and `payload` applied.
#pragma once

#include <nlohmann/json.hpp>

#include "engine/model.hpp"
#include "model/catalog.hpp"

namespace appell::api {

engine::Model resolveModel(const nlohmann::json& request, const model::ModelCatalog& catalog);

}  // namespace appell::api
