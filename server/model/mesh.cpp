#include "model/mesh.hpp"

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <tinyxml2.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <sstream>
#include <string_view>
#include <unordered_map>

#include "model/paths.hpp"

namespace appell::model {
namespace {

namespace fs = std::filesystem;

using Vector3 = Eigen::Vector3d;
using Affine = Eigen::Affine3d;

Affine toAffine(const aiMatrix4x4& m) {
  Eigen::Matrix4d t;
  t << m.a1, m.a2, m.a3, m.a4,  //
      m.b1, m.b2, m.b3, m.b4,   //
      m.c1, m.c2, m.c3, m.c4,   //
      m.d1, m.d2, m.d3, m.d4;
  return Affine(t);
}

// Appends every mesh under `node` to `out`, transformed by T_root_node. A transform with
// negative determinant mirrors the mesh, so its triangles are re-wound to stay outward.
// Only the meshes of `material` with material >= 0.
void flattenNode(const aiScene& scene, const aiNode& node, const Affine& parentTransform, TriangleMesh& out,
                 int material = -1) {
  const Affine transform = parentTransform * toAffine(node.mTransformation);
  const bool mirrored = transform.linear().determinant() < 0;
  for (unsigned i = 0; i < node.mNumMeshes; ++i) {
    if (node.mMeshes[i] >= scene.mNumMeshes) continue;
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[i]];
    if (material >= 0 && mesh.mMaterialIndex != static_cast<unsigned>(material)) continue;
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      out.vertices.push_back(transform * Vector3(p.x, p.y, p.z));
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      std::array<std::uint32_t, 3> tri{};
      bool valid = true;
      for (int k = 0; k < 3; ++k) {
        valid = valid && face.mIndices[k] < mesh.mNumVertices;
        tri[k] = base + face.mIndices[k];
      }
      if (!valid) continue;
      if (mirrored) std::swap(tri[1], tri[2]);
      out.triangles.push_back(tri);
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) flattenNode(scene, *node.mChildren[c], transform, out, material);
}

// Key of a position for exact welding; +0.0 stands for −0.0 too.
struct PositionKey {
  std::array<std::uint64_t, 3> bits;
  bool operator==(const PositionKey&) const = default;
};
struct PositionKeyHash {
  std::size_t operator()(const PositionKey& k) const {
    std::size_t h = 0;
    for (std::uint64_t b : k.bits) h = h * 0x9E3779B97F4A7C15ull + (b ^ (b >> 29));
    return h;
  }
};
PositionKey keyOf(const Vector3& p) {
  return {{std::bit_cast<std::uint64_t>(p.x() + 0.0), std::bit_cast<std::uint64_t>(p.y() + 0.0),
           std::bit_cast<std::uint64_t>(p.z() + 0.0)}};
}

// Merges vertices with bitwise-equal positions (across the meshes of a scene), drops
// triangles with a repeated vertex and vertices no triangle uses.
TriangleMesh weld(const TriangleMesh& raw) {
  std::unordered_map<PositionKey, std::uint32_t, PositionKeyHash> index;
  std::vector<std::uint32_t> remap(raw.vertices.size());
  TriangleMesh out;
  std::vector<Vector3> unique;
  for (std::size_t v = 0; v < raw.vertices.size(); ++v) {
    auto [it, inserted] = index.try_emplace(keyOf(raw.vertices[v]), static_cast<std::uint32_t>(unique.size()));
    if (inserted) unique.push_back(raw.vertices[v]);
    remap[v] = it->second;
  }
  std::vector<std::uint32_t> compact(unique.size(), UINT32_MAX);
  for (const auto& t : raw.triangles) {
    std::array<std::uint32_t, 3> w{remap[t[0]], remap[t[1]], remap[t[2]]};
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
    for (auto& i : w) {
      if (compact[i] == UINT32_MAX) {
        compact[i] = static_cast<std::uint32_t>(out.vertices.size());
        out.vertices.push_back(unique[i]);
      }
      i = compact[i];
    }
    out.triangles.push_back(w);
  }
  return out;
}

void requirePositive(double value, const char* what) {
  if (!(value > 0) || !std::isfinite(value))
    throw std::invalid_argument(std::string(what) + ": expected a finite number > 0, got " + std::to_string(value));
}

std::string percentDecode(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

// The formats loadMesh() reads (any case); assimp's other importers stay unused.
constexpr std::string_view kMeshExtensions[] = {".stl", ".obj", ".dae", ".gltf", ".glb"};

bool isRegularFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

bool isDirectory(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// The ROS packages directly in `dir` by the <name> of their package.xml (ROS finds a package
// by that name, not by its folder's: a clone or a download unpacked as
// my_robot_description-main), read once per folder for the life of the process (an entry is
// not changed once read, so it is read outside the lock).
const std::map<std::string, std::vector<fs::path>>& packagesByName(const fs::path& dir) {
  static std::mutex mutex;
  static std::map<fs::path, std::map<std::string, std::vector<fs::path>>> cache;
  const std::lock_guard lock(mutex);
  const auto [found, fresh] = cache.try_emplace(dir);
  if (!fresh) return found->second;
  std::error_code ec;
  for (fs::directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end; !ec && it != end; it.increment(ec)) {
    tinyxml2::XMLDocument doc;
    if (doc.LoadFile((it->path() / "package.xml").c_str()) != tinyxml2::XML_SUCCESS) continue;
    const tinyxml2::XMLElement* root = doc.FirstChildElement("package");
    const tinyxml2::XMLElement* name = root != nullptr ? root->FirstChildElement("name") : nullptr;
    if (name != nullptr && name->GetText() != nullptr) found->second[name->GetText()].push_back(it->path());
  }
  return found->second;
}

// The folders of package `package` directly in `dir` under another name: those whose
// package.xml names it.
std::vector<fs::path> renamedPackageFolders(const fs::path& dir, const std::string& package) {
  std::vector<fs::path> out;
  const auto& named = packagesByName(dir);
  if (const auto it = named.find(package); it != named.end())
    for (const fs::path& folder : it->second)
      if (folder.filename() != package) out.push_back(folder);
  return out;
}

// resolveMeshUri under MeshAccess::kInsideSearchPath. Where a URI points is judged from its
// text before any file is looked at, so the answer tells nothing about files elsewhere.
std::string resolveInsideSearchPath(const std::string& uri, const std::string& package, const fs::path& relative,
                                    const std::vector<std::string>& searchPath) {
  const auto refuse = [&](const std::string& why) {
    throw MeshAccessError("mesh URI " + uri + ": " + why +
                          "; a request may name only package://<package>/<path> meshes of the packages this server serves");
  };
  if (package == "." || package == ".." || relative.is_absolute()) refuse("the path leaves its package");
  const fs::path inPackage = (fs::path(package) / relative).lexically_normal();
  if (inPackage.empty() || *inPackage.begin() != package) refuse("the path leaves its package");
  for (const auto& dir : searchPath) {
    std::error_code ec;
    const fs::path root = fs::canonical(dir, ec);
    if (ec) continue;
    std::vector<fs::path> folders = renamedPackageFolders(root, package);
    folders.insert(folders.begin(), root / package);
    if (isRegularFile(root / "package.xml")) {  // a search folder that is the package itself
      const auto& named = packagesByName(root.parent_path());
      const auto it = named.find(package);
      if (root.filename() == package || (it != named.end() && std::find(it->second.begin(), it->second.end(), root) != it->second.end()))
        folders.push_back(root);
    }
    for (const fs::path& folder : folders) {
      const fs::path candidate = (folder / relative).lexically_normal();
      if (!isInsideFolder(candidate, folder.lexically_normal())) continue;
      // links resolved as far as the path exists, so that a file that is not there behind a
      // link out is refused as one that is
      const fs::path real = fs::weakly_canonical(candidate, ec);
      if (ec) continue;
      if (!isInsideFolder(real, root)) refuse("a symbolic link leads outside the served packages");
      if (isRegularFile(real)) return real.string();
    }
  }
  throw MeshError("mesh URI " + uri + ": no such file in the packages this server serves");
}

}  // namespace

// Collada and the up axis (measured with assimp 5.2.5): assimp folds <unit meter> and the
// up-axis conversion into the root node's transform, never into the vertices. Without
// AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION a Z_UP file gets root = unit·[x, z, −y]
// (rotated into Y-up, −90° about x) and a Y_UP file root = unit·𝟙. With the flag both
// get root = unit·𝟙: coordinates come back as authored, in metres, whatever <up_axis>
// says. URDF is Z-up and its users expect a mesh's coordinates as authored, in the link's
// frame: a Z_UP file (the usual CAD export) lands as drawn; a Y_UP file is not turned either.
// assimp 5.2 has no switch to ignore <unit>.
//
// STL and JoinIdenticalVertices: assimp's STL reader gives each facet three vertices of
// its own carrying the facet normal, and JoinIdenticalVertices compares normals too, so
// on its own it joins nothing (a 12-triangle box stays at 36 vertices). Normals, texture
// coordinates and colours are therefore removed first (aiProcess_RemoveComponent); then
// it joins equal positions inside each mesh (measured: positions one float ulp apart stay
// apart), and weld() joins equal positions across the meshes of the scene (an OBJ with
// several objects). Nothing is merged by a tolerance: near-coincident vertices of a
// sloppy file stay apart and its mesh reports closed == false.
namespace {

// An ASCII STL's text from its "solid" on, in lower case; nothing for a binary one. assimp 5.2
// takes an STL for ASCII only when it starts with a lower-case "solid" after spaces and tabs, and
// reads only lower-case keywords: files in capitals ("SOLID", "FACET NORMAL", as some CAD
// exporters write them), in mixed case, or after a blank line were refused as neither ASCII
// nor binary, or read as no triangle. A binary STL is 84 + 50·n bytes, n its count at byte 80,
// whatever its header says.
std::optional<std::string> asciiStlInLowerCase(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(84, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  std::error_code ec;
  if (head.size() == 84) {
    std::uint64_t facets = 0;
    for (int b = 83; b >= 80; --b) facets = facets << 8 | static_cast<unsigned char>(head[b]);
    if (fs::file_size(path, ec) == 84 + 50 * facets) return std::nullopt;
  }
  in.clear();
  in.seekg(0);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // a byte order mark, as the page's reader skips it
  const std::size_t start = text.find_first_not_of(" \t\r\n");
  if (start == std::string::npos || text.size() < start + 5) return std::nullopt;
  text.erase(0, start);
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (text.compare(0, 5, "solid") != 0) return std::nullopt;
  return text;
}

// The checked, imported scene of a mesh file; `importer` owns it.
const aiScene& readScene(Assimp::Importer& importer, const std::string& path, const Vector3& scale) {
  if (!isRegularFile(path)) {
    std::error_code ec;
    throw MeshError("mesh file " + path + ": " + (fs::exists(path, ec) ? "not a regular file" : "no such file"));
  }
  std::string extension = fs::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (std::find(std::begin(kMeshExtensions), std::end(kMeshExtensions), extension) == std::end(kMeshExtensions)) {
    throw MeshError("mesh file " + path + ": unsupported format '" + extension +
                    "', expected .stl, .obj, .dae, .gltf or .glb");
  }
  if (!scale.allFinite() || (scale.array() == 0).any()) {
    std::ostringstream s;
    s << "mesh file " << path << ": scale must be finite and non-zero, got " << scale.transpose();
    throw MeshError(s.str());
  }

  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                                          aiComponent_COLORS | aiComponent_TEXCOORDS |
                                                          aiComponent_BONEWEIGHTS);
  const unsigned flags = aiProcess_RemoveComponent | aiProcess_Triangulate | aiProcess_JoinIdenticalVertices;
  const aiScene* scene = nullptr;
  try {
    const std::optional<std::string> ascii = extension == ".stl" ? asciiStlInLowerCase(path) : std::nullopt;
    scene = ascii ? importer.ReadFileFromMemory(ascii->data(), ascii->size(), flags, "stl") : importer.ReadFile(path, flags);
  } catch (const std::exception& e) {
    throw MeshError("mesh file " + path + ": cannot be read: " + e.what());
  }
  if (scene == nullptr || scene->mRootNode == nullptr || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0) {
    const std::string why = importer.GetErrorString();
    throw MeshError("mesh file " + path + ": cannot be read" + (why.empty() ? std::string() : ": " + why));
  }

  return *scene;
}

// The scene's triangles (of one material, or all for -1), scaled and welded.
TriangleMesh sceneMesh(const aiScene& scene, const Vector3& scale, int material) {
  TriangleMesh raw;
  flattenNode(scene, *scene.mRootNode, Affine::Identity(), raw, material);
  for (auto& v : raw.vertices) v = v.cwiseProduct(scale);
  if (scale.prod() < 0)
    for (auto& t : raw.triangles) std::swap(t[1], t[2]);
  return weld(raw);
}

// A material's colour: glTF's base colour, else the diffuse colour, with the opacity as alpha;
// none for assimp's default material (STL, OBJ without .mtl).
std::optional<Eigen::Vector4d> materialColour(const aiMaterial& material) {
  aiString name;
  if (material.Get(AI_MATKEY_NAME, name) == AI_SUCCESS && std::string_view(name.C_Str()) == AI_DEFAULT_MATERIAL_NAME)
    return std::nullopt;
  aiColor4D colour;
  if (material.Get(AI_MATKEY_BASE_COLOR, colour) != AI_SUCCESS && material.Get(AI_MATKEY_COLOR_DIFFUSE, colour) != AI_SUCCESS)
    return std::nullopt;
  float opacity = 1;
  if (material.Get(AI_MATKEY_OPACITY, opacity) != AI_SUCCESS) opacity = colour.a;
  const Eigen::Vector4d rgba(colour.r, colour.g, colour.b, std::min(colour.a, opacity));
  if (!rgba.allFinite()) return std::nullopt;
  return rgba.cwiseMax(0.0).cwiseMin(1.0);
}

}  // namespace

TriangleMesh loadMesh(const std::string& path, const Vector3& scale) {
  Assimp::Importer importer;
  TriangleMesh mesh = sceneMesh(readScene(importer, path, scale), scale, -1);
  if (mesh.triangles.empty()) throw MeshError("mesh file " + path + ": holds no triangle");
  return mesh;
}

std::vector<MeshPart> loadMeshParts(const std::string& path, const Vector3& scale) {
  Assimp::Importer importer;
  const aiScene& scene = readScene(importer, path, scale);
  std::vector<MeshPart> parts;
  for (unsigned m = 0; m < std::max(scene.mNumMaterials, 1u); ++m) {
    MeshPart part{sceneMesh(scene, scale, static_cast<int>(m)), std::nullopt};
    if (part.mesh.triangles.empty()) continue;
    if (m < scene.mNumMaterials && scene.mMaterials[m] != nullptr) part.rgba = materialColour(*scene.mMaterials[m]);
    parts.push_back(std::move(part));
  }
  if (parts.empty()) throw MeshError("mesh file " + path + ": holds no triangle");
  return parts;
}


TriangleMesh boxMesh(const Vector3& size) {
  requirePositive(size.x(), "box size x");
  requirePositive(size.y(), "box size y");
  requirePositive(size.z(), "box size z");
  TriangleMesh m;
  // Vertex i has coordinate k at +half if bit k of i is set.
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back((i & 1 ? 0.5 : -0.5) * size.x(), (i & 2 ? 0.5 : -0.5) * size.y(),
                            (i & 4 ? 0.5 : -0.5) * size.z());
  }
  // Two triangles per face, counter-clockwise seen from outside.
  m.triangles = {{0, 2, 3}, {0, 3, 1},   // −z
                 {4, 5, 7}, {4, 7, 6},   // +z
                 {0, 1, 5}, {0, 5, 4},   // −y
                 {2, 6, 7}, {2, 7, 3},   // +y
                 {0, 4, 6}, {0, 6, 2},   // −x
                 {1, 3, 7}, {1, 7, 5}};  // +x
  return m;
}

TriangleMesh cylinderMesh(double radius, double length, int segments) {
  requirePositive(radius, "cylinder radius");
  requirePositive(length, "cylinder length");
  if (segments < 3) throw std::invalid_argument("cylinder segments: expected >= 3, got " + std::to_string(segments));
  const auto n = static_cast<std::uint32_t>(segments);
  TriangleMesh m;
  // Bottom ring 0..n−1, top ring n..2n−1, bottom centre 2n, top centre 2n+1.
  for (int z = 0; z < 2; ++z) {
    for (std::uint32_t i = 0; i < n; ++i) {
      const double a = 2 * std::numbers::pi * i / n;
      m.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), (z ? 0.5 : -0.5) * length);
    }
  }
  m.vertices.emplace_back(0, 0, -0.5 * length);
  m.vertices.emplace_back(0, 0, 0.5 * length);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t j = (i + 1) % n;
    m.triangles.push_back({i, j, n + j});      // side
    m.triangles.push_back({i, n + j, n + i});  // side
    m.triangles.push_back({2 * n, j, i});      // bottom cap, normal −z
    m.triangles.push_back({2 * n + 1, n + i, n + j});  // top cap, normal +z
  }
  return m;
}

TriangleMesh sphereMesh(double radius, int rings, int segments) {
  requirePositive(radius, "sphere radius");
  if (rings < 2) throw std::invalid_argument("sphere rings: expected >= 2, got " + std::to_string(rings));
  if (segments < 3) throw std::invalid_argument("sphere segments: expected >= 3, got " + std::to_string(segments));
  const auto n = static_cast<std::uint32_t>(segments);
  const auto r = static_cast<std::uint32_t>(rings);
  TriangleMesh m;
  // North pole 0; ring k = 1..r−1 at polar angle πk/r, vertex j at ring(k, j); south pole last.
  m.vertices.emplace_back(0, 0, radius);
  for (std::uint32_t k = 1; k < r; ++k) {
    const double polar = std::numbers::pi * k / r;
    for (std::uint32_t j = 0; j < n; ++j) {
      const double azimuth = 2 * std::numbers::pi * j / n;
      m.vertices.emplace_back(radius * std::sin(polar) * std::cos(azimuth),
                              radius * std::sin(polar) * std::sin(azimuth), radius * std::cos(polar));
    }
  }
  m.vertices.emplace_back(0, 0, -radius);
  const std::uint32_t south = static_cast<std::uint32_t>(m.vertices.size()) - 1;
  const auto ring = [n](std::uint32_t k, std::uint32_t j) { return 1 + (k - 1) * n + j % n; };
  for (std::uint32_t j = 0; j < n; ++j) {
    m.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
    for (std::uint32_t k = 1; k + 1 < r; ++k) {
      m.triangles.push_back({ring(k, j), ring(k + 1, j), ring(k + 1, j + 1)});
      m.triangles.push_back({ring(k, j), ring(k + 1, j + 1), ring(k, j + 1)});
    }
    m.triangles.push_back({south, ring(r - 1, j + 1), ring(r - 1, j)});
  }
  return m;
}

std::string resolveMeshUri(const std::string& given, const std::string& urdfDirectory,
                           const std::vector<std::string>& searchPath, MeshAccess access) {
  if (given.empty()) throw MeshError("mesh URI is empty");
  // $(find NAME)/path, roslaunch's and xacro's name for the package's folder, is package://NAME/path,
  // and so is file://$(find NAME)/path (a URDF written for xacro, as moveit_resources' panda.urdf)
  std::string uri = given;
  if (uri.rfind("file://$(find ", 0) == 0) uri.erase(0, std::string("file://").size());
  if (const std::string find = "$(find "; uri.rfind(find, 0) == 0)
    if (const auto close = uri.find(')'); close != std::string::npos && close + 1 < uri.size() && uri[close + 1] == '/')
      uri = "package://" + uri.substr(find.size(), close - find.size()) + uri.substr(close + 1);
  const bool haveDirectory = !urdfDirectory.empty();
  std::vector<fs::path> candidates;
  std::vector<std::string> notes;

  const std::string kPackage = "package://";
  const std::string kFile = "file://";
  const bool isPackageUri = uri.rfind(kPackage, 0) == 0;
  if (access == MeshAccess::kInsideSearchPath && !isPackageUri)
    throw MeshAccessError("mesh URI " + given +
                          ": a request may name only package://<package>/<path> meshes of the packages this server "
                          "serves; file:// URIs and paths are not read");
  if (isPackageUri) {
    const std::string rest = uri.substr(kPackage.size());
    const auto slash = rest.find('/');
    if (slash == std::string::npos || slash == 0 || slash + 1 == rest.size())
      throw MeshError("mesh URI " + given + ": expected package://<package>/<path>");
    const std::string package = rest.substr(0, slash);
    const fs::path relative = rest.substr(slash + 1);
    if (access == MeshAccess::kInsideSearchPath) return resolveInsideSearchPath(given, package, relative, searchPath);
    for (const auto& dir : searchPath) {
      candidates.push_back(fs::path(dir) / package / relative);
      for (const fs::path& folder : renamedPackageFolders(dir, package)) candidates.push_back(folder / relative);
    }
    if (haveDirectory) {
      std::error_code ec;
      fs::path up = fs::absolute(urdfDirectory, ec).lexically_normal();
      if (ec) up = fs::path(urdfDirectory).lexically_normal();
      if (!up.has_filename() && up.has_relative_path()) up = up.parent_path();  // drop a trailing '/'
      bool anyPackageFolder = false;
      for (;;) {
        std::vector<fs::path> folders = renamedPackageFolders(up, package);
        if (isDirectory(up / package)) folders.insert(folders.begin(), up / package);
        for (const fs::path& folder : folders) {
          candidates.push_back(folder / relative);
          anyPackageFolder = true;
        }
        if (!up.has_relative_path() || up.parent_path() == up) break;
        up = up.parent_path();
      }
      if (!anyPackageFolder)
        notes.push_back("no folder above " + urdfDirectory + " holds package " + package +
                        " (a folder of that name, or one whose package.xml names it)");
      candidates.push_back(fs::path(urdfDirectory) / relative);
    }
  } else if (uri.rfind(kFile, 0) == 0) {
    std::string rest = uri.substr(kFile.size());
    if (rest.rfind("localhost/", 0) == 0) rest = rest.substr(std::string("localhost").size());
    const fs::path p = percentDecode(rest);
    if (p.is_absolute()) {
      candidates.push_back(p);
    } else if (haveDirectory) {
      candidates.push_back(fs::path(urdfDirectory) / p);
    }
  } else if (const auto scheme = uri.find("://"); scheme != std::string::npos &&
                                                 uri.find('/') > scheme) {
    throw MeshError("mesh URI " + given + ": unsupported scheme " + uri.substr(0, scheme) +
                    "://, expected package://, file:// or a path");
  } else {
    const fs::path p = uri;
    if (p.is_absolute()) {
      candidates.push_back(p);
    } else if (haveDirectory) {
      candidates.push_back(fs::path(urdfDirectory) / p);
    }
  }

  for (const auto& c : candidates)
    if (isRegularFile(c)) return c.lexically_normal().string();

  std::string message = "mesh URI " + given + ": no such file; tried ";
  if (candidates.empty()) message += "nothing (relative URI and no URDF directory)";
  for (std::size_t i = 0; i < candidates.size(); ++i)
    message += (i ? ", " : "") + candidates[i].lexically_normal().string();
  for (const auto& note : notes) message += "; " + note;
  throw MeshError(message);
}

std::string exportGlb(const TriangleMesh& mesh) {
  const std::size_t nv = mesh.vertices.size();
  for (const auto& t : mesh.triangles)
    for (auto i : t)
      if (i >= nv) throw MeshError("exportGlb: triangle index " + std::to_string(i) + " out of range");
  if (mesh.triangles.empty()) throw MeshError("exportGlb: the mesh holds no triangle");

  // Face normals (unit, zero for a degenerate triangle), corner angles, and the corners
  // around each vertex: cornersAt[first[v] .. first[v + 1]) holds 3·triangle + corner.
  const std::size_t nt = mesh.triangles.size();
  std::vector<Vector3> faceNormal(nt);
  std::vector<double> cornerAngle(3 * nt);
  std::vector<std::uint32_t> first(nv + 1, 0), cornersAt(3 * nt);
  for (std::size_t f = 0; f < nt; ++f) {
    const auto& t = mesh.triangles[f];
    const Vector3 n = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    faceNormal[f] = n.norm() > 0 ? Vector3(n.normalized()) : Vector3::Zero();
    for (int k = 0; k < 3; ++k) {
      const Vector3 a = mesh.vertices[t[(k + 1) % 3]] - mesh.vertices[t[k]];
      const Vector3 b = mesh.vertices[t[(k + 2) % 3]] - mesh.vertices[t[k]];
      cornerAngle[3 * f + k] = std::atan2(a.cross(b).norm(), a.dot(b));
      ++first[t[k] + 1];
    }
  }
  for (std::size_t v = 0; v < nv; ++v) first[v + 1] += first[v];
  {
    std::vector<std::uint32_t> next(first.begin(), first.end() - 1);
    for (std::size_t f = 0; f < nt; ++f)
      for (int k = 0; k < 3; ++k) cornersAt[next[mesh.triangles[f][k]]++] = static_cast<std::uint32_t>(3 * f + k);
  }

  // Creased normal of each corner: the angle-weighted mean of the normals of the
  // triangles at its vertex that lie within kCreaseAngle of its own triangle's. Output
  // vertices are the distinct (vertex, normal) pairs; unused vertices are left out.
  const double cosCrease = std::cos(kCreaseAngle);
  std::vector<aiVector3D> positions, normals;
  std::vector<unsigned> cornerOut(3 * nt);
  for (std::size_t v = 0; v < nv; ++v) {
    const std::size_t here = positions.size();  // this vertex's outputs start here
    for (std::uint32_t i = first[v]; i < first[v + 1]; ++i) {
      const Vector3& own = faceNormal[cornersAt[i] / 3];
      Vector3 sum = Vector3::Zero();
      for (std::uint32_t j = first[v]; j < first[v + 1]; ++j) {
        const Vector3& other = faceNormal[cornersAt[j] / 3];
        if (other.dot(own) >= cosCrease) sum += cornerAngle[cornersAt[j]] * other;
      }
      if (sum.norm() == 0)  // a degenerate triangle: take every neighbour
        for (std::uint32_t j = first[v]; j < first[v + 1]; ++j)
          sum += cornerAngle[cornersAt[j]] * faceNormal[cornersAt[j] / 3];
      const Vector3 n = sum.norm() > 0 ? Vector3(sum.normalized()) : Vector3::UnitZ();
      const aiVector3D normal(static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z()));
      std::size_t out = here;
      while (out < positions.size() && !(normals[out] == normal)) ++out;
      if (out == positions.size()) {
        const Vector3& p = mesh.vertices[v];
        positions.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
        normals.push_back(normal);
      }
      cornerOut[cornersAt[i]] = static_cast<unsigned>(out);
    }
  }

  // A scene of one node, one mesh, one material; aiScene's destructor frees it all.
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode("mesh");
  scene->mRootNode->mNumMeshes = 1;
  scene->mRootNode->mMeshes = new unsigned[1]{0};
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial*[1]{new aiMaterial()};
  const aiString materialName("appell");
  scene->mMaterials[0]->AddProperty(&materialName, AI_MATKEY_NAME);
  scene->mNumMeshes = 1;
  scene->mMeshes = new aiMesh*[1]{new aiMesh()};
  aiMesh& out = *scene->mMeshes[0];
  out.mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  out.mMaterialIndex = 0;
  out.mNumVertices = static_cast<unsigned>(positions.size());
  out.mVertices = new aiVector3D[positions.size()];
  out.mNormals = new aiVector3D[positions.size()];
  std::copy(positions.begin(), positions.end(), out.mVertices);
  std::copy(normals.begin(), normals.end(), out.mNormals);
  out.mNumFaces = static_cast<unsigned>(nt);
  out.mFaces = new aiFace[nt];
  for (std::size_t f = 0; f < nt; ++f) {
    out.mFaces[f].mNumIndices = 3;
    out.mFaces[f].mIndices = new unsigned[3]{cornerOut[3 * f], cornerOut[3 * f + 1], cornerOut[3 * f + 2]};
  }

  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(scene.get(), "glb2");
  if (blob == nullptr || blob->data == nullptr)
    throw MeshError(std::string("exportGlb: assimp glb2 export failed: ") + exporter.GetErrorString());
  return std::string(static_cast<const char*>(blob->data), blob->size);
}

}  // namespace appell::model
