// ROS messages as requests carry them — JSON, or YAML the way `ros2 topic echo` prints it:
// trajectory_msgs/JointTrajectory, moveit_msgs/RobotTrajectory and DisplayTrajectory (their
// joint trajectory), sensor_msgs/JointState; joints matched to a model's by name.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/model.hpp"

namespace appell::api {

// The documents of YAML text as JSON (scalars that read as numbers become numbers, true/false
// booleans, ~ and null null, the rest strings). Throws ApiError 400 naming `pointer` and the line.
std::vector<nlohmann::json> yamlDocuments(const std::string& text, const std::string& pointer);

// A builtin_interfaces Time or Duration ({"sec", "nanosec"}, {"secs", "nsecs"} as ROS 1 prints
// it, or {"sec", "nsec"} as Foxglove writes it) or a number (s), as whole seconds and the
// nanoseconds beyond them: kept apart, so that differences of stamps near 1.7e9 s keep their
// nanoseconds. Other keys are refused.
struct RosTime {
  double sec = 0, nanosec = 0;
  // The double nearest the time: the whole count of ns divided once (exact below 2^53 ns, 104
  // days; beyond, a stamp, to 1e-16 relative). A point at 1.128 s is then the double a sample
  // "at" 1.128 s is, and it takes the segment after the point, as the controller does.
  double seconds() const { return nearest(sec, nanosec); }
  double since(const RosTime& first) const { return nearest(sec - first.sec, nanosec - first.nanosec); }

 private:
  static double nearest(double s, double ns) {
    const double count = s * 1e9 + ns;
    return std::abs(count) < 0x1p53 && s == std::floor(s) && ns == std::floor(ns) ? count / 1e9 : s + ns / 1e9;
  }
};
RosTime rosTime(const nlohmann::json& value, const std::string& pointer);

// Where each name of a message goes among the model's coordinates (user order), and how its
// value gives the coordinate's: value = multiplier · u + offset (1 and 0 but for a mimic joint).
// A mimic joint gives its leader's coordinate when the message does not name the leader (a
// gripper's driver that publishes one finger); else it is left out (coordinate −1), its
// leader's value decides it. Left out too: a joint the model holds (fixed, locked, off the
// chain: `notMoving`), and with `ignored` a name the model does not have (added to it once);
// without, such a name is a 422 naming pointer/i. A name given twice is a 422.
struct NamedJoints {
  std::vector<int> coordinate;
  std::vector<double> multiplier, offset;
  std::vector<std::string> fromMimic;  // the mimic joints that give their leader's values
  std::vector<std::string> notMoving;
  double coordinateValue(std::size_t i, double value) const { return (value - offset[i]) / multiplier[i]; }
  double coordinateRate(std::size_t i, double rate) const { return rate / multiplier[i]; }  // of q^(k), k >= 1
};
NamedJoints coordinatesOfNames(const engine::Model& model, const nlohmann::json& names, const std::string& pointer,
                               std::vector<std::string>* ignored = nullptr);

// Names added to `to` that it does not hold yet.
void addNew(std::vector<std::string>& to, const std::vector<std::string>& names);

// The warnings of NamedJoints' lists: `leader_from_mimic` per mimic joint that gave its
// leader's values, `joint_not_moving` per joint left out as the model holds it.
nlohmann::json namedJointWarnings(const std::vector<std::string>& fromMimic, const std::vector<std::string>& notMoving,
                                  const engine::Model& model, const std::string& source);

// A mimic joint whose values in a message differ from what its leader's make them (the mimic
// decides: they are not read). Largest difference over the message(s), rad or m.
struct MimicMismatch {
  std::string joint, leader;
  double difference = 0;
};
nlohmann::json mimicMismatchWarnings(const std::vector<MimicMismatch>& mismatches, const std::string& source);

// A joint trajectory read from a message, in the model's coordinates.
struct JointTrajectoryPoints {
  Eigen::VectorXd times;                                // s, time_from_start, increasing
  Eigen::MatrixXd positions, velocities, accelerations;  // dof × points (zero where a point does not give them)
  std::vector<int> fields;                              // per point: 1 positions, 2 + velocities, 3 + accelerations
  Eigen::VectorXd start;                                // the held value of each coordinate (trajectory_start, else 0)
  bool hasStart = false;                                // a DisplayTrajectory's trajectory_start gave it
  std::vector<std::string> missing;                     // coordinates the message does not move (held at `start`)
  std::vector<std::string> ignored;                     // trajectory_start's joints the model does not have
  std::vector<std::string> fromMimic, notMoving;        // as NamedJoints has them, of every name read
  double startDifference = 0;                           // the largest |trajectory_start − first point at t = 0|
  std::string startDifferenceJoint;                     // and its joint
  int trajectories = 1;                                 // a DisplayTrajectory's RobotTrajectories (the first is read)
  bool multiDofIgnored = false;                         // the RobotTrajectory's multi_dof_joint_trajectory had points
  std::vector<MimicMismatch> mimicMismatches;           // mimic joints given otherwise than their leaders make them
};

// Reads `message` (at `pointer`): a JointTrajectory ({"joint_names", "points"}), a
// RobotTrajectory ({"joint_trajectory"}) or a DisplayTrajectory ({"trajectory": [RobotTrajectory,
// …], "trajectory_start": {"joint_state": {"name", "position"}}}: its first trajectory). Throws
// ApiError naming the field.
JointTrajectoryPoints readJointTrajectoryMessage(const nlohmann::json& message, const std::string& pointer,
                                                 const engine::Model& model, int maxPoints);

// JointState messages ({"header": {"stamp"}, "name", "position", …}) as samples: times from the
// header stamps, relative to the first; positions dof × messages. Names the model does not have
// are ignored (a gripper's), and messages that give none of its joints (another publisher's on
// the same topic) or no positions (effort only) are skipped; publishers of disjoint sets of its
// joints are merged where their stamps agree (the stamps not every set gives are skipped too);
// coordinates no message gives are held at 0 (`missing`).
struct JointStateSamples {
  Eigen::VectorXd times;
  Eigen::MatrixXd positions;
  double timeOffset = 0;  // the first stamp (s)
  std::vector<std::string> missing, ignored;
  std::vector<std::string> fromMimic, notMoving;  // as NamedJoints has them, of every message
  std::vector<MimicMismatch> mimicMismatches;
  int skipped = 0;
};
JointStateSamples readJointStates(const nlohmann::json& messages, const std::string& pointer, const engine::Model& model,
                                  int maxSamples);

}  // namespace appell::api
