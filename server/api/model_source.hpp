// The robot of a request: `model` (a bundled id, or a .urdf path) or `urdf` (inline URDF
// text), with the optional `gravity` and `payload` applied.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>

#include "engine/model.hpp"
#include "model/catalog.hpp"

namespace appell::api {

class UrdfCache;

// The model, shared and immutable: the catalogue's or the cache's own when the request changes
// neither gravity nor payload. With `urdfCache`, inline URDF text is parsed once per distinct
// text (the server's and --jsonl's cache). Throws ApiError naming the field.
std::shared_ptr<const engine::Model> resolveModel(const nlohmann::json& request, const model::ModelCatalog& catalog,
                                                  UrdfCache* urdfCache = nullptr);

}  // namespace appell::api
