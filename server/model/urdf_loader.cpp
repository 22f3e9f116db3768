// URDF -> engine::Model: joint frames evaluated at q = 0 (MATH.md §1), fixed links merged
// into their moving body through pseudo-inertias (MATH.md §4).
#include "model/urdf_loader.hpp"

#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <unordered_map>
#include <vector>

namespace appell::model {
namespace {

using engine::JointSpec;
using engine::JointType;
using engine::MassProperties;
using engine::Matrix3;
using engine::Matrix4;
using engine::Vector3;

[[noreturn]] void fail(const std::string& message) { throw ModelError(message); }
[[noreturn]] void failOption(std::vector<std::string> option, const std::string& message) {
  throw ModelError(message, std::move(option));
}

std::string inQuotes(const std::string& name) { return "'" + name + "'"; }


std::string decimal(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// ---------------------------------------------------------------------------------------
// Capturing console_bridge: urdfdom reports through it (to stderr by default).

// The error messages and the warnings of the parse running on this thread, or null outside a parse.
thread_local std::vector<std::string>* tCapturedMessages = nullptr;
thread_local std::vector<std::string>* tCapturedWarnings = nullptr;

// console_bridge has one global handler. While any parse runs, this one is installed: a
// message logged by a parsing thread goes to that parse's list, any other to the handler the
// program had. Only installing and restoring it is serialised, so parses run in parallel.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* filename,
           int line) override {
    if (tCapturedMessages != nullptr) {
      if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) tCapturedMessages->push_back(text);
      else if (level == console_bridge::CONSOLE_BRIDGE_LOG_WARN) tCapturedWarnings->push_back(text);
    } else if (previous_ != nullptr) {
      previous_->log(text, level, filename, line);
    }
  }

  // The first parse to start installs the handler, the last to end restores the program's.
  void begin() {
    std::lock_guard lock(mutex_);
    if (parses_++ > 0) return;
    previous_ = console_bridge::getOutputHandler();
    level_ = console_bridge::getLogLevel();
    console_bridge::useOutputHandler(this);
    if (level_ > console_bridge::CONSOLE_BRIDGE_LOG_ERROR)
      console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_ERROR);  // urdfdom's errors must reach us
  }
  void end() {
    std::lock_guard lock(mutex_);
    if (--parses_ > 0) return;
    console_bridge::restorePreviousOutputHandler();
    console_bridge::setLogLevel(level_);
  }

 private:
  std::mutex mutex_;
  int parses_ = 0;
  console_bridge::OutputHandler* previous_ = nullptr;
  console_bridge::LogLevel level_ = console_bridge::CONSOLE_BRIDGE_LOG_ERROR;
};

CaptureHandler& captureHandler() {
  static CaptureHandler handler;  // lives for the whole program: console_bridge may still point at it
  return handler;
}

// While alive, urdfdom's error messages and warnings on this thread go to messages() and
// warnings() instead of the console.
class ConsoleCapture {
 public:
  ConsoleCapture() {
    captureHandler().begin();
    tCapturedMessages = &messages_;
    tCapturedWarnings = &warnings_;
  }
  ~ConsoleCapture() {
    tCapturedMessages = nullptr;
    tCapturedWarnings = nullptr;
    captureHandler().end();
  }
  ConsoleCapture(const ConsoleCapture&) = delete;
  ConsoleCapture& operator=(const ConsoleCapture&) = delete;

  const std::vector<std::string>& messages() const { return messages_; }
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  std::vector<std::string> messages_, warnings_;
};

// urdfdom's warnings (an undefined material, say) are added to `warnings`.
urdf::ModelInterfaceSharedPtr parseWithUrdfdom(const std::string& text, std::vector<engine::ModelWarning>& warnings) {
  std::vector<std::string> messages;
  urdf::ModelInterfaceSharedPtr model;
  {
    ConsoleCapture capture;
    try {
      model = urdf::parseURDF(text);
    } catch (const std::exception& e) {
      model.reset();
      messages.push_back(e.what());
    }
    messages.insert(messages.begin(), capture.messages().begin(), capture.messages().end());
    std::set<std::string> said;  // urdfdom says some twice (an undefined material: for the visual and for its list)
    for (const std::string& warning : capture.warnings())
      if (said.insert(warning).second) {
        // "link 'x' material 'y' undefined.": the link it names
        const std::size_t open = warning.rfind("link '", 0) == 0 ? 6 : std::string::npos;
        const std::size_t close = open == std::string::npos ? open : warning.find('\'', open);
        const std::string link = close == std::string::npos ? "" : warning.substr(open, close - open);
        warnings.push_back({"urdf_warning", link, "urdfdom: " + warning});
      }
  }
  // urdfdom sometimes logs an error and still returns a model (a malformed <inertial> is
  // dropped to mass 0, for one): any error rejects the URDF.
  if (model == nullptr || !messages.empty()) {
    std::string joined;
    for (const std::string& message : messages) joined += (joined.empty() ? "" : "; ") + message;
    fail("urdfdom rejected the URDF: " + (joined.empty() ? std::string("no reason given") : joined));
  }
  return model;
}

// ---------------------------------------------------------------------------------------
// Document order and graph checks (tinyxml2), before urdfdom sees the text.

struct XmlJoint {
  std::string name;
  std::string type;
  std::string parentLink;
  std::string childLink;
};

struct XmlGraph {
  std::vector<std::string> links;  // document order
  std::vector<XmlJoint> joints;    // document order
  std::string root;
  std::vector<engine::ModelWarning> warnings;  // what urdfdom takes silently
};

// Colours that are not four numbers (rgba="0.8 0.2 0.2", as RGB): urdfdom takes them for black,
// without a word; said once per <material>, with its link ("" for one at the top level).
void warnOfMalformedColours(const tinyxml2::XMLElement& robot, std::vector<engine::ModelWarning>& warnings) {
  const auto check = [&](const tinyxml2::XMLElement& material, const std::string& link) {
    const tinyxml2::XMLElement* colour = material.FirstChildElement("color");
    const char* rgba = colour != nullptr ? colour->Attribute("rgba") : nullptr;
    if (rgba == nullptr) return;
    std::istringstream in(rgba);
    int numbers = 0;
    for (std::string word; in >> word;) ++numbers;
    if (numbers == 4) return;
    const char* name = material.Attribute("name");
    warnings.push_back({"urdf_warning", link,
                        "material " + inQuotes(name != nullptr ? name : "") + (link.empty() ? "" : " of link " + inQuotes(link)) +
                            ": rgba=\"" + rgba + "\" holds " + std::to_string(numbers) +
                            " numbers, where URDF's are 4 (red, green, blue, alpha in 0..1): urdfdom reads it as black"});
  };
  for (const auto* material = robot.FirstChildElement("material"); material != nullptr; material = material->NextSiblingElement("material"))
    check(*material, "");
  for (const auto* link = robot.FirstChildElement("link"); link != nullptr; link = link->NextSiblingElement("link"))
    for (const auto* visual = link->FirstChildElement("visual"); visual != nullptr; visual = visual->NextSiblingElement("visual"))
      if (const auto* material = visual->FirstChildElement("material")) check(*material, link->Attribute("name"));
}

std::string requiredAttribute(const tinyxml2::XMLElement* element, const char* attribute,
                              const std::string& owner) {
  const char* value = element->Attribute(attribute);
  if (value == nullptr || *value == '\0') {
    fail(owner + ": <" + element->Name() + "> has no '" + attribute + "' attribute (line " +
         std::to_string(element->GetLineNum()) + ")");
  }
  return value;
}

std::string childLinkAttribute(const tinyxml2::XMLElement* joint, const char* tag,
                               const std::string& owner) {
  const tinyxml2::XMLElement* element = joint->FirstChildElement(tag);
  if (element == nullptr) fail(owner + ": no <" + tag + "> element");
  return requiredAttribute(element, "link", owner);
}

// xacro is a macro language over URDF: its text needs the xacro tool first. xacro's output
// keeps the xmlns:xacro attribute, so only xacro elements, $(arg …) and ${…} substitutions tell,
// and $(find …) outside a mesh's filename (there it names a package's folder, as package:// does);
// comments do not count.
void rejectXacro(const tinyxml2::XMLDocument& doc) {
  std::vector<const tinyxml2::XMLElement*> open = {doc.RootElement()};  // depth first, without recursion
  while (!open.empty()) {
    const tinyxml2::XMLElement* e = open.back();
    open.pop_back();
    if (e == nullptr) continue;
    std::string found;
    if (std::string_view(e->Name()).starts_with("xacro:")) found = "<" + std::string(e->Name()) + ">";
    for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a != nullptr && found.empty(); a = a->Next()) {
      const std::string_view value = a->Value();
      const bool meshFile = std::string_view(e->Name()) == "mesh" && std::string_view(a->Name()) == "filename";
      if (value.find("$(arg ") != std::string_view::npos || value.find("${") != std::string_view::npos ||
          (!meshFile && value.find("$(find ") != std::string_view::npos))
        found = std::string(a->Name()) + "=\"" + std::string(value) + "\"";
    }
    if (!found.empty())
      fail("this is xacro, not URDF (line " + std::to_string(e->GetLineNum()) + ": " + found +
           "): expand it first (ros2 run xacro xacro robot.urdf.xacro > robot.urdf, or rosrun xacro xacro with ROS 1)");
    // Children go on the stack last first, so that the first xacro in the text is the one named.
    for (const auto* child = e->LastChildElement(); child != nullptr; child = child->PreviousSiblingElement()) open.push_back(child);
  }
}

XmlGraph readGraph(const std::string& text) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS) {
    fail("malformed XML at line " + std::to_string(doc.ErrorLineNum()) + ": " + doc.ErrorStr());
  }
  rejectXacro(doc);
  const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) fail("malformed URDF: no <robot> element");

  XmlGraph graph;
  std::unordered_map<std::string, bool> linkSeen;
  for (const auto* link = robot->FirstChildElement("link"); link != nullptr;
       link = link->NextSiblingElement("link")) {
    const std::string name = requiredAttribute(link, "name", "a link");
    if (linkSeen[name]) fail("link " + inQuotes(name) + ": defined twice");
    linkSeen[name] = true;
    graph.links.push_back(name);
  }
  if (graph.links.empty()) fail("malformed URDF: no <link> element");
  warnOfMalformedColours(*robot, graph.warnings);

  std::unordered_map<std::string, bool> jointSeen;
  for (const auto* element = robot->FirstChildElement("joint"); element != nullptr;
       element = element->NextSiblingElement("joint")) {
    XmlJoint joint;
    joint.name = requiredAttribute(element, "name", "a joint");
    const std::string owner = "joint " + inQuotes(joint.name);
    if (jointSeen[joint.name]) fail(owner + ": defined twice");
    jointSeen[joint.name] = true;
    joint.type = requiredAttribute(element, "type", owner);
    // floating and planar joints are kept for now: above a chain's root they only place it
    if (joint.type != "revolute" && joint.type != "continuous" && joint.type != "prismatic" &&
        joint.type != "fixed" && joint.type != "floating" && joint.type != "planar") {
      fail(owner + ": unknown joint type '" + joint.type + "'");
    }
    joint.parentLink = childLinkAttribute(element, "parent", owner);
    joint.childLink = childLinkAttribute(element, "child", owner);
    if (!linkSeen.contains(joint.parentLink)) {
      fail(owner + ": parent link " + inQuotes(joint.parentLink) + " does not exist");
    }
    if (!linkSeen.contains(joint.childLink)) {
      fail(owner + ": child link " + inQuotes(joint.childLink) + " does not exist");
    }
    if (joint.parentLink == joint.childLink) {
      fail(owner + ": connects link " + inQuotes(joint.childLink) + " to itself (a cycle)");
    }
    graph.joints.push_back(joint);
  }

  // Each link has at most one parent joint.
  std::unordered_map<std::string, int> parentJoint;
  for (int j = 0; j < static_cast<int>(graph.joints.size()); ++j) {
    const XmlJoint& joint = graph.joints[j];
    const auto [it, inserted] = parentJoint.emplace(joint.childLink, j);
    if (!inserted) {
      fail("link " + inQuotes(joint.childLink) + ": has two parent joints, " +
           inQuotes(graph.joints[it->second].name) + " and " + inQuotes(joint.name));
    }
  }

  // Following parent joints from any link must end at a root, not loop.
  enum class Mark { kNew, kOnPath, kDone };
  std::unordered_map<std::string, Mark> mark;
  for (const std::string& link : graph.links) {
    std::vector<std::string> path;
    std::string current = link;
    while (mark[current] == Mark::kNew) {
      mark[current] = Mark::kOnPath;
      path.push_back(current);
      const auto up = parentJoint.find(current);
      if (up == parentJoint.end()) break;
      current = graph.joints[up->second].parentLink;
      if (mark[current] == Mark::kOnPath) {
        fail("joint " + inQuotes(graph.joints[up->second].name) + ": closes a cycle through link " +
             inQuotes(current));
      }
    }
    for (const std::string& visited : path) mark[visited] = Mark::kDone;
  }

  std::vector<std::string> roots;
  for (const std::string& link : graph.links) {
    if (!parentJoint.contains(link)) roots.push_back(link);
  }
  if (roots.size() > 1) {
    std::string names;
    for (const std::string& root : roots) names += (names.empty() ? "" : ", ") + inQuotes(root);
    fail("the links are not all connected: " + std::to_string(roots.size()) +
         " root links (" + names + "); link " + inQuotes(roots[1]) + " is not attached to " +
         inQuotes(roots[0]));
  }
  graph.root = roots.front();  // non-empty: without a root, the walk above finds a cycle
  return graph;
}

// ---------------------------------------------------------------------------------------
// Values.

Eigen::Isometry3d toIsometry(const urdf::Pose& pose) {
  const Eigen::Quaterniond rotation(pose.rotation.w, pose.rotation.x, pose.rotation.y,
                                    pose.rotation.z);
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
  transform.linear() = rotation.normalized().toRotationMatrix();
  transform.translation() = Vector3(pose.position.x, pose.position.y, pose.position.z);
  return transform;
}

bool isFinite(const urdf::Pose& pose) {
  return std::isfinite(pose.position.x) && std::isfinite(pose.position.y) &&
         std::isfinite(pose.position.z) && std::isfinite(pose.rotation.x) &&
         std::isfinite(pose.rotation.y) && std::isfinite(pose.rotation.z) &&
         std::isfinite(pose.rotation.w);
}

// The link's <inertial> as mass properties in the link frame: com = origin xyz,
// I_link = R I Rᵀ with R the origin's rotation. Rejects what no body can have.
MassProperties linkMassProperties(const urdf::Link& link) {
  MassProperties body;
  if (link.inertial == nullptr) return body;  // massless
  const urdf::Inertial& inertial = *link.inertial;
  const std::string owner = "link " + inQuotes(link.name);
  if (!std::isfinite(inertial.mass)) fail(owner + ": mass is not finite");
  if (inertial.mass < 0) {
    std::ostringstream out;
    out << owner << ": negative mass " << inertial.mass << " kg";
    fail(out.str());
  }
  if (!isFinite(inertial.origin)) fail(owner + ": inertial origin is not finite");
  Matrix3 inertia;
  inertia << inertial.ixx, inertial.ixy, inertial.ixz,  //
      inertial.ixy, inertial.iyy, inertial.iyz,         //
      inertial.ixz, inertial.iyz, inertial.izz;
  if (const std::string problem = engine::inertiaProblem(inertia); !problem.empty()) fail(owner + ": " + problem);
  const Eigen::Isometry3d origin = toIsometry(inertial.origin);
  body.mass = inertial.mass;
  body.com = origin.translation();
  body.inertia = origin.linear() * inertia * origin.linear().transpose();
  return body;
}

// A <limit>'s values. Zeros stand where a limit is not known: CAD exporters write lower =
// upper = 0 and velocity = 0, and urdfdom reads a missing lower or upper as 0. The range [0, 0]
// or a zero speed would forbid every motion, so they are read as no limit, with a
// `limit_placeholder` warning. (Another range of width zero is kept: a joint pinned on purpose.
// The effort is kept as given: nothing here limits by it.)
engine::JointLimits jointLimits(const urdf::Joint& joint, std::vector<engine::ModelWarning>& warnings) {
  engine::JointLimits limits;
  if (joint.limits != nullptr) {
    std::vector<std::string> placeholders;
    if (joint.type != urdf::Joint::CONTINUOUS) {
      if (joint.limits->lower == 0 && joint.limits->upper == 0) {
        placeholders.push_back("lower = upper = 0");
      } else {
        limits.lower = joint.limits->lower;
        limits.upper = joint.limits->upper;
      }
    }
    if (joint.limits->velocity == 0) placeholders.push_back("velocity = 0");
    else limits.velocity = joint.limits->velocity;
    limits.effort = joint.limits->effort;
    if (!placeholders.empty()) {
      std::string list;
      for (const std::string& p : placeholders) list += (list.empty() ? "" : ", ") + p;
      warnings.push_back({"limit_placeholder", "",
                          "joint " + inQuotes(joint.name) + ": <limit> " + list + " read as no limit (CAD exporters write 0 where a limit is not known)",
                          Vector3::Zero(), joint.name});
    }
  }
  if (limits.lower > limits.upper) {
    std::ostringstream out;
    out << "joint " << inQuotes(joint.name) << ": lower limit " << limits.lower
        << " is above upper limit " << limits.upper;
    fail(out.str());
  }
  return limits;
}

bool isMovable(const XmlJoint& joint) { return joint.type != "fixed"; }


// How a movable joint of the description enters the model.
struct JointRole {
  enum Kind { kCoordinate, kFollower, kLocked } kind = kCoordinate;
  int leader = -1;  // kFollower: the graph index of the coordinate it follows
  double multiplier = 1, offset = 0;  // kFollower: q = multiplier · q_leader + offset
  double value = 0;                   // kLocked: rad or m
};

// What each joint's <mimic> says: q = multiplier · q_leader + offset; leader -1 for none.
struct Mimic {
  int leader = -1;  // graph index
  double multiplier = 1, offset = 0;
};

std::vector<Mimic> directMimics(const XmlGraph& graph, const urdf::ModelInterface& urdfModel,
                                const std::unordered_map<std::string, int>& jointIndex) {
  const int n = static_cast<int>(graph.joints.size());
  std::vector<Mimic> mimics(n);
  for (int j = 0; j < n; ++j) {
    const urdf::JointConstSharedPtr joint = urdfModel.getJoint(graph.joints[j].name);
    if (joint == nullptr || joint->mimic == nullptr) continue;
    const std::string owner = "joint " + inQuotes(joint->name);
    if (!isMovable(graph.joints[j])) fail(owner + ": a fixed joint cannot mimic");
    const auto leader = jointIndex.find(joint->mimic->joint_name);
    if (leader == jointIndex.end()) fail(owner + ": mimics " + inQuotes(joint->mimic->joint_name) + ", which does not exist");
    if (!isMovable(graph.joints[leader->second]))
      fail(owner + ": mimics " + inQuotes(joint->mimic->joint_name) + ", which is fixed");
    if (!std::isfinite(joint->mimic->multiplier) || !std::isfinite(joint->mimic->offset))
      fail(owner + ": mimic multiplier or offset is not finite");
    mimics[j] = {leader->second, joint->mimic->multiplier, joint->mimic->offset};
  }
  for (int j = 0; j < n; ++j) {
    std::vector<bool> seen(n, false);
    for (int k = j; mimics[k].leader >= 0; k = mimics[k].leader) {
      if (seen[k]) fail("joint " + inQuotes(graph.joints[j].name) + ": its mimic chain is a cycle");
      seen[k] = true;
    }
  }
  return mimics;
}

// The joint's motion by `value` about (revolute) or along (prismatic) its unit axis.
Eigen::Isometry3d jointMotion(const urdf::Joint& joint, double value) {
  const Vector3 axis = Vector3(joint.axis.x, joint.axis.y, joint.axis.z).normalized();
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  if (joint.type == urdf::Joint::PRISMATIC) motion.translation() = value * axis;
  else motion.linear() = Eigen::AngleAxisd(value, axis).toRotationMatrix();
  return motion;
}

}  // namespace

urdf::ModelInterfaceSharedPtr parseUrdfQuietly(const std::string& urdfText) {
  const ConsoleCapture capture;
  try {
    return urdf::parseURDF(urdfText);
  } catch (const std::exception&) {
    return nullptr;
  }
}

engine::Model loadUrdf(const std::string& urdfText, const LoadOptions& options) {
  XmlGraph graph = readGraph(urdfText);
  std::vector<engine::ModelWarning> warnings = graph.warnings;
  const urdf::ModelInterfaceSharedPtr urdfModel = parseWithUrdfdom(urdfText, warnings);
  const int jointCount = static_cast<int>(graph.joints.size());
  std::unordered_map<std::string, int> jointIndex, parentJoint;  // joint name -> index; link -> its parent joint
  for (int j = 0; j < jointCount; ++j) {
    jointIndex[graph.joints[j].name] = j;
    parentJoint[graph.joints[j].childLink] = j;
  }
  const std::unordered_map<std::string, bool> linkExists = [&] {
    std::unordered_map<std::string, bool> exists;
    for (const std::string& link : graph.links) exists[link] = true;
    return exists;
  }();

  // The kept links: all, or the chain root's subtree; the joints from the tip up to the root.
  std::string base = graph.root;
  std::vector<bool> onPath(jointCount, false);
  if (options.chain) {
    if (!linkExists.contains(options.chain->root)) failOption({"chain", "root"}, "chain: no link named " + inQuotes(options.chain->root));
    if (!linkExists.contains(options.chain->tip)) failOption({"chain", "tip"}, "chain: no link named " + inQuotes(options.chain->tip));
    if (options.chain->root == options.chain->tip)
      failOption({"chain", "tip"}, "chain: the tip is the root, " + inQuotes(options.chain->root) + ": no joint between them");
    base = options.chain->root;
    for (std::string link = options.chain->tip; link != base;) {
      const auto up = parentJoint.find(link);
      if (up == parentJoint.end())
        failOption({"chain", "tip"}, "chain: link " + inQuotes(options.chain->tip) + " is not below link " + inQuotes(base));
      onPath[up->second] = true;
      link = graph.joints[up->second].parentLink;
    }
  }
  std::unordered_map<std::string, bool> kept{{base, true}};
  {
    std::map<std::string, std::vector<int>> below;  // link -> joints below it
    for (int j = 0; j < jointCount; ++j) below[graph.joints[j].parentLink].push_back(j);
    for (std::vector<std::string> stack{base}; !stack.empty();) {
      const std::string link = stack.back();
      stack.pop_back();
      for (int j : below[link]) {
        kept[graph.joints[j].childLink] = true;
        stack.push_back(graph.joints[j].childLink);
      }
    }
  }

  // A floating or planar joint places the chain's root when it is above it (at its origin, as a
  // locked joint at 0); anywhere it would move it is refused.
  for (XmlJoint& joint : graph.joints) {
    if (joint.type != "floating" && joint.type != "planar") continue;
    if (kept.contains(joint.childLink) && joint.childLink != base)
      fail("joint " + inQuotes(joint.name) + ": " + joint.type + " joints are not supported" +
           (options.chain ? "" : " (a chain from a link below it leaves it out)"));
    joint.type = "fixed";
  }

  // Roles: joints named in `locked` and the joints off the chain (mimics aside) are locked at
  // their value; every other mimic follows its chain of leaders up to the first that is locked
  // (then it is locked too, at the composed value) or that is a coordinate. Along the chain
  // q_F = m_F q_L + o_F and q_L = m_L q_K + o_L give q_F = m_F m_L q_K + (m_F o_L + o_F).
  const std::vector<Mimic> mimics = directMimics(graph, *urdfModel, jointIndex);
  for (const auto& [name, value] : options.locked) {
    const auto it = jointIndex.find(name);
    if (it == jointIndex.end()) failOption({"locked", name}, "locked: no joint named " + inQuotes(name));
    if (!isMovable(graph.joints[it->second])) failOption({"locked", name}, "locked: joint " + inQuotes(name) + " is fixed");
    if (!std::isfinite(value)) failOption({"locked", name}, "locked: the value of joint " + inQuotes(name) + " is not finite");
    if (std::abs(value) > kLargestJointValue)  // beyond any pose; 1e200 m made the merged inertia overflow
      failOption({"locked", name}, "locked: the value of joint " + inQuotes(name) + ", " + decimal(value) + ", is beyond any pose (at most " +
                                       decimal(kLargestJointValue) + " rad or m)");
  }
  const auto lockedValue = [&](int j) {
    const auto it = options.locked.find(graph.joints[j].name);
    return it == options.locked.end() ? 0.0 : it->second;
  };
  const auto dropped = [&](int j) { return options.chain && !kept.contains(graph.joints[j].parentLink); };
  std::vector<JointRole> roles(jointCount);
  for (int j = 0; j < jointCount; ++j) {
    if (!isMovable(graph.joints[j])) continue;
    const bool isMimic = mimics[j].leader >= 0;
    const bool named = options.locked.contains(graph.joints[j].name);
    if (named || (!isMimic && (dropped(j) || (options.chain && !onPath[j])))) roles[j] = {JointRole::kLocked, -1, 1, 0, lockedValue(j)};
  }
  for (int j = 0; j < jointCount; ++j) {
    if (mimics[j].leader < 0 || roles[j].kind == JointRole::kLocked) continue;
    double multiplier = mimics[j].multiplier, offset = mimics[j].offset;
    int k = mimics[j].leader;
    while (roles[k].kind != JointRole::kLocked && mimics[k].leader >= 0) {
      offset = multiplier * mimics[k].offset + offset;
      multiplier *= mimics[k].multiplier;
      k = mimics[k].leader;
    }
    if (roles[k].kind == JointRole::kLocked) {
      roles[j] = {JointRole::kLocked, -1, 1, 0, multiplier * roles[k].value + offset};
      const std::string& leader = graph.joints[k].name;
      if (onPath[j] && !options.locked.contains(leader))  // the chain moves it, but not the joint it follows
        warnings.push_back({"mimic_held", "",
                            "joint " + inQuotes(graph.joints[j].name) + " is on the chain but follows " + inQuotes(leader) +
                                ", which the chain does not move: it is held at " + decimal(roles[j].value) +
                                " (take the chain through " + inQuotes(leader) + " to move it)",
                            Vector3::Zero(), graph.joints[j].name});
    } else if (dropped(j)) {
      roles[j] = {JointRole::kLocked, -1, 1, 0, offset};  // off the chain: its leader counts as 0
    } else {
      roles[j] = {JointRole::kFollower, k, multiplier, offset, 0};
    }
  }
  for (const auto& [name, value] : options.locked) {  // a follower locked by name no longer follows
    const int j = jointIndex.at(name);
    if (mimics[j].leader < 0) continue;
    int k = mimics[j].leader;
    while (roles[k].kind != JointRole::kLocked && mimics[k].leader >= 0) k = mimics[k].leader;
    if (roles[k].kind != JointRole::kLocked)
      warnings.push_back({"mimic_held", "",
                          "joint " + inQuotes(name) + " follows " + inQuotes(graph.joints[mimics[j].leader].name) +
                              " (mimic) but is locked: it is held at " + decimal(value) + " while " +
                              inQuotes(graph.joints[k].name) + " moves (lock that one to hold both)",
                          Vector3::Zero(), name});
  }

  // Movable joints in document order: the specs, and the coordinates among them.
  std::unordered_map<std::string, int> specIndex;  // joint name -> spec
  std::vector<int> specJoint;                      // spec -> graph joint
  for (int j = 0; j < jointCount; ++j) {
    if (!isMovable(graph.joints[j]) || roles[j].kind == JointRole::kLocked) continue;
    specIndex[graph.joints[j].name] = static_cast<int>(specJoint.size());
    specJoint.push_back(j);
  }
  if (specJoint.empty() && options.chain)
    failOption({"chain"}, "chain: no joint between " + inQuotes(options.chain->root) + " and " + inQuotes(options.chain->tip) +
                              " moves (each is fixed, locked, or a mimic of a joint off the chain)");
  if (specJoint.empty() && !options.locked.empty())
    failOption({"locked"}, "locked: no joint is left to move (each movable joint is locked, or a mimic of a locked one)");
  if (specJoint.empty()) fail("no movable joint: the URDF has only fixed or locked joints, or none");

  std::map<std::string, std::vector<const XmlJoint*>> childJoints;  // link -> joints below it
  for (const XmlJoint& joint : graph.joints) childJoints[joint.parentLink].push_back(&joint);

  // Walk from the root: each link's frame at q = 0 (T_child = T_parent · origin · locked
  // motion), and the body that carries it (-1 = the fixed base).
  std::unordered_map<std::string, Eigen::Isometry3d> linkPose{
      {graph.root, Eigen::Isometry3d::Identity()}};
  std::unordered_map<std::string, int> linkBody{{graph.root, -1}};
  std::vector<JointSpec> specs(specJoint.size());
  std::vector<std::string> stack{graph.root};
  while (!stack.empty()) {
    const std::string link = stack.back();
    stack.pop_back();
    for (const XmlJoint* xmlJoint : childJoints[link]) {
      const urdf::JointConstSharedPtr joint = urdfModel->getJoint(xmlJoint->name);
      if (joint == nullptr) fail("joint " + inQuotes(xmlJoint->name) + ": not found by urdfdom");
      if (!isFinite(joint->parent_to_joint_origin_transform)) {
        fail("joint " + inQuotes(joint->name) + ": origin is not finite");
      }
      Eigen::Isometry3d pose = linkPose.at(link) * toIsometry(joint->parent_to_joint_origin_transform);
      const JointRole& role = roles[jointIndex.at(xmlJoint->name)];
      const bool moves = isMovable(*xmlJoint) && role.kind != JointRole::kLocked;
      if (isMovable(*xmlJoint)) {
        const Vector3 axis(joint->axis.x, joint->axis.y, joint->axis.z);
        if (!axis.allFinite()) fail("joint " + inQuotes(joint->name) + ": axis is not finite");
        if (axis.norm() == 0) fail("joint " + inQuotes(joint->name) + ": axis is zero");
        if (!moves) pose = pose * jointMotion(*joint, role.value);
      }
      linkPose[xmlJoint->childLink] = pose;
      if (moves) {
        const int index = specIndex.at(xmlJoint->name);
        const Vector3 axis(joint->axis.x, joint->axis.y, joint->axis.z);
        JointSpec& spec = specs[index];
        spec.jointName = joint->name;
        spec.bodyName = xmlJoint->childLink;
        spec.parent = linkBody.at(link);
        spec.type = joint->type == urdf::Joint::PRISMATIC ? JointType::kPrismatic
                                                            : JointType::kRevolute;
        // k_j^(0) = R_child(0) · axis, p_j^(0) = child origin at q = 0 (MATH.md §1).
        spec.axis = (pose.linear() * axis.normalized()).normalized();
        spec.point = pose.translation();
        spec.pose0 = pose;
        spec.limits = jointLimits(*joint, warnings);
        if (role.kind == JointRole::kFollower) {
          spec.mimic = specIndex.at(graph.joints[role.leader].name);
          spec.multiplier = role.multiplier;
          spec.offset = role.offset;
        }
        linkBody[xmlJoint->childLink] = index;
      } else {
        linkBody[xmlJoint->childLink] = linkBody.at(link);
      }
      stack.push_back(xmlJoint->childLink);
    }
  }

  // Merge every kept link into its body: J_body = Σ X J_link Xᵀ, X = pose of the link in the
  // body frame (MATH.md §4); links on the base are not dynamics.
  std::vector<Matrix4> bodyPseudoInertia(specs.size(), Matrix4::Zero());
  struct NotPhysical {
    std::string link, problem;
    int body;
    double mass;
    Vector3 moments;
  };
  std::vector<NotPhysical> notPhysical;
  for (const std::string& linkName : graph.links) {
    const urdf::LinkConstSharedPtr link = urdfModel->getLink(linkName);
    if (link == nullptr) fail("link " + inQuotes(linkName) + ": not found by urdfdom");
    const MassProperties local = linkMassProperties(*link);  // validates every link
    if (!kept.contains(linkName)) continue;
    const int body = linkBody.at(linkName);
    if (body < 0) continue;  // on the base: it never moves
    if (const std::string problem = engine::inertiaNotPhysical(local.inertia, local.mass); !problem.empty())
      notPhysical.push_back({linkName, problem, body, local.mass, engine::principalMoments(local.inertia)});
    const Matrix4 x = (specs[body].pose0.inverse() * linkPose.at(linkName)).matrix();
    bodyPseudoInertia[body] += x * engine::pseudoInertia(local) * x.transpose();
  }
  for (std::size_t i = 0; i < specs.size(); ++i) specs[i].body = engine::massProperties(bodyPseudoInertia[i]);
  // strict_inertia refuses the links that carry their body's mass, and an inertia on a body
  // without mass (a rotor alone); a frame fixed to a link with a millionth of its body's mass or
  // less (onshape-to-robot's 1e-9 kg frames) is no body of its own, and only warned, as every
  // link is without strict_inertia.
  for (const NotPhysical& n : notPhysical) {
    if (options.strictInertia && (n.mass > 1e-6 * specs[n.body].body.mass || specs[n.body].body.mass == 0))
      failOption({"strict_inertia"}, "link " + inQuotes(n.link) + ": " + n.problem + " (strict_inertia)");
    warnings.push_back({"inertia_not_physical", n.link, "link " + inQuotes(n.link) + ": " + n.problem + "; computed as given",
                        n.moments});
  }
  std::vector<engine::Frame> frames;
  for (const std::string& linkName : graph.links) {
    if (!kept.contains(linkName)) continue;
    const int body = linkBody.at(linkName);
    const Eigen::Isometry3d bodyPose = body < 0 ? Eigen::Isometry3d::Identity() : specs[body].pose0;
    frames.push_back({linkName, body, bodyPose.inverse() * linkPose.at(linkName)});
  }

  try {
    engine::Model model = engine::buildModel(specs, engine::Vector3(0, 0, -9.81), frames);
    model.warnings = std::move(warnings);
    for (std::size_t j = 0; j < graph.joints.size(); ++j)
      if (!isMovable(graph.joints[j]) || roles[j].kind == JointRole::kLocked) model.immobileJoints.push_back(graph.joints[j].name);
    return model;
  } catch (const std::invalid_argument& e) {
    throw ModelError(e.what());
  }
}

std::string robotName(const std::string& urdfText) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(urdfText.data(), urdfText.size()) != tinyxml2::XML_SUCCESS) return "";
  const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  const char* name = robot != nullptr ? robot->Attribute("name") : nullptr;
  return name != nullptr ? name : "";
}

namespace {

std::string lowercaseExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace

bool isUrdfFileName(const std::string& name) {
  const std::string ext = lowercaseExtension(name);
  return ext == ".urdf" || ext == ".xml" || ext == ".xacro";
}

std::string readUrdfFile(const std::string& path) {
  if (lowercaseExtension(path) == ".xacro") {
    fail(path + ": this is xacro, not URDF: expand it first (ros2 run xacro xacro " + path + " > robot.urdf)");
  }
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    fail(path + ": cannot read the file (missing or not a regular file)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) fail(path + ": cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) fail(path + ": cannot read the file");
  return text.str();
}

engine::Model loadUrdfFile(const std::string& path, const LoadOptions& options) {
  const std::string text = readUrdfFile(path);
  try {
    return loadUrdf(text, options);
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what(), e.option());
  }
}

}  // namespace appell::model
