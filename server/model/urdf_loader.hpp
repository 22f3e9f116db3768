// URDF (urdfdom) -> engine::Model in the exponential form of MATH.md §1.
#pragma once

#include <urdf_model/model.h>
#include <urdf_world/types.h>

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "engine/model.hpp"

namespace appell::model {

// A URDF that cannot be turned into a model. The message names the joint or link at fault;
// option() names the load option at fault as a path ({"chain", "tip"}, {"locked", "elbow"}),
// empty when the description is.
class ModelError : public std::runtime_error {
 public:
  explicit ModelError(const std::string& message, std::vector<std::string> option = {})
      : std::runtime_error(message), option_(std::move(option)) {}
  const std::vector<std::string>& option() const { return option_; }

 private:
  std::vector<std::string> option_;
};

// A joint's value beyond any pose (rad or m): a locked joint's, a rendered pose's, at most.
inline constexpr double kLargestJointValue = 1e6;

// The part of a description to model, as KDL's getChain and Pinocchio's buildReducedModel take it.
struct SubChain {
  std::string root;  // link that becomes the fixed base (it keeps its pose in the URDF root's frame)
  std::string tip;   // link below root; the joints from root to tip stay movable
};

struct LoadOptions {
  // Only the links below chain->root are kept; the joints between root and tip move and every
  // other joint below root is locked. Gravity stays in the URDF root's frame.
  std::optional<SubChain> chain;
  // Joints fixed at these values (rad or m); the joints `chain` locks default to 0. A locked
  // leader holds its mimic followers at multiplier · value + offset.
  std::map<std::string, double> locked;
  // Inertias that no rigid body has (engine::inertiaNotPhysical) are errors, not warnings.
  bool strictInertia = false;
};

// Reads URDF text. Coordinates = the movable joints that mimic none, in the order in which
// they appear in the text; a <mimic> joint follows its leader (chains of mimics resolve to the
// first leader). Fixed and locked joints merge their child link into its parent body (inertias
// combined); links fixed to the root are part of the base and do not move. Inertias that no
// rigid body has are computed as given and listed in Model::warnings. Gazebo, transmission,
// ros2_control and sensor elements are ignored; xacro text is refused with what to do.
engine::Model loadUrdf(const std::string& urdfText, const LoadOptions& options = {});

// urdfdom's model of URDF text, or null if it refuses it; its messages are not printed (the
// loader reports them). For what is drawn: the dynamics come from loadUrdf.
urdf::ModelInterfaceSharedPtr parseUrdfQuietly(const std::string& urdfText);

// The <robot name="…"> of URDF text; "" when there is none.
std::string robotName(const std::string& urdfText);

// Whether a model name is a robot description's file name: .urdf, .xml or .xacro, in any case.
bool isUrdfFileName(const std::string& name);

// The text of a .urdf file; a ModelError naming it if it cannot be read or is a .xacro.
std::string readUrdfFile(const std::string& path);

// Reads a .urdf file; errors name the file as well.
engine::Model loadUrdfFile(const std::string& path, const LoadOptions& options = {});

}  // namespace appell::model
