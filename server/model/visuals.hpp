// The visual geometry of a URDF: each <visual> as a triangle mesh in its link's frame,
// with its colour — what the renderer draws and the browser loads.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "model/mesh.hpp"

namespace appell::model {

struct Visual {
  std::string link;                 // URDF link it belongs to
  std::string name;                 // unique within the robot: "<link>" or "<link>_<k>" (k = 1, 2, … for further visuals)
  std::string source;               // the mesh file (resolved path), or "box", "cylinder", "sphere"
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // in the link frame
  Eigen::Vector4d rgba{0.7, 0.7, 0.7, 1.0};                  // the mesh file's material, else the URDF's, else grey
  TriangleMesh mesh;                // in the visual's own frame (origin applies), m, scale applied
};

struct VisualSet {
  std::vector<Visual> visuals;
  std::vector<std::string> errors;  // meshes that could not be read: "link 'x': <file>: why"
  std::map<std::string, Eigen::Vector4d> unread;  // the links of those meshes, with the colour each was to have
};

// Reads every <visual> of a URDF already accepted by loadUrdf; a mesh file of several
// materials gives one Visual per material. Mesh URIs resolve against
// urdfDirectory ("" for URDF given as text) and searchPath (see resolveMeshUri). A mesh that
// cannot be read is left out and reported in `errors`; the robot still loads for dynamics.
// A URI that `access` does not allow throws MeshAccessError (naming the link and the URI). A
// file named by several visuals is read once. With maxTriangles (maxVisuals) > 0, reading stops
// once the visuals read hold more triangles (are more) than that: the caller refuses the robot,
// whose set is partial.
VisualSet loadVisuals(const std::string& urdfText, const std::string& urdfDirectory,
                      const std::vector<std::string>& searchPath = {}, MeshAccess access = MeshAccess::kAnyFile,
                      std::size_t maxTriangles = 0, std::size_t maxVisuals = 0);

// Where a link's mesh could not be read (or the robot has no <visual>: every link with mass),
// the link drawn as the box of its inertia in the colour its mesh was to have: sides
// √(6 (I_b + I_c − I_a) / m) along the axes of its <inertial>, centred on its centre of mass;
// a link without mass whose mesh could not be read as a 3 cm cube at its origin.
// Appended to `visuals`, named "<link>_inertia"; nothing is added when every mesh was read.
void addInertiaBoxesWhereMeshesAreMissing(VisualSet& visuals, const std::string& urdfText);

// A <visual> as the URDF states it, for a client that loads the mesh files itself: no file is
// read. `size`: box x y z; cylinder radius, length, 0; sphere radius, 0, 0; mesh scale.
struct VisualGeometry {
  std::string link, name;  // name as loadVisuals would give the visual (before a mesh's materials split it)
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // in the link frame
  std::optional<Eigen::Vector4d> rgba;                       // the URDF's material, if any
  std::string type;        // "box", "cylinder", "sphere" or "mesh"
  std::string uri;         // the mesh's filename attribute as written
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};
std::vector<VisualGeometry> visualGeometries(const std::string& urdfText);

}  // namespace appell::model
