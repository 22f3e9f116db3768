// Robots written inline for the tests (URDF text), shared by several suites.
#pragma once

#include <string>

namespace appell::test {

// One link of mass m rotating about the base z axis, with inertia Izz about the axis:
// the pendulum of MATH.md §8.
// Root link "base", revolute joint "joint" (axis z through the origin), child link "arm"
// with its centre of mass at (radius, 0, 0). Throws std::invalid_argument when
// izz < mass·radius² (or mass < 0).
std::string pendulumUrdf(double mass, double radius, double izz);

// A 6R industrial-style arm with a fixed tool link at the flange (a serial chain).
// Root "base_link", joints joint_1..joint_6 (axes z, y, y, x, y, x) with links
// link_1..link_6, fixed joint "tool_joint" to the tip link "tool".
std::string sixAxisArmUrdf();

// A tree: two branches from one torso, a prismatic joint and fixed joints inside each branch.
// base -torso_joint(R)-> torso;
//   torso -left_shoulder(R)-> left_upper -left_bracket_joint(fixed)-> left_bracket
//         -left_slide(P)-> left_slider;
//   torso -right_shoulder(R)-> right_upper -right_elbow(R)-> right_lower
//         -right_hand_joint(fixed)-> right_hand.
// Movable joints in text order: torso_joint, left_shoulder, left_slide, right_shoulder,
// right_elbow.
std::string treeWithPrismaticUrdf();

// prefix followed by k, e.g. "l7" ("l" + std::to_string(k) makes GCC 12 warn falsely, PR 105329).
std::string numbered(std::string prefix, int k);

// A random serial chain of n joints (revolute, one prismatic when n >= 3) with tilted axes,
// joint origins with non-zero rpy and rotated inertials with products of inertia.
// Root "base", joints j1..jn (j3 prismatic), links l1..ln (tip "l<n>"). Deterministic
// for a given (n, seed) on every platform. Throws std::invalid_argument when n < 1.
std::string randomChainUrdf(int n, unsigned seed);

// A 3R arm with a fixed palm, a prismatic "grip" on it and two prismatic fingers on the
// grip's slider: finger_a_joint = grip, finger_b_joint = −grip + 0.01 with `mimic`, else the
// same robot with every joint independent (7 then).
std::string gripperUrdf(bool mimic);

// A serial 5R chain j1..j5 (links l1..l5, root "base") whose j3 = 0.5 j2 + 0.1 and
// j4 = −2 j3 + 0.3 = −j2 + 0.1 with `mimic` (a chain of two mimics), else all independent.
std::string mimicChainUrdf(bool mimic);

// A tree of 100+ links: base_link -torso_joint-> torso with sensor links, a head (head_pan,
// head_tilt), two 7R arms left_j1..7 / right_j1..7 (links <side>_link_k, each with fixed
// sensor links), a fixed <side>_tool and two prismatic fingers <side>_finger_a/b_joint.
std::string humanoidUrdf();

// A ROS workspace as users have it (tests/fixtures/demo_robot, arm.dae a tetrahedron with
// corners 0 and 0.1 m along x, y, z), under a fresh folder `root` in scratchDirectory():
//   root/ws/src/vendor_robots/demo_description/{package.xml, meshes/arm.dae, meshes/base.stl}
//   root/elsewhere/demo.urdf: base_link (base.stl, material "steel" 0.2 0.3 0.8) and "arm" (arm.dae,
//   orange in the DAE) on revolute "shoulder", with gazebo and transmission tags, meshes by package://.
// The URDF's folder holds no package: only a package path finds the meshes.
struct RosPackageTree {
  std::string root, workspace, urdfPath;  // workspace = root/ws/src
};
RosPackageTree writeRosPackageTree(const std::string& stem);

// Writes URDF text to a fresh file in scratchDirectory() (the name contains `stem`) and
// returns its path; for loadUrdfFile and CLI tests.
// Throws std::runtime_error if the file cannot be written.
std::string writeTempUrdf(const std::string& urdfText, const std::string& stem);

}  // namespace appell::test
