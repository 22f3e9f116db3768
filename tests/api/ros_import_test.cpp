// Motions from users' tools: JointTrajectory / RobotTrajectory / DisplayTrajectory played as
// ros2_control's joint_trajectory_controller plays them (linear, cubic, quintic segments against
// Hermite interpolation solved here), YAML as `ros2 topic echo` prints it, JointState
// recordings, a controller's CSV with a column map and units, and the JointTrajectory export
// read back.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <functional>
#include <numbers>
#include <tuple>

#include "api/energy_request.hpp"
#include "api/errors.hpp"
#include "api/presets.hpp"
#include "support/api_checks.hpp"
#include "support/bundled_catalog.hpp"
#include "support/checks.hpp"
#include "support/robots.hpp"

namespace appell {
namespace {

using nlohmann::json;
using test::bundledCatalog;

json run(const json& request) { return api::energy(request, bundledCatalog()); }

json request(json trajectory, json outputs = nullptr) {
  json r = {{"model", "fanuc_lrmate200ic5h"}, {"orders", {2}}, {"trajectory", std::move(trajectory)}};
  if (!outputs.is_null()) r["outputs"] = std::move(outputs);
  return r;
}

json stamp(double seconds) {
  const double sec = std::floor(seconds);
  return {{"sec", static_cast<int>(sec)}, {"nanosec", static_cast<long long>(std::llround((seconds - sec) * 1e9))}};
}

// Three points of joint_2 and joint_3 (named in that order: the model's are joint_1..joint_5).
const double kTimes[] = {0.0, 0.4, 1.0};
const double kPositions[3][2] = {{0.0, 0.1}, {0.3, 0.5}, {0.2, 1.0}};
const double kVelocities[3][2] = {{0.0, 0.0}, {0.5, 1.2}, {0.0, 0.0}};
const double kAccelerations[3][2] = {{0.0, 0.0}, {-1.0, 2.0}, {0.0, 0.0}};

// fields: 1 positions, 2 + velocities, 3 + accelerations.
json message(int fields) {
  json points = json::array();
  for (int j = 0; j < 3; ++j) {
    json p = {{"positions", {kPositions[j][0], kPositions[j][1]}}, {"velocities", json::array()}, {"accelerations", json::array()},
              {"effort", json::array()}, {"time_from_start", stamp(kTimes[j])}};
    if (fields >= 2) p["velocities"] = {kVelocities[j][0], kVelocities[j][1]};
    if (fields >= 3) p["accelerations"] = {kAccelerations[j][0], kAccelerations[j][1]};
    points.push_back(p);
  }
  return {{"joint_names", {"joint_2", "joint_3"}}, {"points", points}};
}

// The Hermite polynomial of degree 2r − 1 on [t0, t1] that meets values[k] = q^(k) at both ends
// (k < r), by solving its conditions on the monomials in t − t0: derivatives 0..3 at t.
Eigen::Vector4d hermite(double t0, double t1, const std::vector<double>& start, const std::vector<double>& end, double t) {
  const int r = static_cast<int>(start.size()), n = 2 * r;
  Eigen::MatrixXd conditions = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd rhs(n);
  const double h = t1 - t0;
  for (int k = 0; k < r; ++k) {
    for (int c = k; c < n; ++c) {
      double factor = 1;
      for (int j = 0; j < k; ++j) factor *= c - j;
      conditions(k, c) = c == k ? factor : 0;                              // at t0: only the c = k term
      conditions(r + k, c) = factor * std::pow(h, c - k);                 // at t1
    }
    rhs(k) = start[k];
    rhs(r + k) = end[k];
  }
  const Eigen::VectorXd a = conditions.fullPivLu().solve(rhs);
  Eigen::Vector4d out = Eigen::Vector4d::Zero();
  for (int k = 0; k < 4; ++k)
    for (int c = k; c < n; ++c) {
      double factor = 1;
      for (int j = 0; j < k; ++j) factor *= c - j;
      out(k) += a(c) * factor * std::pow(t - t0, c - k);
    }
  return out;
}

TEST(JointTrajectoryRequest, SegmentsAreTheControllersLinearCubicAndQuinticHermitePolynomials) {
  const std::vector<double> at = {0.05, 0.2, 0.35, 0.45, 0.7, 0.95};
  const char* names[] = {"linear", "cubic", "quintic"};
  for (int fields = 1; fields <= 3; ++fields) {
    SCOPED_TRACE(names[fields - 1]);
    const json response = run(request({{"type", "joint_trajectory"}, {"message", message(fields)}, {"at", at}}, {"q", "qd", "qdd", "qddd"}));
    EXPECT_EQ(response["fit"]["segments"][names[fields - 1]], 2);
    for (std::size_t s = 0; s < at.size(); ++s) {
      const int segment = at[s] < kTimes[1] ? 0 : 1;
      for (int joint = 0; joint < 2; ++joint) {
        std::vector<double> start = {kPositions[segment][joint]}, end = {kPositions[segment + 1][joint]};
        if (fields >= 2) start.push_back(kVelocities[segment][joint]), end.push_back(kVelocities[segment + 1][joint]);
        if (fields >= 3) start.push_back(kAccelerations[segment][joint]), end.push_back(kAccelerations[segment + 1][joint]);
        const Eigen::Vector4d exact = hermite(kTimes[segment], kTimes[segment + 1], start, end, at[s]);
        const int column = joint + 1;  // joint_2, joint_3
        int k = 0;
        for (const char* key : {"q", "qd", "qdd", "qddd"}) {
          EXPECT_TRUE(test::relativelyNear(response[key][s][column].get<double>(), exact(k), 1e-10)) << key << " at " << at[s];
          ++k;
        }
      }
      EXPECT_EQ(response["q"][s][0], 0.0);  // joint_1, not in the message: held at 0
    }
    // The controller's one inside point jumps in velocity, acceleration or jerk.
    const json& jumps = response["summary"]["jumps"];
    ASSERT_EQ(jumps["count"], 1);
    EXPECT_EQ(jumps["points"][0]["time"], 0.4);
    EXPECT_EQ(jumps["points"][0]["order"], fields == 1 ? 1 : fields == 2 ? 2 : 3);
    int held = 0;
    for (const json& w : response["warnings"]) held += w["kind"] == "joint_held";
    EXPECT_EQ(held, 3);  // joint_1, joint_4, joint_5
  }
}

TEST(JointTrajectoryRequest, NamesInAnyOrderYamlAndJsonAndADisplayTrajectoryGiveOneMotion) {
  const json plain = run(request({{"type", "joint_trajectory"}, {"message", message(3)}, {"samples", 21}}));
  // The same message with its names (and every array) in the other order.
  json shuffled = message(3);
  shuffled["joint_names"] = {"joint_3", "joint_2"};
  for (json& p : shuffled["points"])
    for (const char* key : {"positions", "velocities", "accelerations"}) p[key] = {p[key][1], p[key][0]};
  EXPECT_EQ(run(request({{"type", "joint_trajectory"}, {"message", shuffled}, {"samples", 21}}))["energy"], plain["energy"]);
  // As `ros2 topic echo` prints it.
  std::string yaml = "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\njoint_names:\n- joint_2\n- joint_3\npoints:\n";
  for (int j = 0; j < 3; ++j) {
    yaml += "- positions:\n  - " + json(kPositions[j][0]).dump() + "\n  - " + json(kPositions[j][1]).dump() + "\n";
    yaml += "  velocities: [" + json(kVelocities[j][0]).dump() + ", " + json(kVelocities[j][1]).dump() + "]\n";
    yaml += "  accelerations:\n  - " + json(kAccelerations[j][0]).dump() + "\n  - " + json(kAccelerations[j][1]).dump() + "\n";
    yaml += "  effort: []\n  time_from_start:\n    sec: 0\n    nanosec: " + std::to_string(std::llround(kTimes[j] * 1e9)) + "\n";
  }
  yaml.replace(yaml.rfind("sec: 0\n    nanosec: 1000000000"), 30, "sec: 1\n    nanosec: 0");
  yaml += "---\n";
  const json fromYaml = run(request({{"type", "joint_trajectory"}, {"yaml", yaml}, {"samples", 21}}));
  EXPECT_EQ(fromYaml["q"], plain["q"]);
  EXPECT_EQ(fromYaml["energy"], plain["energy"]);
  // A MoveIt DisplayTrajectory: its first RobotTrajectory, the others held at trajectory_start.
  const json display = {{"model_id", "fanuc_lrmate200ic5h"},
                        {"trajectory", {{{"joint_trajectory", message(3)}}}},
                        {"trajectory_start", {{"joint_state", {{"name", {"joint_5", "joint_1", "joint_4"}}, {"position", {0.5, -0.2, 0.3}}}}}}};
  const json moveit = run(request({{"type", "joint_trajectory"}, {"message", display}, {"samples", 21}}));
  for (int s = 0; s < 21; ++s) {
    EXPECT_EQ(moveit["q"][s][0], -0.2);
    EXPECT_EQ(moveit["q"][s][3], 0.3);
    EXPECT_EQ(moveit["q"][s][4], 0.5);
    EXPECT_EQ(moveit["q"][s][1], plain["q"][s][1]);
    EXPECT_EQ(moveit["q"][s][2], plain["q"][s][2]);
  }
}

TEST(JointTrajectoryRequest, AFirstPointAfterZeroIsReachedFromTheStartAtRest) {
  json m = message(2);
  for (int j = 0; j < 3; ++j) m["points"][j]["time_from_start"] = stamp(kTimes[j] + 0.5);
  const json response = run(request({{"type", "joint_trajectory"}, {"message", m}, {"at", {0, 0.25, 0.5}}}, {"q", "qd"}));
  for (int s = 0; s < 3; ++s) EXPECT_EQ(response["q"][s][2], 0.1);  // held at the first point until it is due
  EXPECT_EQ(response["summary"]["jumps"]["count"], 2);
}

// As the controller decides: each segment by what both of its points give.
TEST(JointTrajectoryRequest, EachSegmentTakesTheDegreeItsTwoPointsAllow) {
  json m = message(3);
  m["points"][2]["accelerations"] = json::array();  // the second segment: cubic
  const std::vector<double> at = {0.2, 0.7};
  const json response = run(request({{"type", "joint_trajectory"}, {"message", m}, {"at", at}}, {"q", "qd", "qdd", "qddd"}));
  EXPECT_EQ(response["fit"]["segments"], json({{"linear", 0}, {"cubic", 1}, {"quintic", 1}}));
  const Eigen::Vector4d first = hermite(kTimes[0], kTimes[1], {kPositions[0][1], kVelocities[0][1], kAccelerations[0][1]},
                                        {kPositions[1][1], kVelocities[1][1], kAccelerations[1][1]}, at[0]);
  const Eigen::Vector4d second = hermite(kTimes[1], kTimes[2], {kPositions[1][1], kVelocities[1][1]}, {kPositions[2][1], kVelocities[2][1]}, at[1]);
  int k = 0;
  for (const char* key : {"q", "qd", "qdd", "qddd"}) {
    EXPECT_TRUE(test::relativelyNear(response[key][0][2].get<double>(), first(k), 1e-10)) << key;
    EXPECT_TRUE(test::relativelyNear(response[key][1][2].get<double>(), second(k), 1e-10)) << key;
    ++k;
  }
  EXPECT_EQ(response["summary"]["jumps"]["points"][0]["order"], 2);  // the acceleration jumps where quintic meets cubic
}

TEST(JointStateRequest, AGrippersJointsAndMessagesAreLeftOutWithAWarning) {
  json messages = json::array();
  for (int i = 0; i < 40; ++i) {
    const double t = 0.01 * i;
    messages.push_back({{"header", {{"stamp", stamp(100 + t)}}}, {"name", {"joint_1", "finger_joint"}}, {"position", {t, 0.02}}});
    messages.push_back({{"header", {{"stamp", stamp(100 + t + 0.005)}}}, {"name", {"finger_joint"}}, {"position", {0.02}}});
  }
  const json response = run(request({{"type", "samples"}, {"joint_states", messages}, {"at", {0.1, 0.2}}}, {"q"}));
  EXPECT_NEAR(response["q"][0][0].get<double>(), 0.1, 1e-9);
  EXPECT_EQ(response["fit"]["messages_skipped"], 40);
  int ignored = 0;
  for (const json& w : response["warnings"]) ignored += w["kind"] == "joint_ignored" && w["joint"] == "finger_joint";
  EXPECT_EQ(ignored, 1);
}

// Two publishers of the model's joints on one topic (an arm driver, a wrist driver): their
// messages stamped alike are one sample, the same as one message with every joint; a stamp
// only one of them gives is left out, and sets that share no stamps or overlap are refused.
TEST(JointStateRequest, JointsFromTwoPublishersStampedAlikeAreOneSample) {
  json together = json::array(), split = json::array();
  for (int i = 0; i < 60; ++i) {
    const double t = 0.01 * i, a = std::sin(t), b = 0.2 * t, c = 0.3 * t * t;
    together.push_back({{"header", {{"stamp", stamp(1700000000.0 + t)}}}, {"name", {"joint_3", "joint_1", "joint_5"}}, {"position", {a, b, c}}});
    split.push_back({{"header", {{"stamp", stamp(1700000000.0 + t)}}}, {"name", {"joint_3", "joint_1"}}, {"position", {a, b}}});
    split.push_back({{"header", {{"stamp", stamp(1700000000.0 + t)}}}, {"name", {"joint_5"}}, {"position", {c}}});
  }
  // alone, so left out: one before the first stamp both give (which is then the time offset), one after
  const json early = {{"header", {{"stamp", stamp(1699999999.5)}}}, {"name", {"joint_5"}}, {"position", {0.0}}};
  split.insert(split.begin(), early);
  split.push_back({{"header", {{"stamp", stamp(1700000000.7)}}}, {"name", {"joint_5"}}, {"position", {0.0}}});
  const auto trajectoryOf = [](const json& messages) {
    return request({{"type", "samples"}, {"joint_states", messages}, {"at", {0.1, 0.3, 0.5}}}, {"q", "qd"});
  };
  const json one = run(trajectoryOf(together)), two = run(trajectoryOf(split));
  EXPECT_EQ(two["q"], one["q"]);
  EXPECT_EQ(two["qd"], one["qd"]);
  EXPECT_EQ(two["fit"]["time_offset"], one["fit"]["time_offset"]);
  EXPECT_EQ(two["fit"]["messages_skipped"], 2);
  EXPECT_EQ(two["fit"]["time_offset"], 1700000000.0);
  EXPECT_NEAR(two["q"][1][0].get<double>(), 0.2 * 0.3, 1e-6);

  json unshared = split;
  for (json& m : unshared)
    if (m["name"] == json({"joint_5"})) m["header"]["stamp"]["nanosec"] = m["header"]["stamp"]["nanosec"].get<long long>() + 1000;
  try {
    run(trajectoryOf(unshared));
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, "/trajectory/joint_states");
    EXPECT_NE(std::string(e.what()).find("2 sets of messages (joint_5; joint_1, joint_3) that share fewer than 2 stamps"),
              std::string::npos) << e.what();
  }
  json overlapping = split;
  overlapping[2]["name"] = {"joint_1"};  // the first message of the second set
  EXPECT_TRUE(test::refusedAt([&] { run(trajectoryOf(overlapping)); }, "/trajectory/joint_states/2/name"));
  json backwards = split;  // stamps go back within one of the two sets
  backwards[4]["header"]["stamp"] = backwards[2]["header"]["stamp"];
  EXPECT_TRUE(test::refusedAt([&] { run(trajectoryOf(backwards)); }, "/trajectory/joint_states/4/header/stamp"));
}

TEST(CsvRequest, QuotedHeadersAByteOrderMarkAndEmptyCellsOfUnusedColumns) {
  // libfranka's logToCSV leaves an empty column between groups; spreadsheets quote headers and add a BOM.
  std::string csv = "\xEF\xBB\xBF\"time\",\"joint_3\",,\"joint_1\"\n";
  for (int i = 0; i < 30; ++i) csv += json(0.01 * i).dump() + "," + json(0.5 * i * 0.01).dump() + ",," + json(0.1).dump() + "\n";
  const json response = run(request({{"type", "samples"}, {"csv", csv}, {"smoothing", 1.0}, {"at", {0.1, 0.2}}}, {"q"}));
  EXPECT_NEAR(response["q"][0][2].get<double>(), 0.05, 1e-9);
  EXPECT_NEAR(response["q"][1][0].get<double>(), 0.1, 1e-9);
  EXPECT_EQ(response["fit"]["samples"], 30);  // the BOM did not make the first line a header
}

TEST(YamlRequest, AnAliasBombIsRefusedAtOnce) {
  std::string yaml = "a: &a [x, x, x, x, x, x, x, x, x, x]\n";
  std::string previous = "a";
  for (const char* name : {"b", "c", "d", "e", "f", "g", "h", "i"}) {
    yaml += std::string(name) + ": &" + name + " [";
    for (int i = 0; i < 10; ++i) yaml += (i ? ", *" : "*") + previous;
    yaml += "]\n";
    previous = name;
  }
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "joint_trajectory"}, {"yaml", yaml}})); }, "/trajectory/yaml"));
}

// Sampling over a span near the largest double does not overflow into an internal error.
TEST(JointTrajectoryRequest, ASpanNearTheLargestDoubleIsNoInternalError) {
  const json far = {{"joint_names", {"joint_1"}},
                    {"points", {{{"positions", {0}}, {"time_from_start", 0}}, {{"positions", {1}}, {"time_from_start", 1e308}}}}};
  EXPECT_EQ(run(request({{"type", "joint_trajectory"}, {"message", far}, {"samples", 3}}))["time"][2], 1e308);
  EXPECT_TRUE(test::refusedAt([&] {
    run(request({{"type", "waypoints"}, {"times", {0, 1e308}}, {"positions", {{0, 0, 0, 0, 0}, {1, 0, 0, 0, 0}}}}));
  }, "/trajectory"));
}

TEST(JointTrajectoryRequest, TheExportNeedsIncreasingTimes) {
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "joint_trajectory"}, {"message", message(2)}, {"at", {0.5, 0.5, 0.9}}}, {"q", "joint_trajectory"})); },
                              "/outputs"));
  // times going back are refused for any output (the summary's integrals run in time order)
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "joint_trajectory"}, {"message", message(2)}, {"at", {0.5, 0.2, 0.9}}}, {"q"})); },
                              "/trajectory/at/1"));
}

struct BadMessage {
  const char* name;
  json trajectory;
  const char* field;
};

class JointTrajectoryErrors : public ::testing::TestWithParam<BadMessage> {};

TEST_P(JointTrajectoryErrors, NameTheField) {
  EXPECT_TRUE(test::refusedAt([&] { run(request(GetParam().trajectory)); }, GetParam().field));
}

json withPoint(int j, const char* key, json value, int fields = 2) {
  json m = message(fields);
  m["points"][j][key] = std::move(value);
  return m;
}

INSTANTIATE_TEST_SUITE_P(
    Requests, JointTrajectoryErrors,
    ::testing::Values(
        BadMessage{"UnknownJoint", {{"type", "joint_trajectory"}, {"message", {{"joint_names", {"joint_2", "gripper"}}, {"points", message(1)["points"]}}}},
                   "/trajectory/message/joint_names/1"},
        BadMessage{"JointTwice", {{"type", "joint_trajectory"}, {"message", {{"joint_names", {"joint_2", "joint_2"}}, {"points", message(1)["points"]}}}},
                   "/trajectory/message/joint_names/1"},
        BadMessage{"TimesBackwards", {{"type", "joint_trajectory"}, {"message", withPoint(2, "time_from_start", stamp(0.2))}},
                   "/trajectory/message/points/2/time_from_start"},
        BadMessage{"ShortPositions", {{"type", "joint_trajectory"}, {"message", withPoint(1, "positions", {0.1})}},
                   "/trajectory/message/points/1/positions"},
        BadMessage{"BothMessageAndYaml", {{"type", "joint_trajectory"}, {"message", message(1)}, {"yaml", "a: 1"}}, "/trajectory"},
        BadMessage{"NotYaml", {{"type", "joint_trajectory"}, {"yaml", "joint_names: [a, b\npoints: {"}}, "/trajectory/yaml"},
        BadMessage{"UnknownInterpolation", {{"type", "joint_trajectory"}, {"message", message(1)}, {"interpolation", "nearest"}},
                   "/trajectory/interpolation"},
        BadMessage{"AccelerationsWithoutVelocities", {{"type", "joint_trajectory"}, {"message", withPoint(1, "velocities", json::array(), 3)}},
                   "/trajectory/message/points/1/accelerations"},
        BadMessage{"EmptyDisplayTrajectory", {{"type", "joint_trajectory"}, {"message", {{"trajectory", json::array()}}}},
                   "/trajectory/message/trajectory"},
        // a key the reader does not know would be left out silently: "velocity" would make the segment linear
        BadMessage{"MisspeltVelocities", {{"type", "joint_trajectory"}, {"message", withPoint(1, "velocity", {0.5, 1.2}, 1)}},
                   "/trajectory/message/points/1/velocity"},
        BadMessage{"UnknownTimeKey", {{"type", "joint_trajectory"}, {"message", withPoint(1, "time_from_start", {{"sec", 0}, {"nanosecs", 4e8}})}},
                   "/trajectory/message/points/1/time_from_start/nanosecs"},
        BadMessage{"NanosecondsTwice", {{"type", "joint_trajectory"}, {"message", withPoint(1, "time_from_start", {{"sec", 0}, {"nsec", 4e8}, {"nanosec", 4e8}})}},
                   "/trajectory/message/points/1/time_from_start"}),
    [](const ::testing::TestParamInfo<BadMessage>& info) { return info.param.name; });

TEST(JointTrajectoryRequest, TheExportReadBackReproducesTheSamples) {
  const json seed = run({{"preset", "negrean2015_gentlest"}, {"outputs", {"q", "qd", "qdd", "joint_trajectory"}}});
  const json& exported = seed["joint_trajectory"];
  ASSERT_EQ(exported["points"].size(), seed["time"].size());
  EXPECT_EQ(exported["joint_names"], json({"joint_1", "joint_2", "joint_3", "joint_4", "joint_5"}));
  EXPECT_FALSE(seed.contains("joint_trajectory_series"));
  json back = api::expandPreset({{"preset", "negrean2015"}});
  back["trajectory"] = {{"type", "joint_trajectory"}, {"message", exported}, {"at", seed["time"]}};
  back["outputs"] = {"q", "qd", "qdd"};
  const json replayed = run(back);
  EXPECT_EQ(replayed["fit"]["segments"]["quintic"], seed["time"].size() - 1);
  for (std::size_t s = 0; s < seed["time"].size(); ++s)
    for (int c = 0; c < 5; ++c)
      for (const char* key : {"q", "qd", "qdd"})
        EXPECT_TRUE(test::relativelyNear(replayed[key][s][c].get<double>(), seed[key][s][c].get<double>(), 1e-9)) << key << " " << s;
}

TEST(JointStateRequest, ARecordingIsFittedFromItsStampsAndReportsTheirJitter) {
  json messages = json::array();
  std::vector<double> times;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.01 * i + (i % 3 == 1 ? 2e-4 : 0);  // 100 Hz with a jittery recorder
    times.push_back(t);
    messages.push_back({{"header", {{"stamp", stamp(1700000000.0 + t)}, {"frame_id", ""}}},
                        {"name", {"joint_3", "joint_1"}},
                        {"position", {std::sin(t), 0.1 * t}},
                        {"velocity", json::array()},
                        {"effort", json::array()}});
  }
  const json response = run(request({{"type", "samples"}, {"joint_states", messages}, {"at", {0.5, 1.0, 1.5}}}, {"q", "qd"}));
  for (int s = 0; s < 3; ++s) {
    const double t = 0.5 * (s + 1);
    EXPECT_NEAR(response["q"][s][2].get<double>(), std::sin(t), 1e-5);
    EXPECT_NEAR(response["qd"][s][2].get<double>(), std::cos(t), 1e-3);
    EXPECT_NEAR(response["q"][s][0].get<double>(), 0.1 * t, 1e-6);
  }
  const json& stamps = response["fit"]["stamps"];
  EXPECT_NEAR(stamps["mean_interval"].get<double>(), (times.back() - times.front()) / 199, 1e-9);
  EXPECT_NEAR(stamps["max_interval"].get<double>() - stamps["min_interval"].get<double>(), 4e-4, 1e-6);
  EXPECT_GT(stamps["interval_spread"].get<double>(), 5e-5);
  EXPECT_NEAR(response["fit"]["time_offset"].get<double>(), 1700000000.0, 1e-6);
  int held = 0;
  for (const json& w : response["warnings"]) held += w["kind"] == "joint_held";
  EXPECT_EQ(held, 3);
  // The same messages as YAML documents.
  std::string yaml;
  for (const json& m : messages)
    yaml += "header:\n  stamp:\n    sec: " + m["header"]["stamp"]["sec"].dump() + "\n    nanosec: " + m["header"]["stamp"]["nanosec"].dump() +
            "\n  frame_id: ''\nname:\n- joint_3\n- joint_1\nposition:\n- " + m["position"][0].dump() + "\n- " + m["position"][1].dump() +
            "\nvelocity: []\neffort: []\n---\n";
  EXPECT_EQ(run(request({{"type", "samples"}, {"yaml", yaml}, {"at", {0.5, 1.0, 1.5}}}, {"q", "qd"}))["q"], response["q"]);
}

TEST(CsvRequest, AControllersLogWithAColumnMapInMillisecondsAndDegrees) {
  // UR RTDE's record.py writes space-separated columns: timestamp, actual_q_0…, target_q_0….
  std::string csv = "timestamp actual_q_0 actual_q_1 actual_q_2 target_q_0 target_q_1 target_q_2\n";
  json times = json::array(), positions = json::array();
  for (int i = 0; i < 60; ++i) {
    const double t = 0.008 * i, a = 30 * std::sin(2 * t), b = 10 * t;
    csv += std::to_string(5000 + 8 * i) + " " + json(a).dump() + " 0 " + json(b).dump() + " 0 0 0\n";
    times.push_back(t);
    positions.push_back({a * std::numbers::pi / 180, 0, b * std::numbers::pi / 180, 0, 0});
  }
  const json mapped = run(request({{"type", "samples"},
                                   {"csv", csv},
                                   {"columns", {{"time", "timestamp"}, {"joints", {{"joint_1", "actual_q_0"}, {"joint_3", "actual_q_2"}}}}},
                                   {"units", {{"time", "ms"}, {"angle", "deg"}}},
                                   {"smoothing", 1.0},
                                   {"samples", 11}}));
  const json direct = run(request({{"type", "samples"}, {"times", times}, {"positions", positions}, {"smoothing", 1.0}, {"samples", 11}}));
  EXPECT_NEAR(mapped["fit"]["time_offset"].get<double>(), 5.0, 1e-12);
  for (int s = 0; s < 11; ++s)
    for (int c = 0; c < 5; ++c) EXPECT_TRUE(test::relativelyNear(mapped["q"][s][c].get<double>(), direct["q"][s][c].get<double>(), 1e-9));
  // Without a map, columns named like the model's joints are matched by name (comma-separated).
  std::string named = "time,joint_3,joint_1\n";
  for (int i = 0; i < 60; ++i) named += json(0.008 * i).dump() + "," + positions[i][2].dump() + "," + positions[i][0].dump() + "\n";
  const json byName = run(request({{"type", "samples"}, {"csv", named}, {"smoothing", 1.0}, {"samples", 11}}));
  for (int s = 0; s < 11; ++s) EXPECT_TRUE(test::relativelyNear(byName["q"][s][2].get<double>(), direct["q"][s][2].get<double>(), 1e-9));
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "samples"}, {"csv", csv}, {"columns", {{"joints", {{"joint_1", "q0"}}}}}})); },
                              "/trajectory/columns/joints/joint_1"));
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "samples"}, {"csv", csv}, {"columns", {{"joints", {{"joint_1", "actual_q_0"}}}}}, {"units", {{"angle", "grad"}}}})); },
                              "/trajectory/units/angle"));
}

// Foxglove writes times as {sec, nsec}, ROS 1 as {secs, nsecs}: the same times as ROS 2's {sec, nanosec}.
TEST(JointTrajectoryRequest, TimesAsFoxgloveAndRos1WriteThemAreRos2s) {
  const json ros2 = run(request({{"type", "joint_trajectory"}, {"message", message(2)}, {"samples", 21}}, {"q", "qd"}));
  for (const auto& [sec, nanosec] : {std::pair{"sec", "nsec"}, {"secs", "nsecs"}}) {
    json m = message(2);
    for (json& point : m["points"]) {
      const json t = point["time_from_start"];
      point["time_from_start"] = {{sec, t["sec"]}, {nanosec, t["nanosec"]}};
    }
    const json other = run(request({{"type", "joint_trajectory"}, {"message", m}, {"samples", 21}}, {"q", "qd"}));
    EXPECT_EQ(other["q"], ros2["q"]) << sec << ", " << nanosec;
    EXPECT_EQ(other["qd"], ros2["qd"]) << sec << ", " << nanosec;
  }
}

const json* warningOf(const json& response, const std::string& kind) {
  for (const json& w : response["warnings"])
    if (w["kind"] == kind) return &w;
  return nullptr;
}

// A single point is a goal ("go there in 2 s"): the controller starts from the robot's state,
// which a JointTrajectory does not carry; the response says where the motion starts.
TEST(JointTrajectoryRequest, AGoalWithoutAStartStateSaysWhereTheMotionStarts) {
  const json goal = {{"joint_names", {"joint_1"}}, {"points", {{{"positions", {0.5}}, {"time_from_start", stamp(2)}}}}};
  const json alone = run(request({{"type", "joint_trajectory"}, {"message", goal}, {"at", {0, 1, 2}}}, {"q"}));
  ASSERT_NE(warningOf(alone, "start_assumed"), nullptr);
  EXPECT_NE((*warningOf(alone, "start_assumed"))["message"].get<std::string>().find("trajectory_start"), std::string::npos);
  EXPECT_EQ(alone["q"][1][0], 0.5);  // at rest at the goal throughout
  const json display = {{"trajectory", {{{"joint_trajectory", goal}}}},
                        {"trajectory_start", {{"joint_state", {{"name", {"joint_1"}}, {"position", {0.1}}}}}}};
  const json started = run(request({{"type", "joint_trajectory"}, {"message", display}, {"at", {0, 1, 2}}}, {"q"}));
  EXPECT_EQ(warningOf(started, "start_assumed"), nullptr);
  EXPECT_EQ(started["q"][0][0], 0.1);
  EXPECT_EQ(started["q"][2][0], 0.5);
  EXPECT_EQ(warningOf(run(request({{"type", "joint_trajectory"}, {"message", message(1)}}, {"q"})), "start_assumed"), nullptr);
}

// What the analysis leaves out of a message is said: the spline interpolation passes by the
// points' velocities, and a RobotTrajectory's multi-DOF part is not the model's.
TEST(JointTrajectoryRequest, WhatTheAnalysisLeavesOutIsAWarning) {
  const auto spline = [](int fields) {
    return run(request({{"type", "joint_trajectory"}, {"message", message(fields)}, {"interpolation", "spline"}}, {"q"}));
  };
  EXPECT_NE(warningOf(spline(2), "derivatives_ignored"), nullptr);
  EXPECT_EQ(warningOf(spline(1), "derivatives_ignored"), nullptr);
  EXPECT_EQ(warningOf(run(request({{"type", "joint_trajectory"}, {"message", message(2)}}, {"q"})), "derivatives_ignored"), nullptr);
  const auto robot = [](json multi) {
    return run(request({{"type", "joint_trajectory"}, {"message", {{"joint_trajectory", message(1)}, {"multi_dof_joint_trajectory", multi}}}}, {"q"}));
  };
  const json base = {{"joint_names", {"base"}}, {"points", {{{"transforms", json::array()}, {"time_from_start", stamp(0)}}}}};
  EXPECT_NE(warningOf(robot(base), "multi_dof_ignored"), nullptr);
  EXPECT_EQ(warningOf(robot({{"joint_names", json::array()}, {"points", json::array()}}), "multi_dof_ignored"), nullptr);
  EXPECT_EQ(warningOf(robot({{"joint_names", {"base"}}, {"points", json::array()}}), "multi_dof_ignored"), nullptr);  // no motion
  // a mobile base's plan alone: said so, not "expected 1..N points"
  const json baseOnly = {{"joint_trajectory", {{"joint_names", json::array()}, {"points", json::array()}}}, {"multi_dof_joint_trajectory", base}};
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "joint_trajectory"}, {"message", baseOnly}})); },
                              "/trajectory/message/joint_trajectory/points", "moves only multi-DOF joints"));
}

// A sample at a point's time meets the segment after it, as the controller's [t0, t1) does; the
// point's time is the double nearest its nanoseconds (150,000,000 ns × 1e-9 rounds above 0.15).
TEST(JointTrajectoryRequest, ASampleAtAPointsTimeTakesTheSegmentAfterIt) {
  json points = json::array();
  for (const auto& [ns, q] : {std::pair{0, 0.0}, {150'000'000, 0.15}, {400'000'000, 0.15}, {600'000'000, 0.0}})
    points.push_back({{"positions", {q}}, {"time_from_start", {{"sec", 0}, {"nanosec", ns}}}});
  const json response =
      run(request({{"type", "joint_trajectory"}, {"message", {{"joint_names", {"joint_1"}}, {"points", points}}}, {"at", {0.15, 0.4}}}, {"q", "qd"}));
  EXPECT_EQ(response["time"][0], 0.15);
  EXPECT_EQ(response["q"][0][0], 0.15);
  EXPECT_EQ(response["qd"][0][0], 0.0);  // the flat segment after 0.15 s, not the rise before it (1 rad/s)
  EXPECT_NEAR(response["qd"][1][0].get<double>(), -0.75, 1e-12);
  // past a second too: 1 s + 128,000,000 ns is the double nearest 1.128 (1 + 0.128 rounds below it)
  json later = json::array();
  for (const auto& [sec, ns, q] : {std::tuple{0, 0, 0.0}, {1, 128'000'000, 0.5}, {3, 0, 0.5}})
    later.push_back({{"positions", {q}}, {"time_from_start", {{"sec", sec}, {"nanosec", ns}}}});
  const json after = run(request({{"type", "joint_trajectory"}, {"message", {{"joint_names", {"joint_1"}}, {"points", later}}}, {"at", {1.128}}}, {"qd"}));
  EXPECT_EQ(after["qd"][0][0], 0.0);
}

// sensor_msgs/JointState: "all arrays … should have the same size, or be empty". A message of
// efforts alone is skipped; stamps left at zero are refused with what to do.
TEST(JointStateRequest, MessagesWithoutPositionsAreSkippedAndUnsetStampsAreNamed) {
  json messages = json::array(), unstamped = json::array();
  for (int i = 0; i < 20; ++i) {
    const double t = 0.01 * i;
    messages.push_back({{"header", {{"stamp", stamp(50 + t)}}}, {"name", {"joint_1"}}, {"position", {t}}});
    messages.push_back({{"header", {{"stamp", stamp(50 + t + 0.002)}}}, {"name", {"joint_1"}}, {"position", json::array()}, {"effort", {3.0}}});
    unstamped.push_back({{"header", {{"stamp", {{"sec", 0}, {"nanosec", 0}}}}}, {"name", {"joint_1"}}, {"position", {t}}});
  }
  const json response = run(request({{"type", "samples"}, {"joint_states", messages}, {"at", {0.1}}}, {"q"}));
  EXPECT_EQ(response["fit"]["messages_skipped"], 20);
  EXPECT_NEAR(response["q"][0][0].get<double>(), 0.1, 1e-9);
  try {
    run(request({{"type", "samples"}, {"joint_states", unstamped}}));
    ADD_FAILURE() << "unstamped messages accepted";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, "/trajectory/joint_states/1/header/stamp");
    EXPECT_NE(std::string(e.what()).find("unstamped"), std::string::npos) << e.what();
  }
}

// `rostopic echo -p /joint_states` writes %time in nanoseconds since the epoch and the
// messages' strings verbatim (frame_id, the joints' names): the text columns unused, the time's
// unit from its name, and the stamps' 19 digits kept (1 kHz: as doubles they would jitter by 256 ns).
TEST(CsvRequest, RostopicsCsvWithTextColumnsAndNanosecondStampsSinceTheEpoch) {
  std::string csv = "%time,field.header.seq,field.header.stamp,field.header.frame_id,field.name0,field.name1,field.position0,field.position1\n";
  json times = json::array(), positions = json::array();
  const long long start = 1'700'000'000'123'456'789LL;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.001 * i, a = 0.3 * std::sin(3 * t), b = 0.2 * t * t;
    const std::string ns = std::to_string(start + 1'000'000LL * i);
    csv += ns + "," + std::to_string(i) + "," + ns + ",,joint_1,joint_2," + json(a).dump() + "," + json(b).dump() + "\n";
    times.push_back(t);
    positions.push_back({a, b, 0, 0, 0});
  }
  const json columns = {{"time", "%time"}, {"joints", {{"joint_1", "field.position0"}, {"joint_2", "field.position1"}}}};
  const json logged = run(request({{"type", "samples"}, {"csv", csv}, {"columns", columns}, {"samples", 11}}, {"q", "qddd"}));
  const json direct = run(request({{"type", "samples"}, {"times", times}, {"positions", positions}, {"samples", 11}}, {"q", "qddd"}));
  EXPECT_NEAR(logged["fit"]["time_offset"].get<double>(), 1'700'000'000.123456789, 1e-6);
  EXPECT_EQ(logged["time"], direct["time"]);
  for (int s = 0; s < 11; ++s)
    for (int c = 0; c < 2; ++c) {
      EXPECT_TRUE(test::relativelyNear(logged["q"][s][c].get<double>(), direct["q"][s][c].get<double>(), 1e-12)) << s << " " << c;
      EXPECT_TRUE(test::relativelyNear(logged["qddd"][s][c].get<double>(), direct["qddd"][s][c].get<double>(), 1e-7)) << s << " " << c;
    }
  // a column of text that is used is refused, naming it and its text
  json byName = columns;
  byName["joints"]["joint_1"] = "field.name0";
  try {
    run(request({{"type", "samples"}, {"csv", csv}, {"columns", byName}}));
    ADD_FAILURE() << "a column of names read as positions";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, "/trajectory/csv");
    EXPECT_NE(std::string(e.what()).find("column \"field.name0\" holds \"joint_1\""), std::string::npos) << e.what();
  }
  // the header stamps, rostopic's nanoseconds too; epoch nanoseconds under a name that states no unit: refused, not read as 1.7e18 s
  json stamped = columns;
  stamped["time"] = "field.header.stamp";
  EXPECT_EQ(run(request({{"type", "samples"}, {"csv", csv}, {"columns", stamped}, {"samples", 11}}, {"q"}))["time"], direct["time"]);
  std::string countOnly = csv;
  countOnly.replace(countOnly.find("field.header.stamp"), std::string("field.header.stamp").size(), "stamp_count");
  stamped["time"] = "stamp_count";
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "samples"}, {"csv", countOnly}, {"columns", stamped}})); }, "/trajectory/units"));
  const json given = run(request({{"type", "samples"}, {"csv", countOnly}, {"columns", stamped}, {"units", {{"time", "ns"}}}, {"samples", 11}}, {"q"}));
  EXPECT_EQ(given["time"], direct["time"]);
  // a unit in the column's name; rows a second or more apart without one: a warning
  std::string milliseconds = "t_ms,joint_1\n", seconds = "time,joint_1\n";
  for (int i = 0; i < 20; ++i) {
    milliseconds += std::to_string(10 * i) + "," + json(0.01 * i).dump() + "\n";
    seconds += std::to_string(10 * i) + "," + json(0.01 * i).dump() + "\n";
  }
  const json ms = run(request({{"type", "samples"}, {"csv", milliseconds}, {"columns", {{"time", "t_ms"}, {"joints", {{"joint_1", "joint_1"}}}}}}, {"q"}));
  EXPECT_NEAR(ms["time"].back().get<double>(), 0.19, 1e-12);
  EXPECT_EQ(warningOf(ms, "time_unit_assumed"), nullptr);
  const json s10 = run(request({{"type", "samples"}, {"csv", seconds}}, {"q"}));
  EXPECT_NEAR(s10["time"].back().get<double>(), 190, 1e-9);
  EXPECT_NE(warningOf(s10, "time_unit_assumed"), nullptr);
  // a few waypoints a second apart are no logger's rows: no warning
  std::string few = "time,joint_1\n";
  for (int i = 0; i < 10; ++i) few += std::to_string(i) + "," + json(0.1 * i * (9 - i)).dump() + "\n";
  const json waypoints = run(request({{"type", "samples"}, {"csv", few}, {"smoothing", 1.0}}, {"q"}));
  EXPECT_EQ(warningOf(waypoints, "time_unit_assumed"), nullptr);
  // but 10 rows 20 "s" apart are a short log in ms: warned of however few
  std::string short20 = "time,joint_1\n";
  for (int i = 0; i < 10; ++i) short20 += std::to_string(20 * i) + "," + json(0.1 * i * (9 - i)).dump() + "\n";
  EXPECT_NE(warningOf(run(request({{"type", "samples"}, {"csv", short20}, {"smoothing", 1.0}}, {"q"})), "time_unit_assumed"), nullptr);
  // a header that names no joint: read in the model's order, and said so
  std::string unnamed = "t,q1,q2,q3,q4,q5\n";
  for (int i = 0; i < 10; ++i) unnamed += json(0.1 * i).dump() + "," + json(0.01 * i).dump() + ",0,0,0,0\n";
  const json byPosition = run(request({{"type", "samples"}, {"csv", unnamed}, {"smoothing", 1.0}}, {"q"}));
  ASSERT_NE(warningOf(byPosition, "columns_by_position"), nullptr);
  EXPECT_NE((*warningOf(byPosition, "columns_by_position"))["message"].get<std::string>().find("t as the time, q1 as joint_1, q2 as joint_2"),
            std::string::npos);
  EXPECT_EQ(warningOf(s10, "columns_by_position"), nullptr);
  // a header alone, or one row, is a 422 (a header alone crashed the reader once)
  for (const std::string csv : {"time,joint_1\n", "time,joint_1\n0,0\n"}) {
    EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "samples"}, {"csv", csv}})); }, "/trajectory/csv")) << csv;
    EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "samples"}, {"csv", csv}, {"columns", {{"time", "time"}, {"joints", {{"joint_1", "joint_1"}}}}}})); },
                                "/trajectory/csv"))
        << csv;
  }
}

// The warnings of a response of one kind.
std::vector<json> warningsOf(const json& response, const std::string& kind) {
  std::vector<json> out;
  for (const json& w : response["warnings"])
    if (w["kind"] == kind) out.push_back(w);
  return out;
}

TEST(CsvRequest, QuotedCellsHoldTheSeparatorAndSpreadsheetsDecimalCommasAreRead) {
  // RFC 4180: a quoted cell may hold the separator (a frame_id, a note) and "" for a quote.
  std::string csv = "time,\"note, free text\",joint_2\n";
  for (int i = 0; i < 10; ++i) csv += json(0.25 * i).dump() + ",\"a \"\"b\"\", c\",\" " + json(0.1 * i).dump() + "\"\n";
  const json quoted = run(request({{"type", "samples"}, {"csv", csv}, {"smoothing", 1.0}, {"at", {0.5}}}, {"q"}));
  EXPECT_NEAR(quoted["q"][0][1].get<double>(), 0.2, 1e-9);  // a line: the smoothing spline is it
  // A spreadsheet in much of Europe: semicolons between cells, decimal commas.
  std::string european = "time;joint_2\n";
  for (int i = 0; i < 10; ++i) european += std::to_string(i) + ";0," + std::to_string(i) + "5\n";  // q = 0.1 t + 0.05
  const json read = run(request({{"type", "samples"}, {"csv", european}, {"smoothing", 1.0}, {"at", {1.25, 3.25}}}, {"q"}));
  EXPECT_NEAR(read["q"][0][1].get<double>(), 0.175, 1e-9);
  EXPECT_NEAR(read["q"][1][1].get<double>(), 0.375, 1e-9);
  // Without a header: the first data line, "0,5;0;0,05;…", has commas, and its semicolons decide.
  std::string headerless;
  for (int i = 0; i < 10; ++i) headerless += std::to_string(i) + ",5;0;0," + std::to_string(i) + "5;0;0;0\n";
  const json bare = run(request({{"type", "samples"}, {"csv", headerless}, {"smoothing", 1.0}, {"at", {1.25}}}, {"q"}));
  EXPECT_NEAR(bare["q"][0][1].get<double>(), 0.175, 1e-9);  // q = 0.1 t, t from 0.5 s: times since the first row
  EXPECT_EQ(bare["fit"]["time_offset"], 0.5);
  // Spaces between cells (UR's RTDE), CRLF line ends after a trailing space: no extra cell.
  std::string spaced = "time joint_2 \r\n";
  for (int i = 0; i < 10; ++i) spaced += std::to_string(i) + "  0." + std::to_string(i) + " \r\n";
  const json rtde = run(request({{"type", "samples"}, {"csv", spaced}, {"smoothing", 1.0}, {"at", {2.5}}}, {"q"}));
  EXPECT_NEAR(rtde["q"][0][1].get<double>(), 0.25, 1e-9);
}

// joint_2 = 0.1 + 0.5 t sampled at 20 rows over [0, 0.95] s; `time` the time's cell, in its unit.
std::string jointTwoRows(const std::function<std::string(double t)>& line) {
  std::string out;
  for (int i = 0; i < 20; ++i) out += line(0.05 * i) + "\n";
  return out;
}

// A logger's time column is found by its name wherever it stands ("Time" last, "time_s",
// "stamp", PlotJuggler's "__time"); a joint's column is never read as the time.
TEST(CsvRequest, TheTimeColumnIsFoundByItsNameWhereverItStands) {
  for (const char* name : {"Time", "time_s", "stamp", "__time", "time [s]"}) {
    const std::string csv = "joint_1,joint_2," + std::string(name) + "\n" +
                            jointTwoRows([](double t) { return "0.2," + json(0.1 + 0.5 * t).dump() + "," + json(t).dump(); });
    const json response = run(request({{"type", "samples"}, {"csv", csv}, {"smoothing", 0.0}, {"at", {0.5}}}, {"q", "qd"}));
    EXPECT_NEAR(response["q"][0][1].get<double>(), 0.35, 1e-12) << name;
    EXPECT_NEAR(response["qd"][0][1].get<double>(), 0.5, 1e-9) << name;
    EXPECT_NEAR(response["q"][0][0].get<double>(), 0.2, 1e-12) << name;
  }
  // PlotJuggler's names: /topic/joint/position (the joint's velocity and effort columns are not positions)
  const std::string plotted = "__time,/joint_states/joint_2/effort,/joint_states/joint_2/position,/joint_states/joint_2/velocity\n" +
                              jointTwoRows([](double t) { return json(100 + t).dump() + ",7," + json(0.1 + 0.5 * t).dump() + ",0.5"; });
  const json fromPlot = run(request({{"type", "samples"}, {"csv", plotted}, {"smoothing", 0.0}, {"at", {0.5}}}, {"q"}));
  EXPECT_NEAR(fromPlot["q"][0][1].get<double>(), 0.35, 1e-9);
  EXPECT_EQ(fromPlot["fit"]["time_offset"], 100.0);
  // no column named as the time, and the first is a joint's: refused, not read as the time
  const std::string noTime = "joint_2,joint_1,elapsed\n" + jointTwoRows([](double t) { return json(0.1 + 0.5 * t).dump() + ",0.2," + json(t).dump(); });
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "samples"}, {"csv", noTime}})); }, "/trajectory/csv",
                              "no column is the time: the first, \"joint_2\", is joint_2's"));
}

// A CSV of time then one column per joint, named otherwise ("q1 …") or not at all, is read as a
// named one is: the time's unit from its name, times since the first row to the digits given
// (19-digit epoch nanoseconds), the `time_unit_assumed` warning; and tabs separate cells whose
// names hold spaces, two tabs an empty cell.
TEST(CsvRequest, ACsvByPositionReadsItsTimeAsANamedOneDoes) {
  const auto rows = [](const std::function<std::string(double t)>& time, const std::string& separator) {
    std::string out;
    for (int i = 0; i < 25; ++i) {
      const double t = 0.004 * i;
      out += time(t) + separator + "0" + separator + json(0.1 + 0.5 * t).dump() + separator + "0" + separator + "0" + separator + "0\n";
    }
    return out;
  };
  const json inMilliseconds = run(request({{"type", "samples"}, {"smoothing", 0.0}, {"at", {0.048}},
      {"csv", "time [ms],q1,q2,q3,q4,q5\n" + rows([](double t) { return json(1000 * t).dump(); }, ",")}}, {"q", "qd"}));
  EXPECT_NEAR(inMilliseconds["q"][0][1].get<double>(), 0.1 + 0.5 * 0.048, 1e-12);
  EXPECT_NEAR(inMilliseconds["qd"][0][1].get<double>(), 0.5, 1e-9);
  EXPECT_EQ(warningsOf(inMilliseconds, "columns_by_position").size(), 1u);
  EXPECT_EQ(warningsOf(inMilliseconds, "time_unit_assumed").size(), 0u);
  // no header: milliseconds read as seconds are said
  const json unsaid = run(request({{"type", "samples"}, {"csv", rows([](double t) { return json(1000 * t).dump(); }, ",")}}, {"q"}));
  EXPECT_EQ(warningsOf(unsaid, "time_unit_assumed").size(), 1u);
  // epoch nanoseconds of 19 digits, no header: times since the first row keep their nanoseconds
  std::string stamped;
  for (int i = 0; i < 25; ++i) {
    const long long ns = 1700000000123456789LL + 4000000LL * i;
    stamped += std::to_string(ns) + ",0," + json(0.1 + 0.5 * 0.004 * i).dump() + ",0,0,0\n";
  }
  const json fromEpoch = run(request({{"type", "samples"}, {"csv", stamped}, {"units", {{"time", "ns"}}}, {"smoothing", 0.0}, {"at", {0.048}}},
                                     {"q", "qdd"}));
  EXPECT_NEAR(fromEpoch["q"][0][1].get<double>(), 0.1 + 0.5 * 0.048, 1e-12);
  EXPECT_NEAR(fromEpoch["qdd"][0][1].get<double>(), 0.0, 1e-6);  // a line: with absolute stamps it was 0.1 off
  EXPECT_NEAR(fromEpoch["fit"]["time_offset"].get<double>(), 1700000000.123456789, 1e-6);
  // tab-separated, names with spaces, an empty cell in a column not used
  std::string tabbed = "Time (s)\tjoint_2 (rad)\tnote\tjoint_1 (rad)\n";
  for (int i = 0; i < 20; ++i) tabbed += json(0.05 * i).dump() + "\t" + json(0.1 + 0.5 * 0.05 * i).dump() + "\t\t0.2\n";
  const json fromTabs = run(request({{"type", "samples"}, {"csv", tabbed}, {"smoothing", 0.0}, {"at", {0.5}}}, {"q"}));
  EXPECT_NEAR(fromTabs["q"][0][1].get<double>(), 0.35, 1e-12);
  EXPECT_NEAR(fromTabs["q"][0][0].get<double>(), 0.2, 1e-12);
}

// A chain of joints named as loggers' columns could be: "t", "joint" and "joint_s" (a unit-like suffix).
std::string awkwardlyNamedUrdf() {
  const std::string inertial = R"(<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>)";
  std::string urdf = "<robot name=\"awkward\"><link name=\"base\"/>";
  const char* joints[] = {"t", "joint", "joint_s"};
  std::string parent = "base";
  for (const char* joint : joints) {
    const std::string link = std::string("after_") + joint;
    urdf += "<link name=\"" + link + "\">" + inertial + "</link><joint name=\"" + joint + "\" type=\"revolute\"><parent link=\"" +
            parent + "\"/><child link=\"" + link + "\"/><origin xyz=\"0 0 0.2\"/><axis xyz=\"0 1 0\"/>"
            "<limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"3\"/></joint>";
    parent = link;
  }
  return urdf + "</robot>";
}

// What a header's names could be mistaken for: a joint's exact name wins over another's with a
// unit split off; a joint named "t" is a joint, not the time; "T" (a temperature) is not the
// time; a time named last in a CSV by position, or beside "columns" without "time", is found;
// field.header.stamp is in nanoseconds; "time_m" is no time in seconds.
TEST(CsvRequest, NamesThatLookLikeOthersAreReadAsTheyAre) {
  const std::string urdf = awkwardlyNamedUrdf();
  const auto awkward = [&](const std::string& csv, json extra = json::object()) {
    json trajectory = {{"type", "samples"}, {"csv", csv}, {"smoothing", 0.0}, {"at", {0.5}}};
    trajectory.update(extra);
    return api::energy({{"urdf", urdf}, {"orders", {0}}, {"outputs", {"q"}}, {"trajectory", trajectory}}, bundledCatalog());
  };
  const json exact = awkward("time,joint,joint_s,t\n" + jointTwoRows([](double x) {
    return json(x).dump() + "," + json(0.1 * x).dump() + "," + json(0.2 * x).dump() + "," + json(0.3 * x).dump(); }));
  EXPECT_NEAR(exact["q"][0][0].get<double>(), 0.15, 1e-12);  // t
  EXPECT_NEAR(exact["q"][0][1].get<double>(), 0.05, 1e-12);  // joint
  EXPECT_NEAR(exact["q"][0][2].get<double>(), 0.10, 1e-12);  // joint_s
  // "T" rises as a temperature does: not the time, not a joint (the fanuc's joint_2 = 0.2 + 0.4 t)
  const std::string temperature = "time,joint_2,T\n" + jointTwoRows([](double x) {
    return json(x).dump() + "," + json(0.2 + 0.4 * x).dump() + "," + json(40 + 2 * x).dump(); });
  const json warm = run(request({{"type", "samples"}, {"csv", temperature}, {"smoothing", 0.0}, {"at", {0.5}}}, {"q"}));
  EXPECT_NEAR(warm["q"][0][1].get<double>(), 0.4, 1e-12);
  EXPECT_EQ(warm["fit"]["time_offset"], 0.0);
  // by position, the time last
  std::string last = "q1,q2,q3,q4,q5,Time\n";
  for (int i = 0; i < 20; ++i) last += "0," + json(0.2 + 0.4 * 0.05 * i).dump() + ",0,0,0," + json(0.05 * i).dump() + "\n";
  const json timeLast = run(request({{"type", "samples"}, {"csv", last}, {"smoothing", 0.0}, {"at", {0.5}}}, {"q"}));
  EXPECT_NEAR(timeLast["q"][0][1].get<double>(), 0.4, 1e-12);
  // "columns" with joints only: the time is the column named so
  const std::string mapped = "raw_2,timestamp\n" + jointTwoRows([](double x) { return json(0.2 + 0.4 * x).dump() + "," + json(x).dump(); });
  const json byMap = run(request({{"type", "samples"}, {"csv", mapped}, {"columns", {{"joints", {{"joint_2", "raw_2"}}}}},
                                  {"smoothing", 0.0}, {"at", {0.5}}}, {"q"}));
  EXPECT_NEAR(byMap["q"][0][1].get<double>(), 0.4, 1e-12);
  // rostopic's header stamps, nanoseconds since the epoch
  std::string stamps = "field.header.stamp,joint_2\n";
  for (int i = 0; i < 20; ++i) stamps += std::to_string(1700000000000000000LL + 50000000LL * i) + "," + json(0.2 + 0.4 * 0.05 * i).dump() + "\n";
  const json fromStamps = run(request({{"type", "samples"}, {"csv", stamps}, {"smoothing", 0.0}, {"at", {0.5}}}, {"q"}));
  EXPECT_NEAR(fromStamps["q"][0][1].get<double>(), 0.4, 1e-12);
  EXPECT_EQ(fromStamps["fit"]["time_offset"], 1.7e9);
  // the same name over seconds with fractions (another tool's export): seconds
  std::string inSeconds = "field.header.stamp,joint_2\n";
  for (int i = 0; i < 20; ++i) inSeconds += json(1700000000.0 + 0.05 * i).dump() + "," + json(0.2 + 0.4 * 0.05 * i).dump() + "\n";
  EXPECT_NEAR(run(request({{"type", "samples"}, {"csv", inSeconds}, {"smoothing", 0.0}, {"at", {0.5}}}, {"q"}))["q"][0][1].get<double>(), 0.4, 1e-6);
  // "time_m" is no time in seconds (it was taken, as the first of two "time"s): "time" is
  const std::string minutes = "time_m,joint_2,time\n" + jointTwoRows([](double x) {
    return json(x / 60).dump() + "," + json(0.2 + 0.4 * x).dump() + "," + json(x).dump(); });
  EXPECT_NEAR(run(request({{"type", "samples"}, {"csv", minutes}, {"smoothing", 0.0}, {"at", {0.5}}}, {"q"}))["q"][0][1].get<double>(), 0.4, 1e-12);
}

// Tabs that align rather than separate (a header padded with two, a tab after each line, a
// tab-separated header over space-separated lines) read as whitespace did before tabs were cells.
TEST(CsvRequest, TabsThatAlignColumnsStillRead) {
  for (const auto& [head, separator, end] : {std::tuple{"time\t\tjoint_2\n", "\t", "\n"}, {"time\tjoint_2\n", "\t", "\t\n"},
                                             {"time\tjoint_2\n", " ", "\n"}}) {
    std::string csv = head;
    for (int i = 0; i < 20; ++i) csv += json(0.05 * i).dump() + separator + json(0.2 + 0.4 * 0.05 * i).dump() + end;
    const json read = run(request({{"type", "samples"}, {"csv", csv}, {"smoothing", 0.0}, {"at", {0.5}}}, {"q"}));
    EXPECT_NEAR(read["q"][0][1].get<double>(), 0.4, 1e-12) << csv.substr(0, 40);
  }
}

// A column's name may state degrees ("joint_2 [deg]"); "units" that say otherwise are refused.
TEST(CsvRequest, DegreesStatedByAColumnsNameAreRead) {
  const std::string csv = "time,joint_2 [deg]\n" + jointTwoRows([](double t) { return json(t).dump() + "," + json(90 * t).dump(); });
  const json response = run(request({{"type", "samples"}, {"csv", csv}, {"smoothing", 0.0}, {"at", {0.5}}}, {"q"}));
  EXPECT_NEAR(response["q"][0][1].get<double>(), std::numbers::pi / 4, 1e-12);
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "samples"}, {"csv", csv}, {"units", {{"angle", "rad"}}}})); },
                              "/trajectory/units/angle"));
}

TEST(CsvRequest, AColumnNamedTwiceAndHexadecimalCellsAreRefused) {
  std::string twice = "time,joint_1,joint_2,joint_1\n", hex = "time,joint_1\n";
  for (int i = 0; i < 5; ++i) {
    twice += std::to_string(i) + ",0.1,0.2,0.3\n";
    hex += std::to_string(i) + "," + (i == 3 ? "0x10" : "0.1") + "\n";
  }
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "samples"}, {"csv", twice}})); }, "/trajectory/csv",
                              "names \"joint_1\" twice (columns 2 and 4)"));
  try {  // strtod reads 0x10 as 16: not a logger's number
    run(request({{"type", "samples"}, {"csv", hex}}));
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_NE(std::string(e.what()).find("holds \"0x10\", not a number"), std::string::npos) << e.what();
  }
  // a first data line shorter than the header is named, with the header's count (it was the next line)
  std::string shortFirst = "time,joint_1,joint_2\n0,0\n";
  for (int i = 1; i < 5; ++i) shortFirst += std::to_string(i) + ",0.1,0.2\n";
  try {
    run(request({{"type", "samples"}, {"csv", shortFirst}}));
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2: the header names 3 columns, this line holds 2"), std::string::npos) << e.what();
  }
}

TEST(JointTrajectoryRequest, SecondsGivenTwiceAndYamlsNanAreRefusedByTheirField) {
  json twice = message(1);
  twice["points"][1]["time_from_start"]["secs"] = 2;
  try {  // a key given twice is malformed, as an unknown one is: a 400
    run(request({{"type", "joint_trajectory"}, {"message", twice}}));
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 400);
    EXPECT_EQ(e.field, "/trajectory/message/points/1/time_from_start/secs");
  }
  const std::string yaml = "joint_names: [joint_2]\npoints:\n"
                           "- positions: [0.0]\n  time_from_start: {sec: 0, nanosec: 0}\n"
                           "- positions: [.nan]\n  time_from_start: {sec: 1, nanosec: 0}\n";
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "joint_trajectory"}, {"yaml", yaml}})); }, "/trajectory/yaml/points/1/positions/0",
                              "finite"));
}

// A gripper's joint the model does not have may be NaN (ros2_control's mock hardware publishes
// it), or null as JSON writes NaN: it is not read. The model's own joints must be finite.
TEST(JointStateRequest, ANanOfAJointLeftOutIsNotRead) {
  std::string yaml;
  json messages = json::array();
  for (int i = 0; i < 10; ++i) {
    const double t = 0.05 * i;
    yaml += "header:\n  stamp: {sec: 100, nanosec: " + std::to_string(50000000 * i) + "}\nname: [joint_2, finger_joint]\n"
            "position: [" + json(0.5 * t).dump() + ", .nan]\n---\n";
    messages.push_back({{"header", {{"stamp", stamp(100 + t)}}}, {"name", {"joint_2", "finger_joint"}}, {"position", {0.5 * t, nullptr}}});
  }
  for (const json& trajectory : {json{{"type", "samples"}, {"yaml", yaml}, {"smoothing", 0.0}, {"at", {0.2}}},
                                 json{{"type", "samples"}, {"joint_states", messages}, {"smoothing", 0.0}, {"at", {0.2}}}}) {
    const json response = run(request(trajectory, {"q"}));
    EXPECT_NEAR(response["q"][0][1].get<double>(), 0.1, 1e-12);
    EXPECT_EQ(warningsOf(response, "joint_ignored").size(), 1u);
  }
  messages[3]["position"] = {nullptr, 0.0};
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "samples"}, {"joint_states", messages}})); }, "/trajectory/joint_states/3/position/0",
                              "null, where a joint of the model needs a number (a NaN in the recording"));
}

// `ros2 topic echo` cuts arrays at 128 items and writes '...' after them: named, with the flag
// that prints them whole. A time without `sec` (ros2 topic pub's YAML leaves defaults out) is 0 s and its nanoseconds.
TEST(YamlRequest, AnEchoCutShortIsNamedAndATimeWithoutSecondsIsItsNanoseconds) {
  std::string cut = "joint_names: [joint_2]\npoints:\n";
  for (int i = 0; i < 128; ++i) cut += "- positions: [" + json(0.001 * i).dump() + "]\n  time_from_start: {sec: " + std::to_string(i) + "}\n";
  cut += "- '...'\n";
  EXPECT_TRUE(test::refusedAt([&] { run(request({{"type", "joint_trajectory"}, {"yaml", cut}})); }, "/trajectory/yaml",
                              "after 128 items: ros2 topic echo cut it short; echo the messages again with --full-length"));
  const std::string pub = "joint_names: [joint_2]\npoints:\n- positions: [0.0]\n  time_from_start: {}\n"
                          "- positions: [0.2]\n  time_from_start: {nanosec: 400000000}\n";
  const json response = run(request({{"type", "joint_trajectory"}, {"yaml", pub}}, {"q"}));
  EXPECT_DOUBLE_EQ(response["time"].back().get<double>(), 0.4);
  EXPECT_DOUBLE_EQ(response["q"].back()[1].get<double>(), 0.2);
}

// A gripper driver that publishes one finger, a mimic of the slider: the slider is derived from
// it, q_grip = (q_b − 0.01) / −1, its rates q̇_b / −1.
TEST(JointTrajectoryRequest, AMimicJointGivenWithoutItsLeaderGivesTheLeader) {
  const json finger = {{"joint_names", {"joint_1", "finger_b_joint"}},
                       {"points", {{{"positions", {0.0, 0.01}}, {"velocities", {0.0, 0.0}}, {"time_from_start", stamp(0)}},
                                   {{"positions", {0.2, -0.02}}, {"velocities", {0.0, 0.0}}, {"time_from_start", stamp(1)}}}}};
  const json response = run({{"urdf", test::gripperUrdf(true)},
                             {"trajectory", {{"type", "joint_trajectory"}, {"message", finger}, {"at", {0.0, 1.0}}}},
                             {"outputs", {"q"}}});
  EXPECT_EQ(response["joints"], json({"joint_1", "joint_2", "joint_3", "grip"}));
  EXPECT_NEAR(response["q"][1][3].get<double>(), 0.03, 1e-15);  // (−0.02 − 0.01) / −1
  const std::vector<json> derived = warningsOf(response, "leader_from_mimic");
  ASSERT_EQ(derived.size(), 1u);
  EXPECT_EQ(derived[0]["joint"], "grip");
  EXPECT_TRUE(warningsOf(response, "joint_held").size() == 2u);  // joint_2 and joint_3, not grip
}

// A plan of the whole arm, analysed with its wrist locked (or naming a fixed joint): the joints
// the model holds are left out with a warning, the rest move as planned.
TEST(JointTrajectoryRequest, JointsTheModelHoldsAreLeftOutOfAPlan) {
  json plan = message(1);
  plan["joint_names"] = {"joint_2", "joint_3", "joint_5"};
  for (json& point : plan["points"]) point["positions"].push_back(0.7);
  json r = request({{"type", "joint_trajectory"}, {"message", plan}, {"at", {0.4}}}, {"q"});
  r["locked"] = {{"joint_5", 0.3}};
  const json response = run(r);
  EXPECT_EQ(response["joints"], json({"joint_1", "joint_2", "joint_3", "joint_4"}));
  EXPECT_NEAR(response["q"][0][1].get<double>(), kPositions[1][0], 1e-15);
  EXPECT_NEAR(response["q"][0][2].get<double>(), kPositions[1][1], 1e-15);
  const std::vector<json> left = warningsOf(response, "joint_not_moving");
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0]["joint"], "joint_5");
}

// MoveIt's plans start where the robot is: a first point at t = 0 away from trajectory_start is said.
TEST(JointTrajectoryRequest, AFirstPointAwayFromTheStartStateIsWarnedOf) {
  const json display = {{"trajectory_start", {{"joint_state", {{"name", {"joint_2", "joint_3"}}, {"position", {0.25, 0.1}}}}}},
                        {"trajectory", {{{"joint_trajectory", message(1)}}}}};
  const json response = run(request({{"type", "joint_trajectory"}, {"message", display}}));
  const std::vector<json> differs = warningsOf(response, "start_differs");
  ASSERT_EQ(differs.size(), 1u);
  EXPECT_EQ(differs[0]["joint"], "joint_2");
  EXPECT_NEAR(differs[0]["difference"].get<double>(), 0.25, 1e-15);
  // A start state of the joints the plan leaves alone (and of some the model lacks) differs in none.
  json partial = display;
  partial["trajectory_start"]["joint_state"] = {{"name", {"joint_1", "gripper"}}, {"position", {0.7, 0.01}}};
  EXPECT_TRUE(warningsOf(run(request({{"type", "joint_trajectory"}, {"message", partial}})), "start_differs").empty());
}

TEST(JointTrajectoryRequest, TheExportsTimesAreApartByWholeNanoseconds) {
  // 0.5 and 0.5 + 1e-10 s are one time_from_start, which the message could not be read back with
  EXPECT_TRUE(test::refusedAt([&] {
    run(request({{"type", "joint_trajectory"}, {"message", message(2)}, {"at", {0.0, 0.5, 0.5000000001, 1.0}}}, {"q", "joint_trajectory"}));
  }, "/outputs"));
  const json apart = run(request({{"type", "joint_trajectory"}, {"message", message(2)}, {"at", {0.0, 0.5, 0.500000001}}}, {"joint_trajectory"}));
  EXPECT_EQ(apart["joint_trajectory"]["points"][2]["time_from_start"]["nanosec"], 500000001);
}

}  // namespace
}  // namespace appell
