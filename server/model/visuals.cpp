#include "model/visuals.hpp"

#include <urdf_parser/urdf_parser.h>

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

// The tessellated geometry and a description of where it came from.
std::pair<TriangleMesh, std::string> geometryMesh(const urdf::Geometry& geometry, const std::string& urdfDirectory,
                                                  const std::vector<std::string>& searchPath, MeshAccess access) {
  switch (geometry.type) {
    case urdf::Geometry::BOX: {
      const auto& box = static_cast<const urdf::Box&>(geometry);
      return {boxMesh({box.dim.x, box.dim.y, box.dim.z}), "box"};
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(geometry);
      return {cylinderMesh(c.radius, c.length), "cylinder"};
    }
    case urdf::Geometry::SPHERE:
      return {sphereMesh(static_cast<const urdf::Sphere&>(geometry).radius), "sphere"};
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(geometry);
      const std::string path = resolveMeshUri(m.filename, urdfDirectory, searchPath, access);
      return {loadMesh(path, {m.scale.x, m.scale.y, m.scale.z}), path};
    }
  }
  throw MeshError("unknown geometry type");
}

}  // namespace

VisualSet loadVisuals(const std::string& urdfText, const std::string& urdfDirectory,
                      const std::vector<std::string>& searchPath, MeshAccess access) {
  VisualSet out;
  const urdf::ModelInterfaceSharedPtr robot = urdf::parseURDF(urdfText);
  if (robot == nullptr) {
    out.errors.push_back("the URDF could not be parsed");
    return out;
  }
  std::map<std::string, int> perLink;
  // urdfdom keeps links in a map by name: the order is alphabetical, which is stable.
  for (const auto& [linkName, link] : robot->links_) {
    for (const urdf::VisualSharedPtr& v : link->visual_array) {
      if (v == nullptr || v->geometry == nullptr) continue;
      Visual visual;
      visual.link = linkName;
      const int k = perLink[linkName]++;
      visual.name = k == 0 ? linkName : linkName + "_" + std::to_string(k);
      visual.origin = toIsometry(v->origin);
      if (v->material != nullptr) {
        const urdf::Color& c = v->material->color;
        visual.rgba << c.r, c.g, c.b, c.a;
        // A material given by name only is defined at the top level of the robot.
        if (const auto named = robot->getMaterial(v->material_name); named != nullptr && c.r == 0 && c.g == 0 && c.b == 0)
          visual.rgba << named->color.r, named->color.g, named->color.b, named->color.a;
      }
      try {
        std::tie(visual.mesh, visual.source) = geometryMesh(*v->geometry, urdfDirectory, searchPath, access);
        out.visuals.push_back(std::move(visual));
      } catch (const MeshAccessError& e) {
        throw MeshAccessError("link '" + linkName + "': " + e.what());
      } catch (const std::exception& e) {
        out.errors.push_back("link '" + linkName + "': " + e.what());
      }
    }
  }
  return out;
}

}  // namespace appell::model
