#include "api/mesh_document.hpp"

#include "api/errors.hpp"

namespace appell::api {

const model::GlbFile& meshGlb(const model::ModelCatalog& catalog, const std::string& modelId, const std::string& name) {
  if (catalog.model(modelId) == nullptr) throw ApiError(404, "unknown_model", "", "no bundled model \"" + modelId + "\"");
  const model::GlbFile* file = catalog.meshGlb(modelId, name);
  if (file == nullptr)
    throw ApiError(404, "unknown_mesh", "", "model \"" + modelId + "\" has no mesh \"" + name + "\" (see its visuals)");
  return *file;
}

}  // namespace appell::api
