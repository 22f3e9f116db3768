#include "model/catalog.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <nlohmann/json.hpp>

#include "model/paths.hpp"
#include "model/urdf_loader.hpp"

namespace appell::model {

ModelCatalog::ModelCatalog(const std::string& directory, const std::vector<std::string>& packagePath)
    : directory_(directory), meshSearchPath_(packageSearchPath(packagePath)) {
  meshSearchPath_.push_back(directory);
  std::vector<std::string> served = packagePath;
  served.push_back(directory);
  servedMeshSearchPath_ = foldersInside(meshSearchPath_, served);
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
    const std::string urdfDirectory = directory + "/" + entry.id;
    add(std::move(entry), urdfDirectory, {directory});
  }
}

void ModelCatalog::addRobot(const std::string& id, const std::string& urdfPath, const std::vector<std::string>& extraPackagePath) {
  if (id.empty() || id.find_first_of("/\\?#%") != std::string::npos)
    throw ModelError("robot id \"" + id + "\": expected a non-empty name without / \\ ? # %");
  if (find(id) != nullptr) throw ModelError("robot id \"" + id + "\" is already taken");
  std::vector<std::string> searchPath = meshSearchPath_;
  for (const std::string& dir : packageSearchPath(extraPackagePath)) searchPath.push_back(dir);
  CatalogEntry entry{id, id, std::filesystem::path(urdfPath).filename().string(), urdfPath, 0};  // the source: the file, not where it lies
  add(std::move(entry), std::filesystem::absolute(urdfPath).parent_path().string(), searchPath);
}

void ModelCatalog::add(CatalogEntry entry, const std::string& urdfDirectory, const std::vector<std::string>& searchPath) {
  auto model = std::make_shared<const engine::Model>(loadUrdfFile(entry.urdfPath));
  entry.dof = model->dof;
  VisualSet visuals = loadVisuals(readUrdfFile(entry.urdfPath), urdfDirectory, searchPath);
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

std::vector<std::string> packageSearchPath(const std::vector<std::string>& roots) {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  const auto addOnce = [&](const fs::path& dir) {
    const std::string text = dir.lexically_normal().string();
    if (std::find(out.begin(), out.end(), text) == out.end()) out.push_back(text);
  };
  const auto isPackage = [](const fs::path& dir) {
    std::error_code ec;
    return fs::is_regular_file(dir / "package.xml", ec);
  };
  for (const std::string& root : roots) {
    std::error_code ec;
    if (!fs::is_directory(root, ec)) continue;
    addOnce(root);
    // A root that is a package itself (ROS_PACKAGE_PATH often names them) is found in its parent.
    if (isPackage(root)) addOnce(fs::absolute(root).lexically_normal().parent_path());
    // Symbolic links are followed (a repository linked into src/, as colcon and catkin
    // follow them; the depth bounds a loop), and folders holding COLCON_IGNORE, CATKIN_IGNORE
    // or AMENT_IGNORE are skipped, as the build tools skip them.
    const auto ignored = [](const fs::path& dir) {
      std::error_code e;
      for (const char* marker : {"COLCON_IGNORE", "CATKIN_IGNORE", "AMENT_IGNORE"})
        if (fs::exists(dir / marker, e)) return true;
      return false;
    };
    fs::recursive_directory_iterator it(
        root, fs::directory_options::skip_permission_denied | fs::directory_options::follow_directory_symlink, ec);
    for (const fs::recursive_directory_iterator end; !ec && it != end; it.increment(ec)) {
      const fs::path& path = it->path();
      std::error_code entry;
      if (path.filename().string().starts_with(".") || it.depth() >= 6 || !it->is_directory(entry) || ignored(path)) {
        it.disable_recursion_pending();
        continue;
      }
      if (isPackage(path)) addOnce(path.parent_path());
    }
  }
  return out;
}

std::vector<std::string> foldersInside(const std::vector<std::string>& folders, const std::vector<std::string>& roots) {
  namespace fs = std::filesystem;
  std::vector<fs::path> realRoots;
  for (const std::string& root : roots) {
    std::error_code ec;
    if (fs::path real = fs::canonical(root, ec); !ec) realRoots.push_back(std::move(real));
  }
  std::vector<std::string> out;
  for (const std::string& folder : folders) {
    std::error_code ec;
    const fs::path real = fs::canonical(folder, ec);
    if (ec) continue;
    for (const fs::path& root : realRoots)
      if (isInsideFolder(real, root)) {
        out.push_back(folder);
        break;
      }
  }
  return out;
}

std::vector<std::string> rosPackagePath() {
  std::vector<std::string> out;
  const char* env = std::getenv("ROS_PACKAGE_PATH");
  if (env == nullptr) return out;
  std::stringstream in(env);
  for (std::string dir; std::getline(in, dir, ':');)
    if (!dir.empty()) out.push_back(dir);
  return out;
}

std::string defaultModelsDirectory() {
  if (const char* env = std::getenv("APPELL_MODELS")) return env;
  return APPELL_MODELS_DIR;
}

}  // namespace appell::model
