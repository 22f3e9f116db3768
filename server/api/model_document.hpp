// The JSON documents of the bundled models: `appell models`, `appell model ID`, and
// GET /api/v1/models[/{id}].
#pragma once

#include <nlohmann/json.hpp>

#include "model/catalog.hpp"

namespace appell::api {

// [{"id", "name", "dof", "source"}]
nlohmann::json modelList(const model::ModelCatalog& catalog);

// {"id", "name", "source", "dof", "gravity", "joints": [...], "links": [...]}; throws
// ApiError 404 for an unknown id. Infinite limits are null.
nlohmann::json modelDocument(const model::ModelCatalog& catalog, const std::string& id);

}  // namespace appell::api
