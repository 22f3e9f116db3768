// The robot of a request: `model` (a bundled id, or a .urdf path) or `urdf` (inline URDF
// text), with the optional `gravity` and `payload` applied.
#pragma once

#include <nlohmann/json.hpp>

#include "engine/model.hpp"
#include "model/catalog.hpp"

namespace appell::api {

class UrdfCache;

// With `urdfCache`, inline URDF text is parsed once per distinct text (POST /api/v1/energy).
engine::Model resolveModel(const nlohmann::json& request, const model::ModelCatalog& catalog,
                           UrdfCache* urdfCache = nullptr);

}  // namespace appell::api
