#include "model/fanuc_lrmate.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "model/mass_properties.hpp"
#include "model/mesh_builder.hpp"

namespace appell::model {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr int kSegments = 40;  // around every cylinder

// A cylinder between two points (any direction), closed.
TriangleMesh cylinderBetween(const Vector3d& a, const Vector3d& b, double radius) {
  const Vector3d axis = b - a;
  Isometry3d pose = Isometry3d::Identity();
  pose.linear() = Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), axis.normalized()).toRotationMatrix();
  pose.translation() = 0.5 * (a + b);
  return transformed(cylinderMesh(radius, axis.norm(), kSegments), pose);
}

TriangleMesh boxBetween(const Vector3d& lower, const Vector3d& upper) {
  return transformed(boxMesh(upper - lower), Isometry3d(Eigen::Translation3d(0.5 * (lower + upper))));
}

// A hexahedron tapering along x from a rectangle (y, z sizes) at x0 to one at x1.
TriangleMesh taperedAlongX(double x0, const Vector2d& centreYZ0, const Vector2d& sizeYZ0, double x1,
                           const Vector2d& centreYZ1, const Vector2d& sizeYZ1) {
  // Build along z with (x', y') = (y, z), then turn z -> x, x' -> y, y' -> z (a cyclic permutation).
  Isometry3d pose = Isometry3d::Identity();
  pose.linear() << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  return transformed(taperedBox(centreYZ0, sizeYZ0, x0, centreYZ1, sizeYZ1, x1), pose);
}

TriangleMesh solid(std::initializer_list<TriangleMesh> parts) {
  TriangleMesh m;
  for (const TriangleMesh& p : parts) append(m, p);
  return roundedToFloat(m);
}

// Shapes in each link's frame (the joint frame at the zero pose: upper arm vertical,
// forearm along +x). Pieces are separate closed shells that do not overlap (0.5 mm gaps),
// so the mass properties of the mesh are those of the solid it draws.
std::vector<std::pair<std::string, TriangleMesh>> linkShapes() {
  return {
      {"base_link", solid({cylinderBetween({0, 0, 0}, {0, 0, 0.015}, 0.11),            // foot flange
                           cylinderBetween({0, 0, 0.0155}, {0, 0, 0.195}, 0.085)})},   // J1 housing
      {"link_1", solid({cylinderBetween({0, 0, -0.1345}, {0, 0, -0.07}, 0.08),         // turret
                        boxBetween({-0.07, -0.085, -0.0695}, {0.0145, 0.085, 0.05}),   // shoulder block
                        boxBetween({0.015, 0.0555, -0.0695}, {0.13, 0.085, 0.07}),     // J2 clevis cheeks
                        boxBetween({0.015, -0.085, -0.0695}, {0.13, -0.0555, 0.07}),
                        cylinderBetween({0.075, 0.0855, 0}, {0.075, 0.115, 0}, 0.05)})},  // J2 motor cap
      {"link_2", solid({cylinderBetween({0, -0.055, 0}, {0, 0.055, 0}, 0.06),          // J2 hub
                        taperedBox({0, 0}, {0.10, 0.09}, 0.0605, {0, 0}, {0.075, 0.075}, 0.2435)})},  // upper arm
      {"link_3", solid({cylinderBetween({0, -0.06, 0}, {0, 0.06, 0}, 0.055),           // J3 hub
                        boxBetween({-0.125, -0.05, -0.045}, {-0.0555, 0.05, 0.06}),    // J4 motor housing
                        taperedAlongX(0.0555, {0, 0.025}, {0.10, 0.10}, 0.2845, {0, 0.075}, {0.07, 0.065})})},
      {"link_4", solid({cylinderBetween({0, -0.045, 0}, {0, 0.045, 0}, 0.035),         // J4 hub
                        boxBetween({0.0355, -0.035, -0.03}, {0.0695, 0.035, 0.03}),    // wrist housing
                        cylinderBetween({0.07, 0, 0}, {0.0795, 0, 0}, 0.032)})},       // J5 bearing
      {"link_5", solid({cylinderBetween({0, 0, 0}, {0.012, 0, 0}, 0.03),               // flange
                        cylinderBetween({0.0125, 0, 0}, {0.02, 0, 0}, 0.0155)})},      // pilot boss
  };
}

std::string number(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", x);
  return std::string(buffer) == "-0" ? "0" : buffer;
}

std::string xyz(const Vector3d& v) { return number(v.x()) + " " + number(v.y()) + " " + number(v.z()); }

}  // namespace

std::vector<GeneratedLink> fanucLinks() {
  std::vector<GeneratedLink> links;
  double volume = 0;
  std::vector<MeshMassProperties> solids;
  for (auto& [name, mesh] : linkShapes()) {
    solids.push_back(meshMassProperties(mesh));
    volume += solids.back().volume;
    links.push_back({name, std::move(mesh), {}});
  }
  const double density = kFanucRobotMass / volume;  // estimated: one density for every link
  for (std::size_t i = 0; i < links.size(); ++i) links[i].body = massPropertiesAtDensity(solids[i], density);
  return links;
}

std::string fanucUrdf(const std::vector<GeneratedLink>& links) {
  // Joint data: ROS-Industrial fanuc_lrmate200ic_support lrmate200ic5h_macro.xacro (limits from
  // FANUC's operator's manual B-82584EN/07); the speeds of FANUC's LR Mate series brochure.
  struct Joint {
    const char* name;
    const char* origin;
    const char* axis;
    double lower, upper, velocity;
  };
  const Joint joints[] = {
      {"joint_1", "0 0 0.330", "0 0 1", -2.9671, 2.9671, 6.1087},
      {"joint_2", "0.075 0 0", "0 1 0", -1.0472, 2.4435, 6.1087},
      {"joint_3", "0 0 0.300", "0 -1 0", -2.4784, 4.0143, 6.9813},
      {"joint_4", "0.320 0 0.075", "0 -1 0", -2.0944, 2.0944, 7.8540},
      {"joint_5", "0.080 0 0", "-1 0 0", -6.285, 6.285, 12.5664},
  };
  std::ostringstream u;
  u << "<?xml version=\"1.0\"?>\n"
       "<!-- FANUC LR Mate 200iC/5H, 5 axes. Written by appell_make_models: do not edit by hand.\n"
       "     Joint origins, axes, limits and speeds: see README.md beside this file. Masses: the\n"
       "     26 kg robot mass at one uniform density over the link meshes (an estimate); centres\n"
       "     of mass and inertias computed from the meshes. -->\n"
       "<robot name=\"fanuc_lrmate200ic5h\">\n"
       "  <material name=\"fanuc_white\"><color rgba=\"0.93 0.93 0.90 1\"/></material>\n"
       "  <material name=\"steel\"><color rgba=\"0.45 0.46 0.48 1\"/></material>\n";
  for (std::size_t i = 0; i < links.size(); ++i) {
    const GeneratedLink& l = links[i];
    const Eigen::Matrix3d& in = l.body.inertia;
    const char* material = (i == 0 || i + 1 == links.size()) ? "steel" : "fanuc_white";
    u << "  <link name=\"" << l.name << "\">\n"
      << "    <visual><geometry><mesh filename=\"meshes/" << l.name << ".stl\"/></geometry>"
      << "<material name=\"" << material << "\"/></visual>\n"
      << "    <collision><geometry><mesh filename=\"meshes/" << l.name << ".stl\"/></geometry></collision>\n"
      << "    <inertial>\n"
      << "      <origin xyz=\"" << xyz(l.body.com) << "\" rpy=\"0 0 0\"/>\n"
      << "      <mass value=\"" << number(l.body.mass) << "\"/>\n"
      << "      <inertia ixx=\"" << number(in(0, 0)) << "\" ixy=\"" << number(in(0, 1)) << "\" ixz=\""
      << number(in(0, 2)) << "\" iyy=\"" << number(in(1, 1)) << "\" iyz=\"" << number(in(1, 2)) << "\" izz=\""
      << number(in(2, 2)) << "\"/>\n"
      << "    </inertial>\n"
      << "  </link>\n";
    if (i == 0) continue;
    const Joint& j = joints[i - 1];
    u << "  <joint name=\"" << j.name << "\" type=\"revolute\">\n"
      << "    <parent link=\"" << links[i - 1].name << "\"/><child link=\"" << l.name << "\"/>\n"
      << "    <origin xyz=\"" << j.origin << "\" rpy=\"0 0 0\"/>\n"
      << "    <axis xyz=\"" << j.axis << "\"/>\n"
      << "    <limit lower=\"" << number(j.lower) << "\" upper=\"" << number(j.upper) << "\" effort=\"0\" velocity=\""
      << number(j.velocity) << "\"/>\n"
      << "  </joint>\n";
  }
  u << "  <!-- The tool flange face (ISO 9409), where payloads attach. -->\n"
       "  <link name=\"flange\"/>\n"
       "  <joint name=\"flange_joint\" type=\"fixed\">\n"
       "    <parent link=\"link_5\"/><child link=\"flange\"/>\n"
       "    <origin xyz=\"0.02 0 0\" rpy=\"0 0 0\"/>\n"
       "  </joint>\n"
       "</robot>\n";
  return u.str();
}

void writeFanucModel(const std::string& directory) {
  const std::vector<GeneratedLink> links = fanucLinks();
  std::filesystem::create_directories(directory + "/meshes");
  for (const GeneratedLink& l : links) writeBinaryStl(l.mesh, directory + "/meshes/" + l.name + ".stl");
  std::ofstream(directory + "/fanuc_lrmate200ic5h.urdf") << fanucUrdf(links);
}

}  // namespace appell::model
