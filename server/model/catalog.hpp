// The bundled robots: models/catalog.json lists them, models/<id>/<id>.urdf describes each.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/model.hpp"
#include "model/visuals.hpp"

namespace appell::model {

// A visual's mesh as binary glTF for the browser, with a strong HTTP validator.
struct GlbFile {
  std::string bytes;  // model/gltf-binary
  std::string etag;   // quoted hash of the bytes
};

struct CatalogEntry {
  std::string id;        // folder and file name under the models directory
  std::string name;      // human title
  std::string source;    // where the numbers come from
  std::string urdfPath;  // models/<id>/<id>.urdf
  int dof = 0;           // movable joints
};

class ModelCatalog {
 public:
  // Reads <directory>/catalog.json and loads every model, its visuals and their GLB once;
// afterwards the catalogue is immutable and safe to share between threads.
  explicit ModelCatalog(const std::string& directory);

  const std::vector<CatalogEntry>& entries() const { return entries_; }
  const CatalogEntry* find(const std::string& id) const;
  // The model with default gravity, shared; nullptr for an unknown id.
  std::shared_ptr<const engine::Model> model(const std::string& id) const;
  // The model's visuals (meshes in link frames, colours) and what could not be read; nullptr for an unknown id.
  const VisualSet* visuals(const std::string& id) const;
  // A visual's mesh as GLB (converted once, when the catalogue is read); nullptr if unknown.
  const GlbFile* meshGlb(const std::string& id, const std::string& visualName) const;
  const std::string& directory() const { return directory_; }

 private:
  std::string directory_;
  std::vector<CatalogEntry> entries_;
  std::map<std::string, std::shared_ptr<const engine::Model>> models_;
  std::map<std::string, VisualSet> visuals_;
  std::map<std::pair<std::string, std::string>, GlbFile> glb_;  // (model id, visual name)
};

// The models directory of this build (the source tree's models/), unless APPELL_MODELS is set.
std::string defaultModelsDirectory();

}  // namespace appell::model
