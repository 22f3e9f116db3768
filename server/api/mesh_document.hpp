// The link meshes of a bundled model for the browser, as binary glTF (GLB) whatever their
// source format (converted once, when the catalogue is read).
#pragma once

#include <string>

#include "model/catalog.hpp"

namespace appell::api {

// `name` as listed in the model document's visuals; ApiError 404 for an unknown model or mesh.
const model::GlbFile& meshGlb(const model::ModelCatalog& catalog, const std::string& modelId, const std::string& name);

}  // namespace appell::api
