#include "model/catalog.hpp"

#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "model/urdf_loader.hpp"

namespace appell::model {

ModelCatalog::ModelCatalog(const std::string& directory) : directory_(directory) {
  const std::string listPath = directory + "/catalog.json";
  std::ifstream in(listPath);
  if (!in) throw ModelError(listPath + ": cannot read the model catalogue");
  nlohmann::json list;
  try {
    list = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw ModelError(listPath + ": " + e.what());
  }
  if (!list.is_array()) throw ModelError(listPath + ": expected an array of models");
  for (const auto& item : list) {
    CatalogEntry entry;
    try {
      entry.id = item.at("id").get<std::string>();
      entry.name = item.at("name").get<std::string>();
      entry.source = item.at("source").get<std::string>();
    } catch (const nlohmann::json::exception& e) {
      throw ModelError(listPath + ": every model needs string id, name and source (" + e.what() + ")");
    }
    entry.urdfPath = directory + "/" + entry.id + "/" + entry.id + ".urdf";
    auto model = std::make_shared<const engine::Model>(loadUrdfFile(entry.urdfPath));
    entry.dof = model->dof;
    std::ifstream urdf(entry.urdfPath);
    const std::string text((std::istreambuf_iterator<char>(urdf)), std::istreambuf_iterator<char>());
    VisualSet visuals = loadVisuals(text, directory + "/" + entry.id, {directory});
    for (const Visual& v : visuals.visuals) {
      std::string bytes = exportGlb(v.mesh);
      std::ostringstream etag;
      etag << '"' << std::hex << std::hash<std::string>{}(bytes) << '-' << bytes.size() << '"';
      glb_[{entry.id, v.name}] = {std::move(bytes), etag.str()};
    }
    visuals_[entry.id] = std::move(visuals);
    models_[entry.id] = std::move(model);
    entries_.push_back(std::move(entry));
  }
}

const CatalogEntry* ModelCatalog::find(const std::string& id) const {
  for (const CatalogEntry& entry : entries_)
    if (entry.id == id) return &entry;
  return nullptr;
}

std::shared_ptr<const engine::Model> ModelCatalog::model(const std::string& id) const {
  const auto it = models_.find(id);
  return it == models_.end() ? nullptr : it->second;
}

const VisualSet* ModelCatalog::visuals(const std::string& id) const {
  const auto it = visuals_.find(id);
  return it == visuals_.end() ? nullptr : &it->second;
}

const GlbFile* ModelCatalog::meshGlb(const std::string& id, const std::string& visualName) const {
  const auto it = glb_.find({id, visualName});
  return it == glb_.end() ? nullptr : &it->second;
}

std::string defaultModelsDirectory() {
  if (const char* env = std::getenv("APPELL_MODELS")) return env;
  return APPELL_MODELS_DIR;
}

}  // namespace appell::model
