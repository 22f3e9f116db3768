// The JSON documents of the bundled models: `appell models`, `appell model ID`, and
// GET /api/v1/models[/{id}].
#pragma once

#include <nlohmann/json.hpp>

#include "engine/model.hpp"
#include "model/catalog.hpp"

namespace appell::api {

// The mimic joints: [{"joint", "leader", "multiplier", "offset"}], in the URDF text's order.
nlohmann::json mimicDocument(const engine::Model& model);

// What the loader flagged: [{"kind", "link", "message", "principal_moments"}].
nlohmann::json modelWarnings(const engine::Model& model);

// [{"id", "name", "dof", "source"}]
nlohmann::json modelList(const model::ModelCatalog& catalog);

// {"id", "name", "source", "dof", "gravity", "joints": [...] (the coordinates: movable joints
// that mimic none, in the URDF text's order), "mimic": [...] (the others, each with its
// leader, multiplier and offset), "links", "warnings", …}; throws
// ApiError 404 for an unknown id. Infinite limits are null.
nlohmann::json modelDocument(const model::ModelCatalog& catalog, const std::string& id);

}  // namespace appell::api
