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
  std::string id;        // folder and file name under the models directory, or the added robot's id
  std::string name;      // human title
  std::string source;    // where the numbers come from
  std::string urdfPath;  // models/<id>/<id>.urdf, or the added robot's file
  int dof = 0;           // independent coordinates (movable joints that mimic none)
};

class ModelCatalog {
 public:
  // Reads <directory>/catalog.json and loads every model, its visuals and their GLB once;
  // afterwards (and after addRobot) the catalogue is immutable and safe to share between
  // threads. package:// meshes resolve in `packagePath` (see packageSearchPath), then in `directory`.
  explicit ModelCatalog(const std::string& directory, const std::vector<std::string>& packagePath = {});

  // Adds the robot of a .urdf file as `id` (its meshes resolve beside it, in the package path,
  // then in `extraPackagePath`, and going up from the file). Throws ModelError for a taken id or
  // a file that is not a robot; a mesh that cannot be read is a visual error, as for bundled ones.
  void addRobot(const std::string& id, const std::string& urdfPath, const std::vector<std::string>& extraPackagePath = {});

  const std::vector<CatalogEntry>& entries() const { return entries_; }
  const CatalogEntry* find(const std::string& id) const;
  // The model with default gravity, shared; nullptr for an unknown id.
  std::shared_ptr<const engine::Model> model(const std::string& id) const;
  // The model's visuals (meshes in link frames, colours) and what could not be read; nullptr for an unknown id.
  const VisualSet* visuals(const std::string& id) const;
  // A visual's mesh as GLB (converted once, when the catalogue is read); nullptr if unknown.
  const GlbFile* meshGlb(const std::string& id, const std::string& visualName) const;
  const std::string& directory() const { return directory_; }
  // Where package:// URIs resolve: the package path's folders, then the models directory.
  const std::vector<std::string>& meshSearchPath() const { return meshSearchPath_; }
  // Where package:// URIs of requests may resolve: those of meshSearchPath() whose real path lies
  // inside a package-path folder's or the models directory's (foldersInside).
  const std::vector<std::string>& servedMeshSearchPath() const { return servedMeshSearchPath_; }

 private:
  void add(CatalogEntry entry, const std::string& urdfDirectory, const std::vector<std::string>& searchPath);

  std::string directory_;
  std::vector<std::string> meshSearchPath_, servedMeshSearchPath_;
  std::vector<CatalogEntry> entries_;
  std::map<std::string, std::shared_ptr<const engine::Model>> models_;
  std::map<std::string, VisualSet> visuals_;
  std::map<std::pair<std::string, std::string>, GlbFile> glb_;  // (model id, visual name)
};

// The folders under which package://<name>/… may be <folder>/<name>/…: each root itself, its
// parent when it is a ROS package, and every folder that holds a ROS package (a directory
// with a package.xml; the package is found by the folder's name or by the <name> in it) below
// it, up to 6 levels down, through symbolic links; hidden folders and those with a
// COLCON_IGNORE, CATKIN_IGNORE or AMENT_IGNORE are skipped. Roots that do not exist are
// skipped too.
std::vector<std::string> packageSearchPath(const std::vector<std::string>& roots);

// The folders whose real path (links resolved) lies inside the real path of one of `roots`, in
// their order: what a server's requests may reach of a search path, so that a link in a root
// to a folder elsewhere opens nothing there, and the parent of a root that is a package is left
// out (MeshAccess::kInsideSearchPath opens a package that is a search folder itself).
std::vector<std::string> foldersInside(const std::vector<std::string>& folders, const std::vector<std::string>& roots);

// The folders of the ROS_PACKAGE_PATH environment variable (colon-separated), or none.
std::vector<std::string> rosPackagePath();

// The models directory of this build (the source tree's models/), unless APPELL_MODELS is set.
std::string defaultModelsDirectory();

}  // namespace appell::model
