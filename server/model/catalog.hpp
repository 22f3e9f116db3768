// The bundled robots: models/catalog.json lists them, models/<id>/<id>.urdf describes each.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "engine/model.hpp"

namespace appell::model {

struct CatalogEntry {
  std::string id;        // folder and file name under the models directory
  std::string name;      // human title
  std::string source;    // where the numbers come from
  std::string urdfPath;  // models/<id>/<id>.urdf
  int dof = 0;           // movable joints
};

class ModelCatalog {
 public:
  // Reads <directory>/catalog.json and loads every model once (errors name the model).
  explicit ModelCatalog(const std::string& directory);

  const std::vector<CatalogEntry>& entries() const { return entries_; }
  const CatalogEntry* find(const std::string& id) const;
  // The model with default gravity, shared; nullptr for an unknown id.
  std::shared_ptr<const engine::Model> model(const std::string& id) const;
  const std::string& directory() const { return directory_; }

 private:
  std::string directory_;
  std::vector<CatalogEntry> entries_;
  std::map<std::string, std::shared_ptr<const engine::Model>> models_;
};

// The models directory of this build (the source tree's models/), unless APPELL_MODELS is set.
std::string defaultModelsDirectory();

}  // namespace appell::model
