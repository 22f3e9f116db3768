#include "model/visuals.hpp"

#include "model/urdf_loader.hpp"

#include <urdf_parser/urdf_parser.h>

#include <array>
#include <map>

namespace appell::model {
namespace {

Eigen::Isometry3d toIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  t.translation() << pose.position.x, pose.position.y, pose.position.z;
  return t;
}

// A mesh file's parts by its path and scale: read once however many visuals name it.
using MeshFileCache = std::map<std::pair<std::string, std::array<double, 3>>, std::vector<MeshPart>>;

// The tessellated geometry (a mesh file: one part per material) and where it came from.
std::pair<std::vector<MeshPart>, std::string> geometryParts(const urdf::Geometry& geometry, const std::string& urdfDirectory,
                                                            const std::vector<std::string>& searchPath, MeshAccess access,
                                                            MeshFileCache& cache) {
  switch (geometry.type) {
    case urdf::Geometry::BOX: {
      const auto& box = static_cast<const urdf::Box&>(geometry);
      return {{{boxMesh({box.dim.x, box.dim.y, box.dim.z}), std::nullopt}}, "box"};
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(geometry);
      return {{{cylinderMesh(c.radius, c.length), std::nullopt}}, "cylinder"};
    }
    case urdf::Geometry::SPHERE:
      return {{{sphereMesh(static_cast<const urdf::Sphere&>(geometry).radius), std::nullopt}}, "sphere"};
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(geometry);
      const std::string path = resolveMeshUri(m.filename, urdfDirectory, searchPath, access);
      const std::array<double, 3> scale = {m.scale.x, m.scale.y, m.scale.z};
      auto found = cache.find({path, scale});
      if (found == cache.end()) found = cache.emplace(std::pair{path, scale}, loadMeshParts(path, {scale[0], scale[1], scale[2]})).first;
      return {found->second, path};
    }
  }
  throw MeshError("unknown geometry type");
}

// The URDF's material, by value or by the name of a top-level <material>; none without one.
std::optional<Eigen::Vector4d> urdfColour(const urdf::ModelInterface& robot, const urdf::Visual& v) {
  if (v.material == nullptr) return std::nullopt;
  // urdfdom leaves a material given by name alone, or by a texture alone, black: the named
  // material's colour then, and none for a texture (not drawn).
  const auto black = [](const urdf::Color& c) { return c.r == 0 && c.g == 0 && c.b == 0; };
  const urdf::Material* material = v.material.get();
  if (black(material->color))
    if (const auto named = robot.getMaterial(v.material_name)) material = named.get();
  if (black(material->color) && !material->texture_filename.empty()) return std::nullopt;
  const urdf::Color& c = material->color;
  return Eigen::Vector4d(c.r, c.g, c.b, c.a);
}

}  // namespace

VisualSet loadVisuals(const std::string& urdfText, const std::string& urdfDirectory,
                      const std::vector<std::string>& searchPath, MeshAccess access, std::size_t maxTriangles,
                      std::size_t maxVisuals) {
  VisualSet out;
  MeshFileCache cache;
  std::size_t triangles = 0;
  const urdf::ModelInterfaceSharedPtr robot = parseUrdfQuietly(urdfText);
  if (robot == nullptr) {
    out.errors.push_back("the URDF could not be parsed");
    return out;
  }
  std::map<std::string, int> perLink;
  // urdfdom keeps links in a map by name: the order is alphabetical, which is stable.
  for (const auto& [linkName, link] : robot->links_) {
    for (const urdf::VisualSharedPtr& v : link->visual_array) {
      if (v == nullptr || v->geometry == nullptr) continue;
      // beyond the caller's budget: no use reading more
      if ((maxTriangles > 0 && triangles > maxTriangles) || (maxVisuals > 0 && out.visuals.size() > maxVisuals)) return out;
      const Eigen::Vector4d colour = urdfColour(*robot, *v).value_or(Eigen::Vector4d(0.7, 0.7, 0.7, 1.0));
      try {
        auto [parts, source] = geometryParts(*v->geometry, urdfDirectory, searchPath, access, cache);
        // One visual per material of a mesh file, coloured as the file says (as RViz draws
        // them); the URDF's colour where the file gives none.
        for (MeshPart& part : parts) {
          Visual visual;
          visual.link = linkName;
          const int k = perLink[linkName]++;
          visual.name = k == 0 ? linkName : linkName + "_" + std::to_string(k);
          visual.origin = toIsometry(v->origin);
          visual.rgba = part.rgba.value_or(colour);
          visual.source = source;
          visual.mesh = std::move(part.mesh);
          triangles += visual.mesh.triangles.size();
          out.visuals.push_back(std::move(visual));
        }
      } catch (const MeshAccessError& e) {
        throw MeshAccessError("link '" + linkName + "': " + e.what());
      } catch (const std::exception& e) {
        out.errors.push_back("link '" + linkName + "': " + e.what());
        out.unread.try_emplace(linkName, colour);
      }
    }
  }
  return out;
}

void addInertiaBoxesWhereMeshesAreMissing(VisualSet& visuals, const std::string& urdfText) {
  if (visuals.unread.empty() && !visuals.visuals.empty()) return;
  const bool none = visuals.visuals.empty();  // before the boxes are added
  const urdf::ModelInterfaceSharedPtr robot = parseUrdfQuietly(urdfText);
  if (robot == nullptr) return;
  for (const auto& [linkName, link] : robot->links_) {
    const urdf::InertialSharedPtr& inertial = link->inertial;
    const auto unread = visuals.unread.find(linkName);
    const bool massive = inertial != nullptr && inertial->mass > 0;
    // A link whose mesh is missing and that has no mass (ROS-Industrial's descriptions carry no
    // <inertial>) is a 3 cm cube at its origin: else such a robot would be drawn as nothing.
    if (!(massive && none) && unread == visuals.unread.end()) continue;
    Visual box;
    box.link = linkName;
    box.name = linkName + "_inertia";
    box.source = "inertia";
    if (unread != visuals.unread.end()) box.rgba = unread->second;
    else box.rgba << 0.44, 0.56, 0.72, 1.0;
    if (massive) {
      const double m = inertial->mass;
      const auto side = [m](double a, double b, double c) { return std::max(0.01, std::sqrt(std::max(0.0, 6 * (b + c - a) / m))); };
      box.origin = toIsometry(inertial->origin);
      box.mesh = boxMesh({side(inertial->ixx, inertial->iyy, inertial->izz), side(inertial->iyy, inertial->ixx, inertial->izz),
                          side(inertial->izz, inertial->ixx, inertial->iyy)});
    } else {
      box.origin = Eigen::Isometry3d::Identity();
      box.mesh = boxMesh({0.03, 0.03, 0.03});
    }
    visuals.visuals.push_back(std::move(box));
  }
}

std::vector<VisualGeometry> visualGeometries(const std::string& urdfText) {
  std::vector<VisualGeometry> out;
  const urdf::ModelInterfaceSharedPtr robot = parseUrdfQuietly(urdfText);
  if (robot == nullptr) return out;
  std::map<std::string, int> perLink;
  for (const auto& [linkName, link] : robot->links_) {
    for (const urdf::VisualSharedPtr& v : link->visual_array) {
      if (v == nullptr || v->geometry == nullptr) continue;
      VisualGeometry g;
      g.link = linkName;
      const int k = perLink[linkName]++;
      g.name = k == 0 ? linkName : linkName + "_" + std::to_string(k);
      g.origin = toIsometry(v->origin);
      g.rgba = urdfColour(*robot, *v);
      switch (v->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto& box = static_cast<const urdf::Box&>(*v->geometry);
          g.type = "box", g.size << box.dim.x, box.dim.y, box.dim.z;
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& c = static_cast<const urdf::Cylinder&>(*v->geometry);
          g.type = "cylinder", g.size << c.radius, c.length, 0;
          break;
        }
        case urdf::Geometry::SPHERE:
          g.type = "sphere", g.size << static_cast<const urdf::Sphere&>(*v->geometry).radius, 0, 0;
          break;
        case urdf::Geometry::MESH: {
          const auto& m = static_cast<const urdf::Mesh&>(*v->geometry);
          g.type = "mesh", g.uri = m.filename, g.size << m.scale.x, m.scale.y, m.scale.z;
          break;
        }
      }
      out.push_back(std::move(g));
    }
  }
  return out;
}

}  // namespace appell::model
