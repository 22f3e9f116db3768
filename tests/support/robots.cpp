#include "support/robots.hpp"

#include "support/scratch.hpp"

#include <unistd.h>

#include <array>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace appell::test {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Vec3 {
  double x, y, z;
};

// Inertia about the centre of mass, in the inertial frame (URDF <inertia> attributes).
struct Inertia {
  double ixx, ixy, ixz, iyy, iyz, izz;
};

std::ostream& operator<<(std::ostream& os, const Vec3& v) {
  return os << v.x << ' ' << v.y << ' ' << v.z;
}

// An ostringstream that prints doubles exactly (17 significant digits).
std::ostringstream exactStream() {
  std::ostringstream os;
  os << std::setprecision(17);
  return os;
}

void header(std::ostream& os, const std::string& name) {
  os << "<?xml version=\"1.0\"?>\n<robot name=\"" << name << "\">\n";
}

void bareLink(std::ostream& os, const std::string& name) {
  os << "  <link name=\"" << name << "\"/>\n";
}

void massiveLink(std::ostream& os, const std::string& name, double mass, const Vec3& xyz,
                 const Vec3& rpy, const Inertia& i) {
  os << "  <link name=\"" << name << "\">\n"
     << "    <inertial>\n"
     << "      <origin xyz=\"" << xyz << "\" rpy=\"" << rpy << "\"/>\n"
     << "      <mass value=\"" << mass << "\"/>\n"
     << "      <inertia ixx=\"" << i.ixx << "\" ixy=\"" << i.ixy << "\" ixz=\"" << i.ixz
     << "\" iyy=\"" << i.iyy << "\" iyz=\"" << i.iyz << "\" izz=\"" << i.izz << "\"/>\n"
     << "    </inertial>\n"
     << "  </link>\n";
}

struct Limit {
  double lower, upper, effort, velocity;
};

constexpr Limit kRevoluteLimit{-3.14, 3.14, 150.0, 3.0};

// type: "revolute", "prismatic" or "fixed" (axis and limit ignored for fixed); `extra` goes
// inside the element (a <mimic>).
void joint(std::ostream& os, const std::string& name, const std::string& type,
           const std::string& parent, const std::string& child, const Vec3& xyz,
           const Vec3& rpy, const Vec3& axis = {0, 0, 1}, const Limit& limit = kRevoluteLimit,
           const std::string& extra = "") {
  os << "  <joint name=\"" << name << "\" type=\"" << type << "\">\n"
     << "    <parent link=\"" << parent << "\"/>\n"
     << "    <child link=\"" << child << "\"/>\n"
     << "    <origin xyz=\"" << xyz << "\" rpy=\"" << rpy << "\"/>\n";
  if (type != "fixed") {
    os << "    <axis xyz=\"" << axis << "\"/>\n"
       << "    <limit lower=\"" << limit.lower << "\" upper=\"" << limit.upper
       << "\" effort=\"" << limit.effort << "\" velocity=\"" << limit.velocity << "\"/>\n";
  }
  os << extra << "  </joint>\n";
}

void footer(std::ostream& os) { os << "</robot>\n"; }

// Portable uniform numbers from the raw mt19937 output (std::uniform_real_distribution is
// implementation-defined, this is not).
class Random {
 public:
  explicit Random(unsigned seed) : gen_(seed) {}
  double uniform(double lo, double hi) {
    const double u = (static_cast<double>(gen_()) + 0.5) / 4294967296.0;  // (0, 1)
    return lo + (hi - lo) * u;
  }
  Vec3 box(double half) { return {uniform(-half, half), uniform(-half, half), uniform(-half, half)}; }
  Vec3 rpy() { return {uniform(-kPi, kPi), uniform(-kPi / 2, kPi / 2), uniform(-kPi, kPi)}; }
  // A unit vector whose every component is at least 0.15 in magnitude (tilted axis).
  Vec3 tiltedAxis() {
    for (;;) {
      const Vec3 v = box(1.0);
      const double n = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
      if (n < 0.3 || n > 1.0) continue;
      const Vec3 u{v.x / n, v.y / n, v.z / n};
      if (std::abs(u.x) < 0.15 || std::abs(u.y) < 0.15 || std::abs(u.z) < 0.15) continue;
      return u;
    }
  }

 private:
  std::mt19937 gen_;
};

using Mat3 = std::array<std::array<double, 3>, 3>;

// R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention.
Mat3 rotationRpy(const Vec3& rpy) {
  const double cr = std::cos(rpy.x), sr = std::sin(rpy.x);
  const double cp = std::cos(rpy.y), sp = std::sin(rpy.y);
  const double cy = std::cos(rpy.z), sy = std::sin(rpy.z);
  return Mat3{{{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
               {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
               {-sp, cp * sr, cp * cr}}};
}

// R diag(I1, I2, I3) Rᵀ with I1 = d2 + d3, I2 = d1 + d3, I3 = d1 + d2 (d: second moments of
// the mass distribution along the principal axes, all > 0, so the triangle inequality holds
// strictly).
Inertia rotatedInertia(double d1, double d2, double d3, const Mat3& r) {
  const std::array<double, 3> p{d2 + d3, d1 + d3, d1 + d2};
  Mat3 m{};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int k = 0; k < 3; ++k) m[a][b] += r[a][k] * p[k] * r[b][k];
  return {m[0][0], 0.5 * (m[0][1] + m[1][0]), 0.5 * (m[0][2] + m[2][0]),
          m[1][1], 0.5 * (m[1][2] + m[2][1]), m[2][2]};
}

}  // namespace

std::string pendulumUrdf(double mass, double radius, double izz) {
  if (!(mass >= 0.0) || !std::isfinite(mass) || !std::isfinite(radius) || !std::isfinite(izz))
    throw std::invalid_argument("pendulumUrdf: mass must be finite and >= 0, radius and izz finite");
  const double izzCom = izz - mass * radius * radius;
  if (izzCom < 0.0)
    throw std::invalid_argument("pendulumUrdf: izz must be at least mass*radius^2 (izz = " +
                                std::to_string(izz) +
                                ", mass*radius^2 = " + std::to_string(mass * radius * radius) + ")");
  auto os = exactStream();
  header(os, "pendulum");
  bareLink(os, "base");
  joint(os, "joint", "revolute", "base", "arm", {0, 0, 0}, {0, 0, 0}, {0, 0, 1});
  // ixx = iyy = izz_com: a valid (flat-disc-like) inertia, izz about the joint axis exact.
  massiveLink(os, "arm", mass, {radius, 0, 0}, {0, 0, 0}, {izzCom, 0, 0, izzCom, 0, izzCom});
  footer(os);
  return os.str();
}

std::string sixAxisArmUrdf() {
  auto os = exactStream();
  header(os, "six_axis_arm");
  const Vec3 zero{0, 0, 0};
  const Vec3 ax{1, 0, 0}, ay{0, 1, 0}, az{0, 0, 1};
  bareLink(os, "base_link");

  joint(os, "joint_1", "revolute", "base_link", "link_1", {0, 0, 0.15}, zero, az,
        {-2.9, 2.9, 300, 2.5});
  massiveLink(os, "link_1", 7.5, {0.01, -0.005, 0.09}, {0.05, -0.03, 0.1},
              {0.055, 0.0012, -0.0021, 0.048, 0.0009, 0.032});

  joint(os, "joint_2", "revolute", "link_1", "link_2", {0, 0, 0.18}, zero, ay,
        {-1.9, 1.9, 300, 2.5});
  massiveLink(os, "link_2", 6.2, {0.015, 0.02, 0.175}, {0.0, 0.08, -0.04},
              {0.085, -0.0011, 0.0035, 0.082, -0.0017, 0.018});

  joint(os, "joint_3", "revolute", "link_2", "link_3", {0, 0, 0.35}, zero, ay,
        {-2.5, 2.5, 150, 3.0});
  massiveLink(os, "link_3", 3.8, {0.06, -0.01, 0.03}, {0.12, 0.0, 0.07},
              {0.012, 0.0006, -0.0013, 0.021, 0.0004, 0.019});

  joint(os, "joint_4", "revolute", "link_3", "link_4", {0.1, 0, 0.05}, zero, ax,
        {-3.1, 3.1, 50, 4.0});
  massiveLink(os, "link_4", 2.4, {0.13, 0.004, -0.006}, {-0.06, 0.03, 0.02},
              {0.0042, -0.0003, 0.0002, 0.016, 0.00015, 0.0155});

  joint(os, "joint_5", "revolute", "link_4", "link_5", {0.25, 0, 0}, zero, ay,
        {-2.1, 2.1, 30, 4.5});
  massiveLink(os, "link_5", 1.3, {0.03, 0.0, 0.004}, {0.1, -0.05, 0.0},
              {0.0016, 0.00004, -0.00011, 0.0019, 0.00002, 0.0013});

  joint(os, "joint_6", "revolute", "link_5", "link_6", {0.08, 0, 0}, zero, ax,
        {-6.2, 6.2, 20, 6.0});
  massiveLink(os, "link_6", 1.0, {0.012, 0.001, -0.002}, {0.0, 0.02, 0.15},
              {0.00045, 0.00001, 0.00002, 0.00038, -0.00001, 0.0004});

  // Tool frame: z along the flange normal (the link_6 x axis).
  joint(os, "tool_joint", "fixed", "link_6", "tool", {0.03, 0, 0}, {0, kPi / 2, 0});
  massiveLink(os, "tool", 1.5, {0.005, -0.01, 0.06}, {0.2, 0.0, -0.1},
              {0.0031, -0.00012, 0.0002, 0.0028, 0.00008, 0.0012});
  footer(os);
  return os.str();
}

std::string treeWithPrismaticUrdf() {
  auto os = exactStream();
  header(os, "tree_with_prismatic");
  const Vec3 zero{0, 0, 0};
  bareLink(os, "base");

  joint(os, "torso_joint", "revolute", "base", "torso", {0, 0, 0.5}, zero, {0, 0, 1},
        {-3.0, 3.0, 200, 2.0});
  massiveLink(os, "torso", 8.0, {0.02, 0.0, 0.15}, {0.1, -0.05, 0.2},
              {0.12, 0.002, -0.003, 0.10, 0.001, 0.05});

  // Left branch: shoulder, a fixed bracket carrying mass, a tilted slide.
  joint(os, "left_shoulder", "revolute", "torso", "left_upper", {0, 0.2, 0.3}, {0.3, 0, 0},
        {0, 1, 0}, {-2.0, 2.0, 100, 3.0});
  massiveLink(os, "left_upper", 2.0, {0.01, 0.0, -0.12}, {0.0, 0.1, 0.05},
              {0.011, 0.0003, 0.0004, 0.012, -0.0002, 0.002});
  joint(os, "left_bracket_joint", "fixed", "left_upper", "left_bracket", {0, 0, -0.25},
        {0, 0.2, 0.1});
  massiveLink(os, "left_bracket", 0.8, {0.02, 0.01, -0.03}, {0.3, 0.0, -0.2},
              {0.0012, -0.0001, 0.00005, 0.0010, 0.00007, 0.0009});
  joint(os, "left_slide", "prismatic", "left_bracket", "left_slider", {0.05, 0, -0.05}, zero,
        {0.6, 0, 0.8}, {-0.1, 0.2, 80, 0.5});
  massiveLink(os, "left_slider", 0.5, {0.0, 0.01, 0.02}, {-0.1, 0.2, 0.0},
              {0.0006, 0.00002, -0.00003, 0.0005, 0.00001, 0.0004});

  // Right branch: shoulder, elbow, a fixed hand carrying mass.
  joint(os, "right_shoulder", "revolute", "torso", "right_upper", {0, -0.2, 0.3},
        {-0.3, 0, 0}, {0, 1, 0}, {-2.0, 2.0, 100, 3.0});
  massiveLink(os, "right_upper", 2.0, {-0.01, 0.0, -0.12}, {0.0, -0.1, 0.05},
              {0.011, -0.0003, 0.0004, 0.012, 0.0002, 0.002});
  joint(os, "right_elbow", "revolute", "right_upper", "right_lower", {0, 0, -0.28}, zero,
        {1, 0, 0}, {-2.5, 2.5, 60, 3.5});
  massiveLink(os, "right_lower", 1.5, {0.0, 0.01, -0.11}, {0.15, 0.0, 0.1},
              {0.0075, 0.0001, -0.0002, 0.0078, 0.0003, 0.0011});
  joint(os, "right_hand_joint", "fixed", "right_lower", "right_hand", {0, 0, -0.25},
        {0.1, 0, 0.2});
  massiveLink(os, "right_hand", 0.6, {0.0, 0.0, -0.04}, {0.0, 0.25, -0.15},
              {0.0008, 0.00002, 0.00004, 0.0007, -0.00003, 0.0005});
  footer(os);
  return os.str();
}

std::string numbered(std::string prefix, int k) {
  prefix += std::to_string(k);
  return prefix;
}

std::string randomChainUrdf(int n, unsigned seed) {
  if (n < 1) throw std::invalid_argument("randomChainUrdf: n must be >= 1");
  Random rnd(seed);
  auto os = exactStream();
  header(os, "random_chain_" + std::to_string(n) + "_" + std::to_string(seed));
  bareLink(os, "base");
  std::string parent = "base";
  for (int k = 1; k <= n; ++k) {
    const std::string child = numbered("l", k);
    const bool prismatic = (k == 3);
    const Vec3 xyz = rnd.box(0.3);
    const Vec3 rpy = rnd.rpy();
    const Vec3 axis = rnd.tiltedAxis();
    const Limit limit = prismatic ? Limit{-0.5, 0.5, 100, 1.0} : kRevoluteLimit;
    joint(os, numbered("j", k), prismatic ? "prismatic" : "revolute", parent, child, xyz,
          rpy, axis, limit);

    const double mass = rnd.uniform(0.5, 5.0);
    const Vec3 comXyz = rnd.box(0.2);
    const Vec3 comRpy = rnd.rpy();
    // Second moments per unit mass in [0.0005, 0.02] m², so the principal moments are
    // those of a body of a few centimetres to ~20 cm.
    const double d1 = mass * rnd.uniform(0.0005, 0.02);
    const double d2 = mass * rnd.uniform(0.0005, 0.02);
    const double d3 = mass * rnd.uniform(0.0005, 0.02);
    const Inertia inertia = rotatedInertia(d1, d2, d3, rotationRpy(rnd.rpy()));
    massiveLink(os, child, mass, comXyz, comRpy, inertia);
    parent = child;
  }
  footer(os);
  return os.str();
}

namespace {

// A random link: mass 0.2..4 kg, a rotated inertial with products of inertia.
void randomLink(std::ostream& os, Random& rnd, const std::string& name) {
  const double mass = rnd.uniform(0.2, 4.0);
  const double d1 = mass * rnd.uniform(0.0005, 0.02), d2 = mass * rnd.uniform(0.0005, 0.02),
               d3 = mass * rnd.uniform(0.0005, 0.02);
  massiveLink(os, name, mass, rnd.box(0.1), rnd.rpy(), rotatedInertia(d1, d2, d3, rotationRpy(rnd.rpy())));
}

std::string mimicTag(bool mimic, const std::string& leader, double multiplier, double offset) {
  if (!mimic) return "";
  auto os = exactStream();
  os << "    <mimic joint=\"" << leader << "\" multiplier=\"" << multiplier << "\" offset=\"" << offset << "\"/>\n";
  return os.str();
}

// Revolute joints <jointPrefix>1..n from `parent`, each with a random origin (within `reach`)
// and a tilted axis, moving links <linkPrefix>1..n; tags[k − 1] inside joint k. The last link.
std::string randomRevoluteChain(std::ostream& os, Random& rnd, std::string parent, const std::string& jointPrefix,
                                const std::string& linkPrefix, double reach, const std::vector<std::string>& tags) {
  for (int k = 1; k <= static_cast<int>(tags.size()); ++k) {
    const std::string child = numbered(linkPrefix, k);
    joint(os, numbered(jointPrefix, k), "revolute", parent, child, rnd.box(reach), rnd.rpy(), rnd.tiltedAxis(),
          kRevoluteLimit, tags[k - 1]);
    randomLink(os, rnd, child);
    parent = child;
  }
  return parent;
}

}  // namespace

std::string gripperUrdf(bool mimic) {
  Random rnd(41);
  auto os = exactStream();
  header(os, "gripper_arm");
  bareLink(os, "base");
  randomRevoluteChain(os, rnd, "base", "joint_", "link_", 0.2, {"", "", ""});
  joint(os, "palm_joint", "fixed", "link_3", "palm", {0.05, 0, 0.1}, {0, 0.3, 0});
  randomLink(os, rnd, "palm");
  const Limit finger{-0.01, 0.04, 20, 0.2};
  joint(os, "grip", "prismatic", "palm", "slider", {0, 0, 0.05}, {0.1, 0, 0}, {0, 0, 1}, finger);
  randomLink(os, rnd, "slider");
  joint(os, "finger_a_joint", "prismatic", "slider", "finger_a", {0, 0.02, 0.03}, {0, 0, 0.2}, {0, 1, 0}, finger,
        mimicTag(mimic, "grip", 1, 0));
  randomLink(os, rnd, "finger_a");
  joint(os, "finger_b_joint", "prismatic", "slider", "finger_b", {0, -0.02, 0.03}, {0, 0, -0.2}, {0, 0.6, 0.8},
        finger, mimicTag(mimic, "grip", -1, 0.01));
  randomLink(os, rnd, "finger_b");
  footer(os);
  return os.str();
}

std::string mimicChainUrdf(bool mimic) {
  Random rnd(43);
  auto os = exactStream();
  header(os, "mimic_chain");
  bareLink(os, "base");
  randomRevoluteChain(os, rnd, "base", "j", "l", 0.3,
                      {"", "", mimicTag(mimic, "j2", 0.5, 0.1), mimicTag(mimic, "j3", -2, 0.3), ""});
  footer(os);
  return os.str();
}

std::string humanoidUrdf() {
  Random rnd(47);
  auto os = exactStream();
  header(os, "humanoid");
  bareLink(os, "base_link");
  joint(os, "torso_joint", "revolute", "base_link", "torso", {0, 0, 0.8}, {0, 0, 0.1}, {0, 0, 1});
  randomLink(os, rnd, "torso");
  // A few fixed sensor links on a link, each with a little mass.
  int sensors = 0;
  const auto addSensors = [&](const std::string& link, int count) {
    for (int s = 0; s < count; ++s) {
      const std::string name = numbered(link + "_sensor_", s);
      joint(os, name + "_joint", "fixed", link, name, rnd.box(0.1), rnd.rpy());
      if (s % 2 == 0) bareLink(os, name);
      else randomLink(os, rnd, name);
      ++sensors;
    }
  };
  addSensors("torso", 6);
  // The head: pan and tilt, a camera tree of fixed links.
  joint(os, "head_pan", "revolute", "torso", "head_pan_link", {0, 0, 0.5}, {0, 0, 0}, {0, 0, 1});
  randomLink(os, rnd, "head_pan_link");
  joint(os, "head_tilt", "revolute", "head_pan_link", "head", {0.05, 0, 0.1}, {0, 0, 0}, {0, 1, 0});
  randomLink(os, rnd, "head");
  addSensors("head", 10);
  // Two 7-axis arms with a two-finger hand each.
  for (const std::string side : {"left", "right"}) {
    std::string parent = "torso";
    for (int k = 1; k <= 7; ++k) {
      const std::string child = side + numbered("_link_", k);
      const Vec3 origin = k == 1 ? Vec3{0, side == "left" ? 0.25 : -0.25, 0.4} : rnd.box(0.15);
      joint(os, side + numbered("_j", k), "revolute", parent, child, origin, rnd.rpy(), rnd.tiltedAxis());
      randomLink(os, rnd, child);
      addSensors(child, 4);
      parent = child;
    }
    joint(os, side + "_tool_joint", "fixed", parent, side + "_tool", {0, 0, 0.08}, {0, 0, 0});
    randomLink(os, rnd, side + "_tool");
    for (const std::string finger : {"_finger_a", "_finger_b"}) {
      joint(os, side + finger + "_joint", "prismatic", side + "_tool", side + finger, rnd.box(0.03), rnd.rpy(),
            {0, 1, 0}, {-0.01, 0.04, 20, 0.2});
      randomLink(os, rnd, side + finger);
      addSensors(side + finger, 2);
    }
  }
  footer(os);
  return os.str();
}

RosPackageTree writeRosPackageTree(const std::string& stem) {
  namespace fs = std::filesystem;
  static std::atomic<unsigned> counter{0};
  RosPackageTree tree;
  tree.root = (scratchDirectory() / (stem + "_" + std::to_string(counter++))).string();
  tree.workspace = tree.root + "/ws/src";
  const fs::path fixture = fs::path(APPELL_SOURCE_DIR) / "tests/fixtures/demo_robot";
  const fs::path package = fs::path(tree.workspace) / "vendor_robots" / "demo_description";
  fs::create_directories(package.parent_path());
  fs::create_directories(fs::path(tree.root) / "elsewhere");
  fs::copy(fixture / "demo_description", package, fs::copy_options::recursive);
  fs::copy_file(fs::path(APPELL_SOURCE_DIR) / "models/fanuc_lrmate200ic5h/meshes/base_link.stl", package / "meshes" / "base.stl");
  tree.urdfPath = tree.root + "/elsewhere/demo.urdf";
  fs::copy_file(fixture / "demo.urdf", tree.urdfPath);
  return tree;
}

std::string writeTempUrdf(const std::string& urdfText, const std::string& stem) {
  static std::atomic<unsigned> counter{0};
  const auto path = scratchDirectory() / (stem + "_" + std::to_string(counter++) + ".urdf");
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << urdfText;
  out.close();
  if (!out) throw std::runtime_error("writeTempUrdf: cannot write " + path.string());
  return path.string();
}

}  // namespace appell::test
