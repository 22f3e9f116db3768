// Motion design over the API: the "bspline" trajectory type, "optimize" on polynomial,
// waypoints and bspline moves, the negrean2015_gentlest preset, replay of the returned move,
// limits at denser samples, the 422 of impossible limits, bad input by its field, the CLI.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>

#include "api/energy_request.hpp"
#include "api/errors.hpp"
#include "api/presets.hpp"
#include "support/api_checks.hpp"
#include "support/bundled_catalog.hpp"
#include "support/checks.hpp"
#include "support/robots.hpp"
#include "support/scratch.hpp"

namespace appell {
namespace {

using nlohmann::json;
using test::bundledCatalog;

json run(const json& request) { return api::energy(request, bundledCatalog()); }

// The seed's move at 1.0 s (FANUC joint 3 from 0 to π, degree 5), without the payload.
json seedMove(json optimize = nullptr) {
  json t = {{"type", "polynomial"}, {"degree", 5}, {"duration", 1.0}, {"start", {0, 0, 0, 0, 0}},
            {"goal", {0, 0, std::numbers::pi, 0, 0}}, {"samples", 101}};
  if (!optimize.is_null()) t["optimize"] = std::move(optimize);
  return {{"model", "fanuc_lrmate200ic5h"}, {"orders", {2}}, {"trajectory", t}};
}

double maxAbs(const json& rows, int column) {
  double m = 0;
  for (const json& row : rows) m = std::max(m, std::abs(row[column].get<double>()));
  return m;
}

TEST(MotionDesignRequest, TheGentlestSeedMoveHalvesTheJerkEnergyAndReplaysExactly) {
  const json gentlest = run({{"preset", "negrean2015_gentlest"}});
  const json& o = gentlest["optimization"];
  EXPECT_EQ(o["status"], "converged");
  EXPECT_EQ(o["objective"], "energy_2");
  EXPECT_GT(o["reduction_percent"].get<double>(), 50);
  EXPECT_NEAR(o["reduction_percent"].get<double>(),
              100 * (1 - o["objective_end"].get<double>() / o["objective_start"].get<double>()), 1e-9);
  // objective_start is ∫E^(2) of the seed's move at 1.0 s: the trapezoid over 2001 samples agrees.
  json seed = run({{"preset", "negrean2015"}, {"orders", {2}}, {"trajectory", {{"duration", 1.0}, {"samples", 2001}}}});
  EXPECT_NEAR(seed["summary"]["energy"]["2"]["integral"].get<double>(), o["objective_start"].get<double>(),
              1e-5 * o["objective_start"].get<double>());
  // The returned bspline, evaluated without changing it, gives the same objective and the same series.
  json replay = api::expandPreset({{"preset", "negrean2015"}});  // the seed's robot and payload
  replay["trajectory"] = o["trajectory"];
  replay["trajectory"]["optimize"] = {{"objective", "energy_2"}, {"max_iterations", 0}};
  const json again = run(replay);
  EXPECT_EQ(again["optimization"]["iterations"], 0);
  EXPECT_NEAR(again["optimization"]["objective_start"].get<double>(), o["objective_end"].get<double>(),
              1e-12 * o["objective_end"].get<double>());
  EXPECT_EQ(again["optimization"]["objective_end"], again["optimization"]["objective_start"]);
  EXPECT_EQ(again["optimization"]["trajectory"]["control_points"], o["trajectory"]["control_points"]);
  replay["trajectory"].erase("optimize");
  const json plain = run(replay);
  EXPECT_EQ(plain["time"], gentlest["time"]);
  EXPECT_EQ(plain["qddd"], gentlest["qddd"]);
  EXPECT_EQ(plain["energy"], gentlest["energy"]);
  EXPECT_FALSE(plain.contains("optimization"));
}

// σ(s) = 10s³ − 15s⁴ + 6s⁵ is the Bernstein sum B₃ + B₄ + B₅ of degree 5: the Bézier curve with
// control points (q₀, q₀, q₀, q₁, q₁, q₁) is the seed's polynomial.
TEST(MotionDesignRequest, ABezierBsplineIsThePolynomialItEquals) {
  const json polynomial = run(seedMove());
  const json zero = {0, 0, 0, 0, 0}, goal = {0, 0, std::numbers::pi, 0, 0};
  json request = seedMove();
  request["trajectory"] = {{"type", "bspline"}, {"degree", 5}, {"knots", {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1}},
                           {"control_points", {zero, zero, zero, goal, goal, goal}}, {"samples", 101}};
  const json spline = run(request);
  for (const char* key : {"q", "qd", "qdd", "qddd"})
    for (int s = 0; s < 101; s += 10)
      EXPECT_TRUE(test::relativelyNear(spline[key][s][2].get<double>(), polynomial[key][s][2].get<double>(), 1e-12)) << key << " " << s;
  for (int s = 0; s < 101; s += 10)
    EXPECT_TRUE(test::relativelyNear(spline["energy"]["2"][s].get<double>(), polynomial["energy"]["2"][s].get<double>(), 1e-11));
}

TEST(MotionDesignRequest, SpeedAndTorqueLimitsHoldAtTenTimesDenserSamples) {
  const json limits = {{"velocity", true}, {"generalized_force", {nullptr, 11.0, 9.0, nullptr, nullptr}}};
  const json response = run(seedMove({{"objective", "energy_2"}, {"limits", limits}}));
  const json& o = response["optimization"];
  EXPECT_EQ(o["status"], "converged");
  ASSERT_FALSE(o["active_limits"].empty());
  for (const json& l : o["active_limits"]) EXPECT_LE(std::abs(l["value"].get<double>()), l["limit"].get<double>());
  json dense = seedMove();
  dense["trajectory"] = o["trajectory"];
  dense["trajectory"]["samples"] = 1001;
  const json replayed = run(dense);
  const engine::Model& fanuc = *bundledCatalog().model("fanuc_lrmate200ic5h");
  ASSERT_EQ(fanuc.dof, fanuc.nq);  // no mimics: joints and coordinates alike
  for (int c = 0; c < 5; ++c) EXPECT_LE(maxAbs(replayed["qd"], c), fanuc.limits[c].velocity) << c;
  EXPECT_LE(maxAbs(replayed["generalized_force"]["0"], 1), 11.0);
  EXPECT_LE(maxAbs(replayed["generalized_force"]["0"], 2), 9.0);
  EXPECT_LT(o["objective_end"].get<double>(), o["objective_start"].get<double>());
}

// A peak of dQ/dt that falls between two check points, both 0.5 % below the limit, is found
// and kept: with 2 knots (3 intervals of 32 check points) joint_5's dQ/dt rose 8.6e-4 above its
// limit in the move returned as converged. Its limits, all of them, hold at 20,001 samples.
TEST(MotionDesignRequest, LimitsHoldBetweenTheCheckPoints) {
  json request = {{"model", "fanuc_lrmate200ic5h"}, {"orders", {2}},
                  {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 1.07}, {"samples", 101},
                                  {"start", {0.128, -0.656, -0.822, -0.028, -0.645}}, {"goal", {-0.366, 0.786, 0.841, 0.860, 0.278}}}}};
  const json limits = {{"generalized_force", {nullptr, nullptr, nullptr, 0.2614, 0.0002}},
                       {"generalized_force_rate", {nullptr, nullptr, 10.38, nullptr, 0.0015}}};
  request["trajectory"]["optimize"] = {{"objective", "energy_2"}, {"knots", 2}, {"limits", limits}};
  const json o = run(request)["optimization"];
  EXPECT_EQ(o["status"], "converged");
  json dense = {{"model", "fanuc_lrmate200ic5h"}, {"orders", {0}}, {"outputs", {"generalized_force"}}, {"trajectory", o["trajectory"]}};
  dense["trajectory"]["samples"] = 20001;
  const json replayed = run(dense);
  for (const auto& [order, field] : {std::pair{"0", "generalized_force"}, {"1", "generalized_force_rate"}})
    for (int c = 0; c < 5; ++c) {
      const json& limit = limits[field][c];
      if (limit.is_null()) continue;
      EXPECT_LE(maxAbs(replayed["generalized_force"][order], c), limit.get<double>() * (1 + 1e-6)) << field << " " << c;
    }
}

// More knots, more variables: the default budget grows with them (20 per variable). With 8
// knots the seed's move within its Q limits took 939 evaluations; at the old fixed 500 no move
// tried kept the limits (a 422).
TEST(MotionDesignRequest, TheDefaultBudgetGrowsWithTheKnots) {
  json request = {{"preset", "negrean2015_gentlest"}};
  request["trajectory"]["optimize"] = {{"knots", 8}, {"limits", {{"velocity", true}, {"generalized_force", {nullptr, 40, 20, nullptr, nullptr}}}}};
  const json o = run(request)["optimization"];
  EXPECT_EQ(o["status"], "converged");
  EXPECT_GT(o["evaluations"].get<int>(), 500);
  EXPECT_GT(o["reduction_percent"].get<double>(), 9);  // 4 knots: 2.04 %
}

// The joints' ranges: the seed's move with joint_4 held at 2.0 rad, near its upper limit (2.0944
// rad). Without "position" the gentlest move swings it past the limit; with it, the move stays in
// range at ten times denser samples, and the range is the active limit, reported as q and its bound.
TEST(MotionDesignRequest, PositionLimitsKeepTheMoveInTheJointsRanges) {
  const auto design = [](bool position) {
    json request = seedMove({{"objective", "energy_2"}, {"limits", {{"position", position}, {"velocity", true}}}});
    request["trajectory"]["start"][3] = 2.0;
    request["trajectory"]["goal"][3] = 2.0;
    return run(request);
  };
  const engine::Model& fanuc = *bundledCatalog().model("fanuc_lrmate200ic5h");
  const double upper = fanuc.limits[3].upper;
  EXPECT_GT(maxAbs(design(false)["q"], 3), upper + 0.1);
  const json bounded = design(true);
  const json& o = bounded["optimization"];
  EXPECT_EQ(o["status"], "converged");
  bool positionActive = false;
  for (const json& l : o["active_limits"])
    if (l["kind"] == "position" && l["joint"] == "joint_4") {
      positionActive = true;
      EXPECT_EQ(l["limit"].get<double>(), upper);
      EXPECT_LE(l["value"].get<double>(), upper);
      EXPECT_GT(l["value"].get<double>(), upper - 1e-3);
    }
  EXPECT_TRUE(positionActive) << o["active_limits"];
  json dense = seedMove();
  dense["trajectory"] = o["trajectory"];
  dense["trajectory"]["samples"] = 1001;
  const json replayed = run(dense);
  for (const json& row : replayed["q"]) {
    EXPECT_LE(row[3].get<double>(), upper);
    EXPECT_GE(row[3].get<double>(), fanuc.limits[3].lower);
  }
  EXPECT_TRUE(replayed["warnings"].empty()) << replayed["warnings"];
  // held at the limit itself (a gripper closed at 0, a slider at its end): the ends' constraint,
  // which no move changes, does not keep the optimizer from its steps
  json atLimit = seedMove({{"objective", "energy_2"}, {"limits", {{"position", true}}}});
  atLimit["trajectory"]["start"][3] = upper;
  atLimit["trajectory"]["goal"][3] = upper;
  const json held = run(atLimit)["optimization"];
  EXPECT_EQ(held["status"], "converged");
  EXPECT_GT(held["iterations"].get<int>(), 0);
  EXPECT_LT(held["objective_end"].get<double>(), held["objective_start"].get<double>());
}

TEST(MotionDesignRequest, AWaypointMoveKeepsItsWaypoints) {
  json request = seedMove();
  request["trajectory"] = {{"type", "waypoints"},
                           {"times", {0, 0.5, 1.0}},
                           {"positions", {{0, 0, 0, 0, 0}, {0, 0.2, 1.2, 0, 0}, {0, 0, std::numbers::pi, 0, 0}}},
                           {"at", {0, 0.25, 0.5, 0.75, 1.0}},
                           {"optimize", {{"objective", "torque_change"}, {"knots", 2}}}};
  const json response = run(request);
  EXPECT_EQ(response["optimization"]["status"], "converged");
  EXPECT_LT(response["optimization"]["objective_end"].get<double>(), response["optimization"]["objective_start"].get<double>());
  EXPECT_TRUE(test::relativelyNear(response["q"][2][1].get<double>(), 0.2, 1e-12));
  EXPECT_TRUE(test::relativelyNear(response["q"][2][2].get<double>(), 1.2, 1e-12));
  EXPECT_EQ(response["optimization"]["trajectory"]["at"], request["trajectory"]["at"]);
  EXPECT_EQ(response["optimization"]["trajectory"]["degree"], 9);
}

TEST(MotionDesignRequest, ImpossibleLimitsAre422WithTheWorstViolation) {
  try {
    run(seedMove({{"limits", {{"generalized_force", {nullptr, 5.0, nullptr, nullptr, nullptr}}}}}));
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 422);
    EXPECT_EQ(e.code, "infeasible_limits");
    EXPECT_EQ(e.field, "/trajectory/optimize/limits");
    EXPECT_NE(std::string(e.what()).find("joint_2"), std::string::npos) << e.what();
    const json body = api::errorBody(e)["error"];
    EXPECT_EQ(body["optimization"]["status"], "infeasible");
    EXPECT_EQ(body["optimization"]["worst_violation"]["joint"], "joint_2");
    EXPECT_EQ(body["optimization"]["worst_violation"]["kind"], "generalized_force");
    EXPECT_GT(std::abs(body["optimization"]["worst_violation"]["value"].get<double>()), 5.0);
  }
}

// A held end just over a limit (|Q| at the start 1e-5 above it): no move can change it, so no
// move tried keeps the limits, and the answer is the 422 however small the excess (it was a 200
// with "infeasible" below 1e-3).
TEST(MotionDesignRequest, AHeldEndJustOverALimitIs422) {
  const json r = {{"model", "planar_2r"},
                  {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 1}, {"start", {0.3, 0.2}}, {"goal", {1.3, -0.5}},
                                  {"samples", 5}, {"optimize", {{"limits", {{"generalized_force", {14.29739620215, nullptr}}}}}}}}};
  try {
    run(r);
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.code, "infeasible_limits");
    EXPECT_EQ(api::errorBody(e)["error"]["optimization"]["worst_violation"]["time"], 0.0);
  }
  // Over by 2.7e-6 (|Q| = 14.297539 at t = 0): the message shows the digits that tell the two
  // apart, where at 6 both read 14.2975.
  json closer = r;
  closer["trajectory"]["optimize"]["limits"]["generalized_force"][0] = 14.2975;
  EXPECT_TRUE(test::refusedAt([&] { run(closer); }, "/trajectory/optimize/limits", "reaches -14.29754 at t = 0 s against a limit of 14.2975"));
  // the same below a lower bound: joint_2 starts 2.4e-6 rad under its −1.0472 rad
  json below = seedMove({{"limits", {{"position", true}}}});
  below["trajectory"]["start"][1] = -1.0472024;
  EXPECT_TRUE(test::refusedAt([&] { run(below); }, "/trajectory/optimize/limits", "reaches -1.047202 at t = 0 s against a limit of -1.0472"));
}

// Out of evaluations before any move kept the limits (the given one breaks them): a 422 that
// says the budget ran out, never a 200 with a move that breaks them (it was, at 60 to 250
// evaluations); with a budget that suffices, a move within them.
TEST(MotionDesignRequest, ABudgetTooSmallForTheLimitsSaysSo) {
  const json limits = {{"velocity", true}, {"generalized_force", {nullptr, 40, 20, nullptr, nullptr}}};
  const auto design = [&](int budget) {
    json r = seedMove({{"max_iterations", budget}, {"limits", limits}});
    r["payload"] = {{"link", "flange"}, {"mass", 2.6525}, {"com", {0, 0, 0}}};
    return run(r);
  };
  try {
    design(60);
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.code, "infeasible_limits");
    EXPECT_EQ(api::errorBody(e)["error"]["optimization"]["status"], "iteration_limit");
    EXPECT_NE(std::string(e.what()).find("stopped at max_iterations"), std::string::npos) << e.what();
  }
  const json o = design(400)["optimization"];
  EXPECT_EQ(o["status"], "converged");
  EXPECT_FALSE(o.contains("worst_violation")) << o.dump();
  EXPECT_NEAR(o["reduction_percent"].get<double>(), 2.04, 0.01);
}

// A given move that touches a speed limit (to rounding: 5.000000000000002 against 5) keeps it as
// the report judges: it is the answer when nothing better is found, not a 422.
TEST(MotionDesignRequest, AGivenMoveAtALimitIsAnAnswer) {
  for (int budget : {2, 3, 500}) {
    SCOPED_TRACE(budget);
    const json r = {{"model", "planar_2r"},
                    {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 1}, {"start", {0, 0}},
                                    {"goal", {2.6666666666666665, 0.5}}, {"samples", 5},
                                    {"optimize", {{"max_iterations", budget}, {"limits", {{"velocity", true}}}}}}}};
    const json o = run(r)["optimization"];
    EXPECT_FALSE(o.contains("worst_violation")) << o.dump();
    EXPECT_LE(o["objective_end"].get<double>(), o["objective_start"].get<double>());
  }
}

// A tiny move's best torque is not tiny: moving 1e-6 rad is designed as the move of 0 rad is.
TEST(MotionDesignRequest, ATinyMoveIsDesignedAsTheRestItNearlyIs) {
  const auto reduction = [](double goal) {
    const json r = {{"model", "planar_2r"},
                    {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 1}, {"start", {0.3, 0.2}},
                                    {"goal", {0.3, 0.2 + goal}}, {"samples", 5}, {"optimize", {{"objective", "torque"}}}}}};
    return run(r)["optimization"]["reduction_percent"].get<double>();
  };
  const double still = reduction(0), tiny = reduction(1e-6);
  EXPECT_GT(still, 50);  // the arm gives way to gravity and comes back: 61 %
  EXPECT_NEAR(tiny, still, 0.5);
}

// With no knots the objective is summed on pieces of a fifth of the move, as with the default
// 4: the reported value is the one the replay (4 knots, no iterations) gives (it was 7e-4 off),
// and the design of a move at rest returns it, not one a rounding worse.
TEST(MotionDesignRequest, TheReportedObjectiveIsTheReplaysWithAnyKnots) {
  const json designed = run(seedMove({{"knots", 0}}))["optimization"];
  json replay = {{"model", "fanuc_lrmate200ic5h"}, {"orders", {2}}, {"trajectory", designed["trajectory"]}};
  replay["trajectory"]["optimize"] = {{"max_iterations", 0}};
  const double again = run(replay)["optimization"]["objective_end"].get<double>();
  EXPECT_NEAR(again, designed["objective_end"].get<double>(), 1e-9 * again);
  json still = seedMove({{"objective", "energy_3"}});
  still["trajectory"]["goal"] = {0, 0, 0, 0, 0};
  const json rest = run(still)["optimization"];
  EXPECT_EQ(rest["objective_end"], rest["objective_start"]);
  EXPECT_EQ(rest["iterations"], 0);
}

// The largest tolerance still ends within the limits (SLSQP stopped by it outside them resumes).
TEST(MotionDesignRequest, ALooseToleranceStillMeetsTheLimits) {
  json r = seedMove({{"tolerance", 0.01}, {"limits", {{"velocity", true}, {"generalized_force", {nullptr, 40, 20, nullptr, nullptr}}}}});
  r["payload"] = {{"link", "flange"}, {"mass", 2.6525}, {"com", {0, 0, 0}}};
  const json o = run(r)["optimization"];
  EXPECT_FALSE(o.contains("worst_violation"));
  EXPECT_GT(o["reduction_percent"].get<double>(), 1.0);  // 2.04 %, as at the default tolerance
}

struct BadDesign {
  const char* name;
  json patch;  // merged into the request
  const char* field;
};

class MotionDesignErrors : public ::testing::TestWithParam<BadDesign> {};

TEST_P(MotionDesignErrors, NameTheField) {
  json request = seedMove({{"objective", "energy_2"}});
  request.merge_patch(GetParam().patch);
  EXPECT_TRUE(test::refusedAt([&] { run(request); }, GetParam().field));
}

const json kBezierKnots = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1};
const json kZero = {0, 0, 0, 0, 0};

INSTANTIATE_TEST_SUITE_P(
    Requests, MotionDesignErrors,
    ::testing::Values(
        BadDesign{"NegativeKnots", {{"trajectory", {{"optimize", {{"knots", -1}}}}}}, "/trajectory/optimize/knots"},
        BadDesign{"TooManyKnots", {{"trajectory", {{"optimize", {{"knots", 33}}}}}}, "/trajectory/optimize/knots"},
        BadDesign{"UnknownObjective", {{"trajectory", {{"optimize", {{"objective", "jerk"}}}}}}, "/trajectory/optimize/objective"},
        BadDesign{"LimitsOfTheWrongSize", {{"trajectory", {{"optimize", {{"limits", {{"generalized_force", {1, 2}}}}}}}}},
                  "/trajectory/optimize/limits/generalized_force"},
        BadDesign{"UnknownLimit", {{"trajectory", {{"optimize", {{"limits", {{"energy", {{"2", 1}}}}}}}}}}, "/trajectory/optimize/limits/energy"},
        BadDesign{"HoldAboveWhatTheMoveFixes", {{"trajectory", {{"optimize", {{"hold", 3}}}}}}, "/trajectory/optimize/hold"},
        BadDesign{"NoFreedom", {{"trajectory", {{"degree", 9}, {"optimize", {{"hold", 4}, {"knots", 0}}}}}}, "/trajectory/optimize/knots"},
        BadDesign{"NegativeIterations", {{"trajectory", {{"optimize", {{"max_iterations", -1}}}}}}, "/trajectory/optimize/max_iterations"},
        BadDesign{"ZeroTolerance", {{"trajectory", {{"optimize", {{"tolerance", 0}}}}}}, "/trajectory/optimize/tolerance"},
        BadDesign{"UnknownKey", {{"trajectory", {{"optimize", {{"method", "slsqp"}}}}}}, "/trajectory/optimize/method"},
        BadDesign{"WithDurationTuning", {{"tune_duration", {{"velocity", true}}}}, "/tune_duration"},
        BadDesign{"OnAState", {{"trajectory", {{"type", "state"}, {"q", {0, 0, 0, 0, 0}}, {"degree", nullptr}, {"duration", nullptr},
                                               {"start", nullptr}, {"goal", nullptr}, {"samples", nullptr}}}},
                  "/trajectory/optimize"},
        BadDesign{"BsplineDegree", {{"trajectory", {{"type", "bspline"}, {"degree", 4}, {"start", nullptr}, {"goal", nullptr},
                                                    {"duration", nullptr}}}},
                  "/trajectory/degree"},
        BadDesign{"BsplineNotClamped", {{"trajectory", {{"type", "bspline"}, {"knots", {0, 0, 0, 0, 0, 0.5, 1, 1, 1, 1, 1, 1}},
                                                        {"control_points", json::array({kZero, kZero, kZero, kZero, kZero, kZero})},
                                                        {"start", nullptr}, {"goal", nullptr}, {"duration", nullptr}}}},
                  "/trajectory/knots"},
        BadDesign{"BsplineFirstKnot", {{"trajectory", {{"type", "bspline"}, {"knots", {1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2}},
                                                       {"start", nullptr}, {"goal", nullptr}, {"duration", nullptr}}}},
                  "/trajectory/knots/0"},
        BadDesign{"BsplineWithAKink", {{"trajectory", {{"type", "bspline"}, {"knots", {0, 0, 0, 0, 0, 0, 0.5, 0.5, 0.5, 0.5, 0.5, 1, 1, 1, 1, 1, 1}},
                                                       {"control_points", json::array({kZero, kZero, kZero, kZero, kZero, kZero, kZero, kZero, kZero, kZero, kZero})},
                                                       {"start", nullptr}, {"goal", nullptr}, {"duration", nullptr}}}},
                  "/trajectory"},
        BadDesign{"BsplinePoints", {{"trajectory", {{"type", "bspline"}, {"knots", kBezierKnots},
                                                    {"control_points", json::array({json::array({0, 0, 0, 0, 0})})},
                                                    {"start", nullptr}, {"goal", nullptr}, {"duration", nullptr}}}},
                  "/trajectory/control_points"}),
    [](const ::testing::TestParamInfo<BadDesign>& info) { return info.param.name; });

TEST(MotionDesignRequest, ADesignTooLargeForMemoryIs413BeforeItRuns) {
  json request = {{"urdf", test::randomChainUrdf(60, 4)}, {"orders", {2}}};
  json start = json::array(), goal = json::array(), limits = json::array();
  for (int i = 0; i < 60; ++i) start.push_back(0), goal.push_back(i == 2 ? 0.1 : 0.5), limits.push_back(1000.0);
  request["trajectory"] = {{"type", "polynomial"}, {"degree", 5}, {"duration", 1.0}, {"start", start}, {"goal", goal},
                           {"optimize", {{"knots", 32}, {"limits", {{"velocity", true}, {"generalized_force", limits}, {"generalized_force_rate", limits}}}}}};
  try {
    run(request);
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 413) << e.what();
    EXPECT_EQ(e.code, "design_too_large");
    EXPECT_EQ(e.field, "/trajectory/optimize");
  }
}

// The CLI: a designed move on standard output, exit 2 and the field for bad input.
TEST(MotionDesignRequest, TheCliDesignsAndRefusesByExitStatus) {
  const std::string dir = test::scratchDirectory().string();
  const auto runCli = [&](const json& request, std::string& out) {
    const std::string in = dir + "/design_request.json", output = dir + "/design_response.json";
    std::ofstream(in) << request.dump();
    const int status = std::system((std::string(APPELL_BINARY) + " energy " + in + " > " + output + " 2>&1").c_str());
    std::ifstream file(output);
    out.assign(std::istreambuf_iterator<char>(file), {});
    return WEXITSTATUS(status);
  };
  std::string out;
  EXPECT_EQ(runCli({{"preset", "negrean2015_gentlest"}, {"orders", {2}}}, out), 0);
  const json response = json::parse(out);
  EXPECT_EQ(response["optimization"]["status"], "converged");
  EXPECT_EQ(response["optimization"]["trajectory"]["type"], "bspline");
  EXPECT_EQ(runCli(seedMove({{"knots", 40}}), out), 2);
  EXPECT_NE(out.find("/trajectory/optimize/knots"), std::string::npos) << out;
}

}  // namespace
}  // namespace appell
