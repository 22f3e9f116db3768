// Trajectory types of the v1 request, the accelerometer, and duration tuning.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "api/energy_request.hpp"
#include "api/errors.hpp"
#include "support/bundled_catalog.hpp"
#include "support/checks.hpp"
#include "trajectory/polynomial.hpp"

namespace appell {
namespace {

using nlohmann::json;

using test::bundledCatalog;
json run(const json& request) { return api::energy(request, bundledCatalog()); }

// The error a request gets: "status code field".
std::string errorOf(const json& request) {
  try {
    run(request);
  } catch (const api::ApiError& e) {
    return std::to_string(e.status) + " " + e.code + " " + e.field;
  }
  return "accepted";
}

json planar(const json& trajectory) { return {{"model", "planar_2r"}, {"trajectory", trajectory}}; }

TEST(Trajectories, PolynomialWithGivenEndVelocitiesAndExplicitTimes) {
  const json r = run(planar({{"type", "polynomial"}, {"degree", 5}, {"duration", 2.0}, {"start", {0.1, 0.2}}, {"goal", {1.0, -0.5}},
                             {"start_qd", {0.3, 0.0}}, {"goal_qdd", {0.0, 1.5}}, {"at", {0.0, 0.5, 2.0}}}));
  EXPECT_EQ(r["time"], json({0.0, 0.5, 2.0}));
  EXPECT_NEAR(r["q"][0][0].get<double>(), 0.1, 1e-14);
  EXPECT_NEAR(r["qd"][0][0].get<double>(), 0.3, 1e-13);
  EXPECT_NEAR(r["q"][2][1].get<double>(), -0.5, 1e-13);
  EXPECT_NEAR(r["qdd"][2][1].get<double>(), 1.5, 1e-12);
  EXPECT_NEAR(r["qd"][2][0].get<double>(), 0.0, 1e-13);
}

TEST(Trajectories, WaypointsPassThroughEveryViaPointAndStartAtRest) {
  const json r = run(planar({{"type", "waypoints"}, {"times", {0.0, 0.4, 1.0, 1.5}},
                             {"positions", {{0, 0}, {0.5, -0.2}, {0.2, 0.6}, {1.0, 0.0}}}, {"at", {0.0, 0.4, 1.0, 1.5}}}));
  EXPECT_NEAR(r["q"][1][0].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(r["q"][2][1].get<double>(), 0.6, 1e-12);
  for (const char* key : {"qd", "qdd", "qddd", "qdddd"}) EXPECT_NEAR(r[key][0][0].get<double>(), 0.0, 1e-9) << key;
  EXPECT_NEAR(r["energy"]["3"][3].get<double>(), 0.0, 1e-9);  // rest at the end too: no snap
}

// Measured positions of a known degree-5 move at uneven times give back its derivatives.
TEST(Trajectories, SamplesOfAPolynomialGiveBackItsDerivatives) {
  const Eigen::Vector2d start(0.0, 0.3), goal(1.2, -0.4);
  const auto move = trajectory::PolynomialMove::restToRest(5, 1.0, start, goal);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  json times = json::array(), positions = json::array();
  std::string csv = "time,shoulder,elbow\n";
  for (int i = 0; i <= 200; ++i) {
    const double t = std::clamp((i + (i > 0 && i < 200 ? jitter(rng) : 0.0)) / 200.0, 0.0, 1.0);
    const Eigen::Vector2d q = move.derivatives(t, 0).col(0);
    times.push_back(t);
    positions.push_back({q(0), q(1)});
    csv += json(t).dump() + "," + json(q(0)).dump() + "," + json(q(1)).dump() + "\n";
  }
  const json r = run(planar({{"type", "samples"}, {"times", times}, {"positions", positions}, {"at", {0.25, 0.5, 0.8}}}));
  for (int j = 0; j < 3; ++j) {
    const Eigen::MatrixXd exact = move.derivatives(r["time"][j].get<double>(), 4);
    for (int k = 0; k <= 4; ++k) {
      const char* key[] = {"q", "qd", "qdd", "qddd", "qdddd"};
      const double scale = std::max(1.0, exact.col(k).cwiseAbs().maxCoeff());
      EXPECT_NEAR(r[key[k]][j][0].get<double>(), exact(0, k), 1e-5 * scale) << key[k];
    }
  }
  EXPECT_LT(r["fit"]["residual_rms"][0].get<double>(), 1e-9);
  const json fromCsv = run(planar({{"type", "samples"}, {"csv", csv}, {"at", {0.25, 0.5, 0.8}}}));
  EXPECT_TRUE(test::relativelyNear(fromCsv["qdd"][1][1].get<double>(), r["qdd"][1][1].get<double>(), 1e-12));
}

TEST(Trajectories, BadTrajectoriesNameTheirField) {
  const json poly = {{"type", "polynomial"}, {"degree", 5}, {"duration", 1.0}, {"start", {0, 0}}, {"goal", {1, 1}}};
  json jerk = poly;
  jerk["start_qddd"] = {1, 1};
  EXPECT_EQ(errorOf(planar(jerk)), "422 invalid_value /trajectory/start_qddd");
  json outside = poly;
  outside["at"] = {0.5, 1.5};
  EXPECT_EQ(errorOf(planar(outside)), "422 invalid_value /trajectory/at/1");
  EXPECT_EQ(errorOf(planar({{"type", "waypoints"}, {"times", {0.0, 1.0, 1.0}}, {"positions", {{0, 0}, {1, 1}, {2, 2}}}})),
            "422 invalid_value /trajectory/times/2");
  EXPECT_EQ(errorOf(planar({{"type", "waypoints"}, {"times", {0.0, 1.0}}, {"positions", {{0, 0}}}})),
            "422 invalid_value /trajectory/positions");
  // an interval too short for the spline's system in double precision (was an internal error)
  EXPECT_EQ(errorOf(planar({{"type", "waypoints"}, {"times", {0.0, 1e-320, 1.3}}, {"positions", {{0, 0}, {0.5, 1}, {1, 0}}}})),
            "422 invalid_value /trajectory/times");
  EXPECT_EQ(errorOf(planar({{"type", "samples"}, {"csv", "t,a,b\n0,1,2\n0.1,1\n"}})), "422 invalid_value /trajectory/csv");
  EXPECT_EQ(errorOf(planar({{"type", "samples"}, {"times", {0.0, 0.1}}, {"positions", {{0, "x"}, {1, 1}}}})),
            "400 invalid_field /trajectory/positions/0/1");
}

// The pendulum turns about z; a sensor at radius r reads r q̈ tangentially, −r q̇² radially
// (specific force points inward) and +g vertically.
TEST(Sensor, PendulumAccelerometerReadsTheClosedForm) {
  const double q = 0.4, qd = 1.3, qdd = -0.7, r = 0.25;
  auto reading = [&](const json& axis, bool gravity) {
    const json response = run({{"model", "pendulum"},
                               {"trajectory", {{"type", "state"}, {"q", {q}}, {"qd", {qd}}, {"qdd", {qdd}}}},
                               {"sensor", {{"link", "arm"}, {"point", {r, 0, 0}}, {"axis", axis}, {"gravity", gravity}}}});
    return response["sensor"]["reading"][0].get<double>();
  };
  EXPECT_NEAR(reading({0, 1, 0}, true), r * qdd, 1e-12);
  EXPECT_NEAR(reading({1, 0, 0}, true), -r * qd * qd, 1e-12);
  EXPECT_NEAR(reading({0, 0, 1}, true), 9.81, 1e-12);
  EXPECT_NEAR(reading({0, 0, 1}, false), 0.0, 1e-12);
}

TEST(Sensor, MeasuredSeriesGivesResidualsAndTheDelay) {
  const json base = {{"model", "pendulum"},
                     {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 1.0}, {"start", {0}}, {"goal", {2}}, {"samples", 201}}},
                     {"sensor", {{"link", "arm"}, {"point", {0.3, 0, 0}}, {"axis", {0, 1, 0}}}}};
  const json plain = run(base);
  // The "measurement": the model's own reading delayed by 0.05 s.
  json measured = {{"times", json::array()}, {"values", json::array()}};
  for (int i = 0; i <= 200; ++i) {
    const double t = i / 200.0;
    measured["times"].push_back(t);
    measured["values"].push_back(t >= 0.05 ? plain["sensor"]["reading"][i - 10] : plain["sensor"]["reading"][0]);
  }
  json request = base;
  request["sensor"]["measured"] = measured;
  const json m = run(request)["sensor"]["measured"];
  EXPECT_GT(m["rmse"].get<double>(), 0.1);
  EXPECT_NEAR(m["best_time_shift"].get<double>(), 0.05, 1e-9);
  EXPECT_LT(m["rmse_at_best_shift"].get<double>(), 1e-12);
  EXPECT_GT(m["correlation"].get<double>(), 0.5);
  EXPECT_EQ(m["residual"].size(), 201u);
  // a delay between the grid's shifts (a step of 0.25 · span / 200 = 1.25 ms): found between them
  const double delay = 0.0213;
  json shifted = base;
  shifted["trajectory"].erase("samples");
  shifted["trajectory"]["at"] = json::array();
  for (int i = 0; i <= 200; ++i) shifted["trajectory"]["at"].push_back(std::max(0.0, i / 200.0 - delay));
  const json delayed = run(shifted);
  json offGrid = base;
  offGrid["sensor"]["measured"] = {{"times", measured["times"]}, {"values", delayed["sensor"]["reading"]}};
  const json n = run(offGrid)["sensor"]["measured"];
  EXPECT_NEAR(n["best_time_shift"].get<double>(), delay, 1e-7);
  EXPECT_LT(n["rmse_at_best_shift"].get<double>(), 1e-5);
  // An outlier at the end stays in every comparison: no shift hides it by moving it past the
  // end (a shift of −1.5e-8 s once did, and reported an RMSE of 1e-7 for it).
  json outlier = base;
  outlier["sensor"]["measured"] = {{"times", json::array()}, {"values", json::array()}};
  for (int i = 0; i <= 200; i += 5) {
    outlier["sensor"]["measured"]["times"].push_back(i / 200.0);
    outlier["sensor"]["measured"]["values"].push_back(plain["sensor"]["reading"][i].get<double>() + (i == 200 ? 5.0 : 0.0));
  }
  const json o = run(outlier)["sensor"]["measured"];
  const double rmse = 5.0 / std::sqrt(41.0);  // one residual of 5 among 41
  EXPECT_NEAR(o["rmse"].get<double>(), rmse, 1e-9);
  EXPECT_GT(o["rmse_at_best_shift"].get<double>(), 0.9 * rmse);
  // The RMSE at the best shift is taken where the delayed model exists: measurements from before
  // it (here 100, nothing the robot did) do not count.
  json early = base;
  early["sensor"]["measured"] = {{"times", measured["times"]}, {"values", json::array()}};
  for (int i = 0; i <= 200; ++i)
    early["sensor"]["measured"]["values"].push_back(i >= 40 ? plain["sensor"]["reading"][i - 40].get<double>() : 100.0);
  const json e = run(early)["sensor"]["measured"];
  EXPECT_NEAR(e["best_time_shift"].get<double>(), 0.2, 1e-9);
  EXPECT_LT(e["rmse_at_best_shift"].get<double>(), 1e-12);
}

// A joint log and an accelerometer's log from the same logger share its clock: the trajectory's
// times are made relative to its first row (fit.time_offset), and so are the measured times.
TEST(Sensor, MeasuredTimesOnTheClockOfTheTrajectorysLog) {
  const auto logged = [](double clock) {
    std::string joints = "time,joint\n", accelerations = "time,value\n";
    for (int i = 0; i <= 100; ++i) {
      const double t = i / 100.0;
      joints += json(clock + t).dump() + "," + json(0.5 * std::sin(3 * t)).dump() + "\n";
      if (i % 4 == 1) accelerations += json(clock + t).dump() + "," + json(std::cos(5 * t)).dump() + "\n";
    }
    return run({{"model", "pendulum"},
                {"trajectory", {{"type", "samples"}, {"csv", joints}, {"smoothing", 0.0}, {"samples", 51}}},
                {"sensor", {{"link", "arm"}, {"point", {0.3, 0, 0}}, {"axis", {0, 1, 0}}, {"measured", {{"csv", accelerations}}}}}});
  };
  const json relative = logged(0), absolute = logged(1'700'000'000.25);
  EXPECT_EQ(relative["fit"]["time_offset"], 0.0);
  EXPECT_EQ(absolute["fit"]["time_offset"], 1'700'000'000.25);
  const json& a = absolute["sensor"]["measured"];
  const json& r = relative["sensor"]["measured"];
  EXPECT_EQ(a["time_offset"], 1'700'000'000.25);
  EXPECT_EQ(r["time_offset"], 0.0);
  ASSERT_EQ(a["time"].size(), 25u);
  for (std::size_t i = 0; i < 25; ++i) {
    EXPECT_NEAR(a["time"][i].get<double>(), r["time"][i].get<double>(), 1e-6) << i;  // the clock's double resolution
    EXPECT_NEAR(a["model"][i].get<double>(), r["model"][i].get<double>(), 1e-4) << i;
  }
  EXPECT_NEAR(a["rmse"].get<double>(), r["rmse"].get<double>(), 1e-4);
  // Measured times on neither clock are refused, with both spans named.
  std::string joints = "time,joint\n";
  for (int i = 0; i < 10; ++i) joints += std::to_string(100 + i) + "," + std::to_string(0.1 * i) + "\n";
  json wrong = {{"model", "pendulum"},
                {"trajectory", {{"type", "samples"}, {"csv", joints}, {"smoothing", 0.0}}},
                {"sensor", {{"link", "arm"}, {"point", {0.3, 0, 0}}, {"axis", {0, 1, 0}},
                            {"measured", {{"times", {50, 50.5, 51}}, {"values", {1, 2, 3}}}}}}};
  try {
    run(wrong);
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, "/sensor/measured");
    EXPECT_NE(std::string(e.what()).find("[100.0, 109.0] s, that span on the clock of the trajectory's log"), std::string::npos)
        << e.what();
  }
  // Times that fit the trajectory's own span are read on it, even where the log's clock would fit too.
  std::string late = "time,joint\n";
  for (int i = 0; i <= 20; ++i) late += json(0.5 + 0.05 * i).dump() + "," + json(0.1 * i).dump() + "\n";
  json both = wrong;
  both["trajectory"]["csv"] = late;
  both["sensor"]["measured"] = {{"times", {0.6, 0.7, 0.8, 0.9}}, {"values", {1, 2, 3, 4}}};
  const json read = run(both);
  EXPECT_EQ(read["fit"]["time_offset"], 0.5);
  EXPECT_EQ(read["sensor"]["measured"]["time_offset"], 0.0);
  EXPECT_EQ(read["sensor"]["measured"]["time"], json({0.6, 0.7, 0.8, 0.9}));
}

// JointState stamps near 1.7e9 s: measured times equal to them, the last one included, are on
// the trajectory after the offset's rounding.
TEST(Sensor, MeasuredTimesAtTheStampsOfJointStates) {
  json messages = json::array(), times = json::array(), values = json::array();
  for (int i = 0; i <= 100; ++i) {
    const long long ns = 123'456'789LL + 10'000'003LL * i;  // the last stamp minus the first rounds above the span
    const double sec = 1'700'000'000.0 + static_cast<double>(ns / 1'000'000'000), nanosec = static_cast<double>(ns % 1'000'000'000);
    messages.push_back({{"header", {{"stamp", {{"sec", sec}, {"nanosec", nanosec}}}}},
                        {"name", {"joint"}},
                        {"position", {0.5 * std::sin(0.03 * i)}}});
    if (i % 4 == 0) {
      times.push_back(sec + nanosec * 1e-9);
      values.push_back(std::cos(0.05 * i));
    }
  }
  const json response = run({{"model", "pendulum"},
                             {"trajectory", {{"type", "samples"}, {"joint_states", messages}, {"smoothing", 0.0}, {"samples", 51}}},
                             {"sensor", {{"link", "arm"}, {"point", {0.3, 0, 0}}, {"axis", {0, 1, 0}},
                                         {"measured", {{"times", times}, {"values", values}}}}}});
  const json& m = response["sensor"]["measured"];
  EXPECT_NEAR(m["time_offset"].get<double>(), 1'700'000'000.123456789, 1e-6);
  ASSERT_EQ(m["time"].size(), 26u);
  EXPECT_NEAR(m["time"][0].get<double>(), 0.0, 1e-6);
  EXPECT_LE(m["time"].back().get<double>(), response["time"].back().get<double>());
  EXPECT_NEAR(m["time"].back().get<double>(), 1.0000003, 1e-6);
}

TEST(DurationTuning, VelocityLimitOfADegreeFiveMoveIsFifteenEighthsDeltaOverVmax) {
  const json r = run({{"preset", "negrean2015"}, {"tune_duration", {{"velocity", true}}}});
  const double expected = 15.0 / 8.0 * std::numbers::pi / 6.9813;
  EXPECT_NEAR(r["tuning"]["duration"].get<double>(), expected, 1e-8 * expected);
  EXPECT_EQ(r["tuning"]["binding"]["kind"], "velocity");
  EXPECT_EQ(r["tuning"]["binding"]["joint"], "joint_3");
  EXPECT_NEAR(r["time"].back().get<double>(), r["tuning"]["duration"].get<double>(), 1e-15);
  EXPECT_TRUE(r["warnings"].empty());
}

// E^(2) of the pendulum's move peaks at I·44591.39/T⁶ (MATH.md §10).
TEST(DurationTuning, EnergyLimitFollowsTheSixthPowerLaw) {
  const json r = run({{"model", "pendulum"},
                      {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 1.0}, {"start", {0}}, {"goal", {std::numbers::pi}}}},
                      {"tune_duration", {{"energy", {{"2", 1e4}}}}}});
  const double expected = std::pow(0.701 * 44591.39 / 1e4, 1.0 / 6.0);
  EXPECT_NEAR(r["tuning"]["duration"].get<double>(), expected, 1e-6 * expected);
  EXPECT_EQ(r["tuning"]["binding"]["kind"], "energy");
  EXPECT_NEAR(r["summary"]["energy"]["2"]["peak"].get<double>(), 1e4, 1e-4 * 1e4);
}

TEST(DurationTuning, ImpossibleLimitsAreRejected) {
  // Holding the planar arm out horizontally takes more than 1 N·m at the shoulder, whatever the duration.
  const json request = planar({{"type", "polynomial"}, {"degree", 5}, {"duration", 1.0}, {"start", {0, 0}}, {"goal", {0.1, 0}}});
  json tooStrict = request;
  tooStrict["tune_duration"] = {{"generalized_force", {1.0, nullptr}}};
  EXPECT_EQ(errorOf(tooStrict), "422 invalid_value /tune_duration");
  json state = {{"model", "planar_2r"}, {"trajectory", {{"type", "state"}, {"q", {0, 0}}}}, {"tune_duration", {{"velocity", true}}}};
  EXPECT_EQ(errorOf(state), "422 invalid_value /tune_duration");
  // a start speed beyond the limit, which no duration changes: the message names the joint and says why
  json fastStart = request;
  const std::string shoulder = bundledCatalog().model("planar_2r")->jointNames[0];
  fastStart["trajectory"]["start_qd"] = {2 * bundledCatalog().model("planar_2r")->limits[0].velocity, 0};
  fastStart["tune_duration"] = {{"velocity", true}};
  try {
    run(fastStart);
    ADD_FAILURE() << "a start speed beyond the limit tuned";
  } catch (const api::ApiError& e) {
    EXPECT_NE(std::string(e.what()).find(shoulder + "'s velocity is still 2 × its limit, which no duration changes"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace appell
