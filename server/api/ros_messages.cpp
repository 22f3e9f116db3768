#include "api/ros_messages.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>

#include "api/json_fields.hpp"
#include "trajectory/validation.hpp"

namespace appell::api {
namespace {

// `budget`: the nodes still allowed. Aliases make a short text expand without bound ("billion
// laughs"); every node of the text's own is within one per byte.
json fromYaml(const YAML::Node& node, std::size_t& budget, const std::string& pointer) {
  if (budget-- == 0) invalidValue(pointer, "the YAML expands to more values than its text holds (aliases): give the messages without anchors");
  switch (node.Type()) {
    case YAML::NodeType::Sequence: {
      json out = json::array();
      for (const YAML::Node& item : node) {
        // ros2 topic echo cuts each array to 128 items (--truncate-length) and writes '...' for the rest
        if (item.IsScalar() && item.Scalar() == "...")
          invalidValue(pointer, "a list ends in '...' after " + std::to_string(out.size()) +
                                    " items: ros2 topic echo cut it short; echo the messages again with --full-length");
        out.push_back(fromYaml(item, budget, pointer));
      }
      return out;
    }
    case YAML::NodeType::Map: {
      json out = json::object();
      for (const auto& item : node) out[item.first.Scalar()] = fromYaml(item.second, budget, pointer);
      return out;
    }
    case YAML::NodeType::Scalar: {
      const std::string& text = node.Scalar();
      if (node.Tag() == "!") return text;  // quoted: a string as it is
      if (text == "true" || text == "True") return true;
      if (text == "false" || text == "False") return false;
      if (text == "~" || text == "null") return nullptr;
      // YAML's own spellings, which ros2 topic echo prints: held as numbers, which readers refuse as not finite
      if (text == ".nan" || text == ".NaN" || text == ".NAN") return std::numeric_limits<double>::quiet_NaN();
      for (const char* sign : {"", "+", "-"})
        for (const char* inf : {".inf", ".Inf", ".INF"})
          if (text == std::string(sign) + inf) return (*sign == '-' ? -1 : 1) * std::numeric_limits<double>::infinity();
      char* end = nullptr;
      const double x = std::strtod(text.c_str(), &end);
      if (!text.empty() && *end == '\0' && std::isfinite(x)) return x;
      return text;
    }
    default:
      return nullptr;
  }
}

// The value of a key that ROS 2 and ROS 1 spell differently.
const json* memberOf(const json& object, const std::string& pointer, std::initializer_list<const char*> keys) {
  for (const char* key : keys)
    if (const json* v = member(object, pointer, key)) return v;
  return nullptr;
}

// The mimic joints among a message's names whose leaders it gives too, and by how much their
// values differ from what the leaders' make them (kept per joint, the largest).
class MimicCheck {
 public:
  MimicCheck(const engine::Model& model) : mimics_(engine::mimicJoints(model)) {}
  void compare(const json& names, const Eigen::VectorXd& values, std::vector<MimicMismatch>& worst) const {
    if (mimics_.empty()) return;
    const auto indexOf = [&](const std::string& name) -> Eigen::Index {
      for (std::size_t i = 0; i < names.size(); ++i)
        if (names[i].is_string() && names[i].get_ref<const std::string&>() == name) return static_cast<Eigen::Index>(i);
      return -1;
    };
    for (const engine::MimicJoint& m : mimics_) {
      const Eigen::Index joint = indexOf(m.joint), leader = indexOf(m.leader);
      if (joint < 0 || leader < 0 || joint >= values.size() || leader >= values.size()) continue;
      const double difference = std::abs(values(joint) - (m.multiplier * values(leader) + m.offset));
      if (!(difference > kTolerance)) continue;
      auto it = std::find_if(worst.begin(), worst.end(), [&](const MimicMismatch& w) { return w.joint == m.joint; });
      if (it == worst.end()) worst.push_back({m.joint, m.leader, difference});
      else it->difference = std::max(it->difference, difference);
    }
  }

 private:
  static constexpr double kTolerance = 1e-3;  // rad or m: what a driver's rounding or a simulator's drift leaves
  std::vector<engine::MimicJoint> mimics_;
};

// A message's positions, one per name, checked where they are read: the value of a joint the
// model does not have or does not move may be NaN or null (a gripper's, a mock driver's: its
// JSON has null for NaN), and is NaN here.
Eigen::VectorXd readNamedPositions(const json& value, const std::string& pointer, const NamedJoints& where) {
  const std::size_t count = where.coordinate.size();
  if (!value.is_array()) wrongType(pointer, "an array of numbers", value);
  if (value.size() != count)
    invalidValue(pointer, "expected " + std::to_string(count) + " values (one per name), got " + std::to_string(value.size()));
  Eigen::VectorXd v(static_cast<Eigen::Index>(count));
  for (std::size_t i = 0; i < count; ++i) {
    const json& x = value[i];
    const bool unread = where.coordinate[i] < 0 && (x.is_null() || (x.is_number() && !std::isfinite(x.get<double>())));
    if (x.is_null() && !unread)  // JSON has no NaN: a recording's unset position (NaN) comes as null
      invalidValue(pointer + "/" + std::to_string(i), "null, where a joint of the model needs a number (a NaN in the recording, as "
                                                      "JSON writes it: the joint's position was not known)");
    v(static_cast<Eigen::Index>(i)) = unread ? std::numeric_limits<double>::quiet_NaN() : readNumber(x, pointer + "/" + std::to_string(i));
  }
  return v;
}

}  // namespace

json mimicMismatchWarnings(const std::vector<MimicMismatch>& mismatches, const std::string& source) {
  json out = json::array();
  for (const MimicMismatch& m : mismatches)
    out.push_back({{"kind", "mimic_values_ignored"},
                   {"joint", m.joint},
                   {"difference", m.difference},
                   {"message", source + " gives " + m.joint + " values that differ from what its mimic of " + m.leader +
                                   " makes them, by up to " + json(m.difference).dump() + ": the mimic decides"}});
  return out;
}

std::vector<json> yamlDocuments(const std::string& text, const std::string& pointer) {
  std::vector<json> out;
  try {
    std::size_t budget = text.size() + 16;
    for (const YAML::Node& document : YAML::LoadAll(text))
      if (document.IsDefined() && !document.IsNull()) out.push_back(fromYaml(document, budget, pointer));
  } catch (const YAML::Exception& e) {
    throw ApiError(400, "invalid_yaml", pointer,
                   "not YAML: " + e.msg + " (line " + std::to_string(e.mark.line + 1) + ", column " + std::to_string(e.mark.column + 1) + ")");
  }
  if (out.empty()) invalidValue(pointer, "holds no YAML document");
  return out;
}

RosTime rosTime(const json& value, const std::string& pointer) {
  if (value.is_number()) return {readNumber(value, pointer), 0};
  // ROS 2's {sec, nanosec}, ROS 1's {secs, nsecs}, Foxglove's {sec, nsec}; any other key is refused
  // (an unread nanoseconds key would move the time silently)
  const json& t = expectKeys(value, pointer, {"sec", "nanosec", "secs", "nsecs", "nsec"});
  const json* sec = memberOf(t, pointer, {"sec", "secs"});  // left out, 0: a message's default (ros2 topic pub's YAML)
  if (t.contains("sec") && t.contains("secs"))
    throw ApiError(400, "invalid_field", pointer + "/secs", "give the seconds once: \"sec\" and \"secs\" both given");
  const char* nanosecKey = nullptr;
  for (const char* key : {"nanosec", "nsecs", "nsec"})
    if (t.contains(key)) {
      if (nanosecKey != nullptr) invalidValue(pointer, std::string("give the nanoseconds once: \"") + nanosecKey + "\" and \"" + key + "\" both given");
      nanosecKey = key;
    }
  const double s = sec ? readNumber(*sec, pointer + (t.contains("sec") ? "/sec" : "/secs")) : 0;
  const double ns = nanosecKey ? readNumber(t[nanosecKey], pointer + "/" + nanosecKey) : 0;
  return {s, ns};
}

NamedJoints coordinatesOfNames(const engine::Model& model, const json& names, const std::string& pointer,
                               std::vector<std::string>* ignored) {
  if (!names.is_array()) throw ApiError(400, "invalid_field", pointer, "expected an array of joint names");
  const std::vector<std::string> coordinates = engine::coordinateNames(model);
  const std::vector<engine::MimicJoint> mimics = engine::mimicJoints(model);
  const std::size_t count = names.size();
  NamedJoints out{std::vector<int>(count, -1), std::vector<double>(count, 1.0), std::vector<double>(count, 0.0), {}, {}};
  std::vector<const engine::MimicJoint*> mimicOf(count, nullptr);
  std::vector<bool> given(model.dof, false);
  for (std::size_t i = 0; i < count; ++i) {
    const std::string at = pointer + "/" + std::to_string(i);
    const std::string& name = readString(names[i], at);
    const auto coordinate = std::find(coordinates.begin(), coordinates.end(), name);
    const auto mimic = std::find_if(mimics.begin(), mimics.end(), [&](const engine::MimicJoint& m) { return m.joint == name; });
    if (coordinate != coordinates.end() || mimic != mimics.end())  // a joint that moves, whose values would be read twice
      for (std::size_t j = 0; j < i; ++j)
        if (names[j] == names[i]) invalidValue(at, "\"" + name + "\" is named twice (also at " + pointer + "/" + std::to_string(j) + ")");
    if (coordinate != coordinates.end()) {
      out.coordinate[i] = static_cast<int>(coordinate - coordinates.begin());
      given[out.coordinate[i]] = true;
    } else if (mimic != mimics.end()) {
      mimicOf[i] = &*mimic;
    } else if (std::find(model.immobileJoints.begin(), model.immobileJoints.end(), name) != model.immobileJoints.end()) {
      addNew(out.notMoving, {name});
    } else if (ignored != nullptr) {
      addNew(*ignored, {name});
    } else {
      std::string known;
      for (const std::string& c : coordinates) known += (known.empty() ? "" : ", ") + c;
      invalidValue(at, "the model has no joint \"" + name + "\" (its joints: " + known + ")");
    }
  }
  // A mimic joint whose leader the message does not give stands for it (the first such one).
  for (std::size_t i = 0; i < count; ++i) {
    const engine::MimicJoint* m = mimicOf[i];
    if (m == nullptr || given[m->coordinate] || m->multiplier == 0) continue;
    out.coordinate[i] = m->coordinate;
    out.multiplier[i] = m->multiplier;
    out.offset[i] = m->offset;
    given[m->coordinate] = true;
    out.fromMimic.push_back(m->joint);
  }
  return out;
}

void addNew(std::vector<std::string>& to, const std::vector<std::string>& names) {
  for (const std::string& name : names)
    if (std::find(to.begin(), to.end(), name) == to.end()) to.push_back(name);
}

json namedJointWarnings(const std::vector<std::string>& fromMimic, const std::vector<std::string>& notMoving,
                        const engine::Model& model, const std::string& source) {
  json out = json::array();
  for (const engine::MimicJoint& m : engine::mimicJoints(model))
    if (std::find(fromMimic.begin(), fromMimic.end(), m.joint) != fromMimic.end())
      out.push_back({{"kind", "leader_from_mimic"},
                     {"joint", m.leader},
                     {"message", source + " gives " + m.joint + " but not " + m.leader + ", which it mimics: " + m.leader +
                                     (m.multiplier == 1 && m.offset == 0
                                          ? " is taken equal to it"
                                          : " is taken from it as (q − " + trajectory::formatNumber(m.offset) + ") / " +
                                                trajectory::formatNumber(m.multiplier))}});
  for (const std::string& joint : notMoving)
    out.push_back({{"kind", "joint_not_moving"},
                   {"joint", joint},
                   {"message", "the model does not move " + joint + " (fixed, locked, or off the chain): " + source +
                                   "'s values of it are left out"}});
  return out;
}

JointTrajectoryPoints readJointTrajectoryMessage(const json& message, const std::string& pointer, const engine::Model& model,
                                                 int maxPoints) {
  const int dof = model.dof;
  JointTrajectoryPoints out;
  out.start = Eigen::VectorXd::Zero(dof);
  std::vector<bool> startGiven(dof, false);  // the coordinates trajectory_start names
  expectObject(message, pointer);
  // A DisplayTrajectory holds RobotTrajectories, which hold the JointTrajectory.
  std::string ptr = pointer;
  const json* trajectory = &message;
  if (const json* list = member(message, pointer, "trajectory")) {
    if (!list->is_array() || list->empty())
      invalidValue(pointer + "/trajectory", "expected the DisplayTrajectory's list of RobotTrajectory messages (at least one)");
    if (const json* start = member(message, pointer, "trajectory_start")) {
      const std::string at = pointer + "/trajectory_start/joint_state";
      if (const json* state = member(expectObject(*start, pointer + "/trajectory_start"), pointer + "/trajectory_start", "joint_state")) {
        const json* names = member(*state, at, "name");
        const json* positions = member(*state, at, "position");
        if (names && positions) {
          const NamedJoints where = coordinatesOfNames(model, *names, at + "/name", &out.ignored);
          const Eigen::VectorXd values = readNamedPositions(*positions, at + "/position", where);
          for (std::size_t i = 0; i < where.coordinate.size(); ++i)
            if (where.coordinate[i] >= 0) {
              out.start(where.coordinate[i]) = where.coordinateValue(i, values(i));
              startGiven[where.coordinate[i]] = true;
            }
          addNew(out.fromMimic, where.fromMimic);
          addNew(out.notMoving, where.notMoving);
          out.hasStart = true;
        }
      }
    }
    ptr = pointer + "/trajectory/0";
    out.trajectories = static_cast<int>(list->size());
    trajectory = &(*list)[0];
  }
  if (const json* joint = member(expectObject(*trajectory, ptr), ptr, "joint_trajectory")) {
    // a RobotTrajectory: its multi-DOF part (a mobile base's, a floating joint's) is not analysed
    if (const json* multi = member(*trajectory, ptr, "multi_dof_joint_trajectory"); multi && multi->is_object())
      out.multiDofIgnored = multi->contains("points") && !(*multi)["points"].empty();
    ptr += "/joint_trajectory";
    trajectory = joint;
  }
  const json& t = expectObject(*trajectory, ptr);
  const json& names = required(t, ptr, "joint_names");
  const NamedJoints where = coordinatesOfNames(model, names, ptr + "/joint_names");
  addNew(out.fromMimic, where.fromMimic);
  addNew(out.notMoving, where.notMoving);
  const json& points = required(t, ptr, "points");
  if (points.is_array() && points.empty() && out.multiDofIgnored)
    invalidValue(ptr + "/points", "the plan moves only multi-DOF joints (multi_dof_joint_trajectory: a mobile base's, a "
                                  "floating joint's), which are not analysed: it has no point of the arm's joints");
  if (!points.is_array() || points.size() < 1 || static_cast<int>(points.size()) > maxPoints)
    invalidValue(ptr + "/points", "expected 1.." + std::to_string(maxPoints) + " trajectory points");
  const int count = static_cast<int>(points.size()), width = static_cast<int>(where.coordinate.size());
  std::vector<bool> moved(dof, false);
  for (int w : where.coordinate)
    if (w >= 0) moved[w] = true;
  const std::vector<std::string> coordinates = engine::coordinateNames(model);
  for (int c = 0; c < dof; ++c)
    if (!moved[c]) out.missing.push_back(coordinates[c]);

  const MimicCheck mimicCheck(model);
  // Per point: positions always, velocities and accelerations when it has them (empty arrays: none).
  const auto fieldOf = [&](int j, const char* key) -> const json* {
    const json* v = member(expectObject(points[j], ptr + "/points/" + std::to_string(j)), ptr + "/points/" + std::to_string(j), key);
    return v != nullptr && v->is_array() && !v->empty() ? v : nullptr;
  };
  out.times.resize(count);
  out.positions = out.start.replicate(1, count);
  out.velocities = Eigen::MatrixXd::Zero(dof, count);
  out.accelerations = Eigen::MatrixXd::Zero(dof, count);
  out.fields.resize(count);
  for (int j = 0; j < count; ++j) {
    const std::string at = ptr + "/points/" + std::to_string(j);
    const json& point = expectKeys(points[j], at, {"positions", "velocities", "accelerations", "effort", "time_from_start"});
    out.times(j) = rosTime(required(point, at, "time_from_start"), at + "/time_from_start").seconds();
    if (j > 0 && !(out.times(j) > out.times(j - 1)))
      invalidValue(at + "/time_from_start", "times must increase: " + json(out.times(j)).dump() + " s follows " +
                                                json(out.times(j - 1)).dump() + " s");
    if (j == 0 && out.times(0) < 0) invalidValue(at + "/time_from_start", "expected a time >= 0");
    const json* velocities = fieldOf(j, "velocities");
    const json* accelerations = fieldOf(j, "accelerations");
    if (accelerations != nullptr && velocities == nullptr)
      invalidValue(at + "/accelerations", "accelerations need velocities at the same point (as the controller's quintic segments do)");
    out.fields[j] = accelerations ? 3 : velocities ? 2 : 1;
    const Eigen::VectorXd q = readVector(required(point, at, "positions"), at + "/positions", width);
    mimicCheck.compare(names, q, out.mimicMismatches);
    const Eigen::VectorXd v = velocities ? readVector(*velocities, at + "/velocities", width) : Eigen::VectorXd::Zero(width);
    const Eigen::VectorXd a = accelerations ? readVector(*accelerations, at + "/accelerations", width) : Eigen::VectorXd::Zero(width);
    for (int i = 0; i < width; ++i) {
      const int c = where.coordinate[i];
      if (c < 0) continue;
      if (j == 0 && out.times(0) == 0 && startGiven[c] && std::abs(out.start(c) - where.coordinateValue(i, q(i))) > out.startDifference) {
        out.startDifference = std::abs(out.start(c) - where.coordinateValue(i, q(i)));
        out.startDifferenceJoint = coordinates[c];
      }
      out.positions(c, j) = where.coordinateValue(i, q(i));
      out.velocities(c, j) = where.coordinateRate(i, v(i));
      out.accelerations(c, j) = where.coordinateRate(i, a(i));
    }
  }
  return out;
}

// The model's joints may come from several publishers on one topic (drivers, broadcasters),
// each with its own disjoint set of them: their messages stamped alike (the same sec and
// nanosec, as one clock writes them) make one sample, and a stamp that not every set gives is
// left out (counted as skipped).
JointStateSamples readJointStates(const json& messages, const std::string& pointer, const engine::Model& model, int maxSamples) {
  if (!messages.is_array() || messages.size() < 2 || static_cast<int>(messages.size()) > maxSamples)
    invalidValue(pointer, "expected 2.." + std::to_string(maxSamples) + " JointState messages");
  const int dof = model.dof, count = static_cast<int>(messages.size());
  const std::vector<std::string> names = engine::coordinateNames(model);
  JointStateSamples out;
  struct Sample {
    RosTime stamp;
    Eigen::VectorXd positions;
    int sets = 0;  // how many sets gave it (each at most once: a set's stamps increase)
  };
  std::map<std::pair<double, double>, Sample> samples;  // by stamp (sec, nanosec)
  std::vector<std::vector<int>> sets;                   // the coordinates each publisher's messages give
  std::vector<RosTime> lastStamp;                       // per set
  const MimicCheck mimicCheck(model);
  for (int j = 0; j < count; ++j) {
    const std::string at = pointer + "/" + std::to_string(j);
    const json& m = expectObject(messages[j], at);
    const NamedJoints where = coordinatesOfNames(model, required(m, at, "name"), at + "/name", &out.ignored);
    std::vector<int> given;
    for (int w : where.coordinate)
      if (w >= 0) given.push_back(w);
    const json& position = required(m, at, "position");
    if (given.empty() || (position.is_array() && position.empty())) {
      // another publisher's joints (a gripper's) on the same topic, or no positions (an effort-only
      // message: JointState's arrays may each be empty)
      ++out.skipped;
      continue;
    }
    std::sort(given.begin(), given.end());
    const json& header = expectObject(required(m, at, "header"), at + "/header");
    const RosTime stamp = rosTime(required(header, at + "/header", "stamp"), at + "/header/stamp");
    const std::size_t set = std::find(sets.begin(), sets.end(), given) - sets.begin();
    if (set == sets.size()) {
      for (const std::vector<int>& other : sets)
        for (int c : given)
          if (std::binary_search(other.begin(), other.end(), c))
            invalidValue(at + "/name", "gives " + names[c] + " with other joints of the model than an earlier message: every "
                                       "message must give the same ones, or each publisher a set of its own");
      sets.push_back(given);
      lastStamp.push_back(stamp);
    } else if (!(stamp.since(lastStamp[set]) > 0)) {
      if (stamp.seconds() == 0 && lastStamp[set].seconds() == 0)
        invalidValue(at + "/header/stamp", "the stamp is 0, as is the one before: the publisher leaves its messages unstamped; "
                                           "give each message the time it was logged as its stamp (the page does), or send "
                                           "\"times\" and \"positions\"");
      invalidValue(at + "/header/stamp", "stamps must increase: " + json(stamp.seconds()).dump() + " s follows " +
                                             json(lastStamp[set].seconds()).dump() + " s");
    } else {
      lastStamp[set] = stamp;
    }
    const Eigen::VectorXd q = readNamedPositions(position, at + "/position", where);
    mimicCheck.compare(m["name"], q, out.mimicMismatches);
    addNew(out.fromMimic, where.fromMimic);
    addNew(out.notMoving, where.notMoving);
    const auto [slot, added] = samples.try_emplace({stamp.sec, stamp.nanosec});
    Sample& sample = slot->second;
    if (added) sample = {stamp, Eigen::VectorXd::Zero(dof), 0};
    ++sample.sets;
    for (std::size_t i = 0; i < where.coordinate.size(); ++i)
      if (where.coordinate[i] >= 0) sample.positions(where.coordinate[i]) = where.coordinateValue(i, q(i));
  }
  std::vector<const Sample*> whole;  // the stamps every set gave
  for (const auto& [key, sample] : samples) {
    if (sample.sets == static_cast<int>(sets.size())) whole.push_back(&sample);
    else out.skipped += sample.sets;
  }
  if (sets.size() > 1 && whole.size() < 2) {
    std::string list;
    for (const std::vector<int>& set : sets) {
      if (!list.empty()) list += "; ";
      for (std::size_t k = 0; k < set.size(); ++k) list += (k > 0 ? ", " : "") + names[set[k]];
    }
    invalidValue(pointer, "the model's joints come in " + std::to_string(sets.size()) + " sets of messages (" + list +
                              ") that share fewer than 2 stamps: merge them before recording (joint_state_publisher's "
                              "source_list) or stamp each set's messages alike");
  }
  if (whole.size() < 2) invalidValue(pointer, "fewer than 2 messages give joints of the model");
  // In time order (the map's is that of (sec, nanosec), which a nanosec beyond 10⁹ would not keep).
  std::stable_sort(whole.begin(), whole.end(), [](const Sample* a, const Sample* b) { return a->stamp.since(b->stamp) < 0; });
  const RosTime first = whole.front()->stamp;
  out.times.resize(static_cast<Eigen::Index>(whole.size()));
  out.positions.resize(dof, static_cast<Eigen::Index>(whole.size()));
  for (std::size_t j = 0; j < whole.size(); ++j) {
    out.times(static_cast<Eigen::Index>(j)) = whole[j]->stamp.since(first);
    out.positions.col(static_cast<Eigen::Index>(j)) = whole[j]->positions;
  }
  std::vector<bool> given(dof, false);
  for (const std::vector<int>& set : sets)
    for (int c : set) given[c] = true;
  for (int c = 0; c < dof; ++c)
    if (!given[c]) out.missing.push_back(names[c]);
  out.timeOffset = first.seconds();
  return out;
}

}  // namespace appell::api
