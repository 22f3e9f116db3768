// The bundled FANUC LR Mate 200iC/5H (5 axes): link meshes shaped like the real arm, and
// its URDF with every inertial computed from those meshes (models/fanuc_lrmate200ic5h/README.md).
#pragma once

#include <string>
#include <vector>

#include "engine/model.hpp"
#include "model/mesh.hpp"

namespace appell::model {

struct GeneratedLink {
  std::string name;             // URDF link name
  TriangleMesh mesh;            // link frame, m, as written to the STL (float32 coordinates)
  engine::MassProperties body;  // uniform density, link frame
};

// The 26 kg robot mass (FANUC's brochure) spread over base and links 1..5 at one uniform
// density, i.e. by volume share.
inline constexpr double kFanucRobotMass = 26.0;  // kg

std::vector<GeneratedLink> fanucLinks();

// URDF text for the links (meshes referenced as meshes/<link>.stl).
std::string fanucUrdf(const std::vector<GeneratedLink>& links);

// Writes <directory>/fanuc_lrmate200ic5h.urdf and <directory>/meshes/<link>.stl.
void writeFanucModel(const std::string& directory);

}  // namespace appell::model
