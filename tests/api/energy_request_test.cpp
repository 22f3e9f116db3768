// The v1 energy contract: response keys and numbers, the user's joint order, and every
// bad request's error (code, status, field).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <set>

#include "api/energy_request.hpp"
#include "api/evaluation.hpp"
#include "api/errors.hpp"
#include "api/json_text.hpp"
#include "support/bundled_catalog.hpp"
#include "model/urdf_loader.hpp"
#include "support/checks.hpp"
#include "support/robots.hpp"

namespace appell {
namespace {

using nlohmann::json;

using test::bundledCatalog;
json energyOf(const json& request) { return api::energy(request, bundledCatalog()); }

const double kIzz = 0.7;
json pendulumRequest() {
  return {{"urdf", test::pendulumUrdf(2.0, 0.4, kIzz)},
          {"trajectory", {{"type", "state"}, {"q", {0.3}}, {"qd", {1.5}}, {"qdd", {-0.5}}, {"qddd", {2.0}}, {"qdddd", {0.7}}}}};
}

TEST(EnergyRequest, StateOfThePendulumGivesTheClosedForms) {
  const json r = energyOf(pendulumRequest());
  const double a = 1.5, b = -0.5, c = 2.0;
  EXPECT_EQ(r["joints"], json({"joint"}));
  EXPECT_EQ(r["links"], json({"arm"}));
  EXPECT_EQ(r["time"], json({0.0}));
  EXPECT_TRUE(test::relativelyNear(r["energy"]["0"][0].get<double>(), 0.5 * kIzz * a * a, 1e-12));
  EXPECT_TRUE(test::relativelyNear(r["energy"]["1"][0].get<double>(), 0.5 * kIzz * (b * b + std::pow(a, 4)), 1e-12));
  EXPECT_TRUE(test::relativelyNear(r["energy"]["2"][0].get<double>(),
                                   0.5 * kIzz * (c * c - 2 * std::pow(a, 3) * c + 9 * a * a * b * b + std::pow(a, 6)), 1e-12));
  EXPECT_TRUE(test::relativelyNear(r["energy_gradient"]["2"][0][0].get<double>(), kIzz * (c - a * a * a), 1e-12));
  EXPECT_TRUE(test::relativelyNear(r["generalized_force"]["0"][0][0].get<double>(), kIzz * b, 1e-12));
  EXPECT_TRUE(test::relativelyNear(r["generalized_force"]["1"][0][0].get<double>(), kIzz * c, 1e-12));
  EXPECT_TRUE(test::relativelyNear(r["generalized_force"]["2"][0][0].get<double>(), kIzz * 0.7, 1e-12));
  EXPECT_EQ(r["qdddd"], json({{0.7}}));
  EXPECT_EQ(r["units"]["energy"]["3"], "J/s^6");
  for (const char* key : {"energy_highest", "energy_by_link", "joint_types"}) EXPECT_TRUE(r.contains(key)) << key;
}

TEST(EnergyRequest, PolynomialSamplesSpanTheMove) {
  json request = pendulumRequest();
  request["trajectory"] = {{"type", "polynomial"}, {"degree", 7}, {"duration", 2.0}, {"start", {0.0}}, {"goal", {1.0}}, {"samples", 5}};
  request["orders"] = {2, 0};
  const json r = energyOf(request);
  EXPECT_EQ(r["time"], json({0.0, 0.5, 1.0, 1.5, 2.0}));
  EXPECT_EQ(r["q"].size(), 5u);
  EXPECT_NEAR(r["q"][4][0].get<double>(), 1.0, 1e-14);
  EXPECT_NEAR(r["q"][2][0].get<double>(), 0.5, 1e-14);
  EXPECT_FALSE(r["energy"].contains("1"));
  EXPECT_NEAR(r["energy"]["2"][0].get<double>(), 0.0, 1e-15);  // degree 7 starts with zero jerk
  EXPECT_GT(r["energy"]["2"][2].get<double>(), 0.0);
}

// The same two-joint chain written with its joints in two text orders: the response
// follows the text, so its vectors are permutations of each other.
TEST(EnergyRequest, VectorsFollowTheJointOrderOfTheUrdfText) {
  const std::string links = R"(
    <link name="base"/>
    <link name="upper"><inertial><mass value="2"/><origin xyz="0.2 0 0"/>
      <inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>
    <link name="lower"><inertial><mass value="1"/><origin xyz="0.1 0.05 0"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.015" ixy="0.001" ixz="0" iyz="0"/></inertial></link>)";
  const std::string shoulder = R"(<joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
      <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="3"/></joint>)";
  const std::string elbow = R"(<joint name="elbow" type="revolute"><parent link="upper"/><child link="lower"/>
      <origin xyz="0.4 0 0" rpy="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="3"/></joint>)";
  auto robot = [&](const std::string& joints) { return "<robot name=\"two\">" + links + joints + "</robot>"; };
  const json trajectory = {{"type", "state"}, {"q", {0.3, -0.8}}, {"qd", {1.0, 0.5}}, {"qdd", {-0.2, 0.9}}};
  const json inOrder = energyOf({{"urdf", robot(shoulder + elbow)}, {"trajectory", trajectory}});
  json swapped = trajectory;
  for (const char* key : {"q", "qd", "qdd"}) swapped[key] = {trajectory[key][1], trajectory[key][0]};
  const json reversed = energyOf({{"urdf", robot(elbow + shoulder)}, {"trajectory", swapped}});
  EXPECT_EQ(inOrder["joints"], json({"shoulder", "elbow"}));
  EXPECT_EQ(reversed["joints"], json({"elbow", "shoulder"}));
  for (const char* order : {"0", "1", "2"}) {
    const json& a = inOrder["generalized_force"][order][0];
    const json& b = reversed["generalized_force"][order][0];
    EXPECT_NEAR(a[0].get<double>(), b[1].get<double>(), 1e-12);
    EXPECT_NEAR(a[1].get<double>(), b[0].get<double>(), 1e-12);
  }
  EXPECT_NEAR(inOrder["energy"]["3"][0].get<double>(), reversed["energy"]["3"][0].get<double>(), 1e-9);
}

// A point payload m at distance r from the pendulum's axis adds m r² to its moment of inertia.
TEST(EnergyRequest, PayloadAddsToTheLinkItIsAttachedTo) {
  json request = pendulumRequest();
  request["payload"] = {{"link", "arm"}, {"mass", 1.5}, {"com", {0.0, 0.6, 0.1}}, {"inertia", {0.02, 0.01, 0.03, 0, 0, 0}}};
  const json r = energyOf(request);
  const double inertia = kIzz + 1.5 * 0.36 + 0.03;
  EXPECT_TRUE(test::relativelyNear(r["energy"]["0"][0].get<double>(), 0.5 * inertia * 1.5 * 1.5, 1e-12));
  EXPECT_TRUE(test::relativelyNear(r["generalized_force"]["0"][0][0].get<double>(), inertia * -0.5, 1e-12));
  request["payload"].erase("link");  // the default: the last link of the chain
  EXPECT_EQ(energyOf(request)["energy"], r["energy"]);
}

// A payload's inertia that no rigid body has is computed as given with a warning, as a link's
// is (strict_inertia refuses it: BadRequests): m r² is added all the same.
TEST(EnergyRequest, PayloadInertiaBreakingTheTriangleInequalityIsWarned) {
  json request = pendulumRequest();
  request["payload"] = {{"link", "arm"}, {"mass", 1.5}, {"com", {0.0, 0.6, 0.1}}, {"inertia", {0.1, 0.01, 0.03, 0, 0, 0}}};
  const json r = energyOf(request);
  EXPECT_TRUE(test::relativelyNear(r["energy"]["0"][0].get<double>(), 0.5 * (kIzz + 1.5 * 0.36 + 0.03) * 1.5 * 1.5, 1e-12));
  ASSERT_EQ(r["warnings"].size(), 1u) << r["warnings"];
  EXPECT_EQ(r["warnings"][0]["kind"], "inertia_not_physical");
  EXPECT_EQ(r["warnings"][0]["link"], "arm");
  EXPECT_NE(r["warnings"][0]["message"].get<std::string>().find("payload"), std::string::npos);
}

// Integers written as doubles (5.0, as clients that hold every number as a double send them)
// are integers, as JSON Schema counts them; 1.5 is not.
TEST(EnergyRequest, WholeNumbersWrittenAsDoublesAreIntegers) {
  json request = pendulumRequest();
  request["orders"] = {0, 1.0, 2.0};
  json integers = pendulumRequest();
  integers["orders"] = {0, 1, 2};
  EXPECT_EQ(energyOf(request)["energy"], energyOf(integers)["energy"]);
  // one that is not says what it was given
  request["orders"] = {0, 2.5};
  try {
    energyOf(request);
    ADD_FAILURE() << "2.5 taken as an order";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(std::string(e.what()), "/orders/1: expected an integer, got 2.5");
  }
}

// On a link fixed to the last body, the payload sits where that link's frame is.
TEST(EnergyRequest, PayloadOnAFixedLinkUsesItsPlacement) {
  json onTool = {{"urdf", test::sixAxisArmUrdf()},
                 {"trajectory", {{"type", "state"}, {"q", {0.1, 0.2, 0.3, 0.4, 0.5, 0.6}}, {"qd", {1, -1, 1, -1, 1, -1}}}},
                 {"payload", {{"link", "tool"}, {"mass", 2.0}}}};
  const json a = energyOf(onTool);
  const json plain = energyOf({{"urdf", onTool["urdf"]}, {"trajectory", onTool["trajectory"]}});
  EXPECT_GT(a["energy"]["0"][0].get<double>(), plain["energy"]["0"][0].get<double>() + 1e-3);
  // The same payload given on link_6 at the tool frame's origin.
  json onFlange = onTool;
  engine::Model arm = model::loadUrdf(test::sixAxisArmUrdf());
  for (const auto& f : arm.frames)
    if (f.name == "tool") {
      const Eigen::Vector3d p = f.placement.translation();
      onFlange["payload"] = {{"link", "link_6"}, {"mass", 2.0}, {"com", {p.x(), p.y(), p.z()}}};
    }
  const json b = energyOf(onFlange);
  EXPECT_TRUE(test::relativelyNear(a["energy"]["0"][0].get<double>(), b["energy"]["0"][0].get<double>(), 1e-12));
  EXPECT_TRUE(test::relativelyNear(a["generalized_force"]["0"][0][1].get<double>(),
                                   b["generalized_force"]["0"][0][1].get<double>(), 1e-12));
}

struct BadRequest {
  const char* name;
  std::function<void(json&)> edit;
  int status;
  const char* code;
  const char* field;
};
void PrintTo(const BadRequest& r, std::ostream* os) { *os << r.name; }

class BadRequests : public ::testing::TestWithParam<BadRequest> {};

TEST_P(BadRequests, AreRejectedWithTheFieldNamed) {
  json request = pendulumRequest();
  GetParam().edit(request);
  try {
    energyOf(request);
    FAIL() << "accepted";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, GetParam().status) << e.what();
    EXPECT_EQ(e.code, GetParam().code) << e.what();
    EXPECT_EQ(e.field, GetParam().field) << e.what();
    const json body = api::errorBody(e);
    EXPECT_EQ(body["error"]["field"], *GetParam().field ? json(GetParam().field) : json(nullptr));
    EXPECT_NE(body["error"]["message"].get<std::string>().find(GetParam().field), std::string::npos);
  }
}

json polynomial() { return {{"type", "polynomial"}, {"degree", 5}, {"duration", 1.0}, {"start", {0.0}}, {"goal", {1.0}}}; }

INSTANTIATE_TEST_SUITE_P(
    Contract, BadRequests,
    ::testing::Values(
        BadRequest{"NoRobot", [](json& r) { r.erase("urdf"); }, 400, "missing_field", "/model"},
        BadRequest{"TwoRobots", [](json& r) { r["model"] = "x.urdf"; }, 400, "missing_field", "/model"},
        BadRequest{"UnknownModel", [](json& r) { r.erase("urdf"); r["model"] = "/no/such/robot.urdf"; }, 404, "unknown_model", "/model"},
        BadRequest{"BadUrdf", [](json& r) { r["urdf"] = "<robot name='x'><link name='a'/></robot>"; }, 422, "invalid_urdf", "/urdf"},
        BadRequest{"UrdfNotText", [](json& r) { r["urdf"] = 3; }, 400, "invalid_field", "/urdf"},
        BadRequest{"NoTrajectory", [](json& r) { r.erase("trajectory"); }, 400, "missing_field", "/trajectory"},
        BadRequest{"UnknownType", [](json& r) { r["trajectory"]["type"] = "spline"; }, 422, "invalid_value", "/trajectory/type"},
        BadRequest{"WrongSize", [](json& r) { r["trajectory"]["qd"] = {1.0, 2.0}; }, 422, "invalid_value", "/trajectory/qd"},
        BadRequest{"StringForNumber", [](json& r) { r["trajectory"]["q"] = {"a"}; }, 400, "invalid_field", "/trajectory/q/0"},
        BadRequest{"Infinity", [](json& r) { r["trajectory"]["q"] = {INFINITY}; }, 422, "invalid_value", "/trajectory/q/0"},
        BadRequest{"NegativeDuration", [](json& r) { r["trajectory"] = polynomial(); r["trajectory"]["duration"] = -1; }, 422, "invalid_value", "/trajectory/duration"},
        BadRequest{"DegreeSix", [](json& r) { r["trajectory"] = polynomial(); r["trajectory"]["degree"] = 6; }, 422, "invalid_value", "/trajectory/degree"},
        BadRequest{"OneSample", [](json& r) { r["trajectory"] = polynomial(); r["trajectory"]["samples"] = 1; }, 422, "invalid_value", "/trajectory/samples"},
        BadRequest{"TooManySamples", [](json& r) { r["trajectory"] = polynomial(); r["trajectory"]["samples"] = 100001; }, 422, "invalid_value", "/trajectory/samples"},
        BadRequest{"OrderTooHigh", [](json& r) { r["orders"] = {1, 7}; }, 422, "invalid_value", "/orders/1"},
        BadRequest{"GravityShort", [](json& r) { r["gravity"] = {0, 0}; }, 422, "invalid_value", "/gravity"},
        BadRequest{"PayloadUnknownLink", [](json& r) { r["payload"] = {{"link", "nope"}, {"mass", 1}}; }, 422, "invalid_value", "/payload/link"},
        BadRequest{"PayloadOnTheBase", [](json& r) { r["payload"] = {{"link", "base"}, {"mass", 1}}; }, 422, "invalid_value", "/payload/link"},
        BadRequest{"PayloadNoMass", [](json& r) { r["payload"] = {{"link", "arm"}}; }, 400, "missing_field", "/payload/mass"},
        BadRequest{"PayloadNegativeMass", [](json& r) { r["payload"] = {{"mass", -1}}; }, 422, "invalid_value", "/payload/mass"},
        BadRequest{"PayloadImpossibleInertiaStrict", [](json& r) { r["payload"] = {{"mass", 1}, {"inertia", {1, 0.1, 0.1, 0, 0, 0}}}; r["strict_inertia"] = true; }, 422, "invalid_value", "/payload/inertia"},
        BadRequest{"PayloadMassOverflow", [](json& r) { r["payload"] = {{"mass", 1e308}}; }, 422, "non_finite_result", "/trajectory"},
        BadRequest{"FractionalInteger", [](json& r) { r["orders"] = {1.5}; }, 400, "invalid_field", "/orders/0"},
        BadRequest{"UnknownBundledModel", [](json& r) { r.erase("urdf"); r["model"] = "no_such_robot"; }, 404, "unknown_model", "/model"},
        BadRequest{"Overflow", [](json& r) { r["trajectory"]["qd"] = {1e200}; }, 422, "non_finite_result", "/trajectory"},
        BadRequest{"GravityOverflow", [](json& r) { r["gravity"] = {0, 0, -1e308}; }, 422, "non_finite_result", "/gravity"},
        BadRequest{"SensorPointOverflow", [](json& r) { r["sensor"] = {{"link", "arm"}, {"point", {1e308, 0, 0}}, {"axis", {1, 0, 0}}}; }, 422, "non_finite_result", "/sensor/point"},
        BadRequest{"MeasuredValuesOverflow", [](json& r) {
          r["trajectory"] = {{"type", "polynomial"}, {"degree", 5}, {"duration", 1.0}, {"start", {0}}, {"goal", {1}}, {"samples", 5}};
          r["sensor"] = {{"link", "arm"}, {"point", {0, 0, 0}}, {"axis", {0, 0, 1}}, {"measured", {{"times", {0, 0.1, 0.2}}, {"values", {2e300, 1, 2}}}}};
        }, 422, "non_finite_result", "/sensor/measured"},
        BadRequest{"OutputsNotAnArray", [](json& r) { r["outputs"] = "energy"; }, 400, "invalid_field", "/outputs"},
        BadRequest{"OutputsAnObject", [](json& r) { r["outputs"] = {{"energy", true}}; }, 400, "invalid_field", "/outputs"},
        BadRequest{"OutputNotAString", [](json& r) { r["outputs"] = {"energy", 3}; }, 400, "invalid_field", "/outputs/1"},
        BadRequest{"OutputUnknown", [](json& r) { r["outputs"] = {"energy", "torque"}; }, 422, "invalid_value", "/outputs/1"},
        BadRequest{"OutputListedTwice", [](json& r) { r["outputs"] = {"energy", "q", "energy"}; }, 422, "invalid_value", "/outputs/2"},
        BadRequest{"OutputAboveTheOrders", [](json& r) { r["outputs"] = {"q5"}; }, 422, "invalid_value", "/outputs/0"},
        BadRequest{"OutputAlwaysPresent", [](json& r) { r["outputs"] = {"time"}; }, 422, "invalid_value", "/outputs/0"},
        BadRequest{"PrecisionZero", [](json& r) { r["precision"] = 0; }, 422, "invalid_value", "/precision"},
        BadRequest{"PrecisionEighteen", [](json& r) { r["precision"] = 18; }, 422, "invalid_value", "/precision"},
        BadRequest{"PrecisionNegative", [](json& r) { r["precision"] = -3; }, 422, "invalid_value", "/precision"},
        BadRequest{"PrecisionHuge", [](json& r) { r["precision"] = 1'000'000'000'000LL; }, 422, "invalid_value", "/precision"},
        BadRequest{"PrecisionFraction", [](json& r) { r["precision"] = 2.5; }, 400, "invalid_field", "/precision"},
        BadRequest{"PrecisionText", [](json& r) { r["precision"] = "3"; }, 400, "invalid_field", "/precision"},
        BadRequest{"UnknownKey", [](json& r) { r["ouputs"] = {"energy"}; }, 400, "unknown_field", "/ouputs"},
        BadRequest{"UnknownTrajectoryKey", [](json& r) { r["trajectory"]["columns"] = {{"time", "t"}}; }, 400, "unknown_field", "/trajectory/columns"},
        BadRequest{"StateWithSamples", [](json& r) { r["trajectory"]["samples"] = 5; }, 400, "unknown_field", "/trajectory/samples"},
        BadRequest{"DegreeFiveWithJerk", [](json& r) { r["trajectory"] = polynomial(); r["trajectory"]["goal_qddd"] = {1.0}; }, 422, "invalid_value", "/trajectory/goal_qddd"},
        BadRequest{"UnknownPayloadKey", [](json& r) { r["payload"] = {{"mass", 1}, {"centre", {0, 0, 0}}}; }, 400, "unknown_field", "/payload/centre"},
        BadRequest{"UnknownSensorKey", [](json& r) { r["sensor"] = {{"link", "arm"}, {"point", {0, 0, 0}}, {"axis", {0, 0, 1}}, {"axes", 1}}; }, 400, "unknown_field", "/sensor/axes"},
        BadRequest{"UnknownMeasuredKey", [](json& r) { r["sensor"] = {{"link", "arm"}, {"point", {0, 0, 0}}, {"axis", {0, 0, 1}}, {"measured", {{"csv", "0,1\n1,2\n2,3\n"}, {"unit", "g"}}}}; }, 400, "unknown_field", "/sensor/measured/unit"},
        BadRequest{"MeasuredCsvTextInAColumnUsed", [](json& r) { r["sensor"] = {{"link", "arm"}, {"point", {0, 0, 0}}, {"axis", {0, 0, 1}}, {"measured", {{"csv", "t,frame,val\n0,a,1\n1,a,n/a\n2,a,3\n"}, {"columns", {{"time", "t"}, {"value", "val"}}}}}}; }, 422, "invalid_value", "/sensor/measured/csv"},
        // unsorted measured times once gave a wrong best shift, silently
        BadRequest{"MeasuredTimesNotIncreasing", [](json& r) { r["sensor"] = {{"link", "arm"}, {"point", {0, 0, 0}}, {"axis", {0, 0, 1}}, {"measured", {{"times", {0, 0.2, 0.1, 0.3}}, {"values", {1, 2, 3, 4}}}}}; }, 422, "invalid_value", "/sensor/measured/times/2"},
        BadRequest{"MeasuredCsvTimesRepeated", [](json& r) { r["sensor"] = {{"link", "arm"}, {"point", {0, 0, 0}}, {"axis", {0, 0, 1}}, {"measured", {{"csv", "0,1\n0.1,2\n0.1,5\n0.2,3\n"}}}}; }, 422, "invalid_value", "/sensor/measured/csv/2"},
        BadRequest{"MeasuredCsvOfThreeColumns", [](json& r) { r["sensor"] = {{"link", "arm"}, {"point", {0, 0, 0}}, {"axis", {0, 0, 1}}, {"measured", {{"csv", "0,1\n1,2,5\n2,3\n"}}}}; }, 422, "invalid_value", "/sensor/measured/csv"},
        BadRequest{"UnknownTuningKey", [](json& r) { r["trajectory"] = polynomial(); r["tune_duration"] = {{"velocity", true}, {"speed", 2}}; }, 400, "unknown_field", "/tune_duration/speed"},
        BadRequest{"AtTimesGoingBack", [](json& r) { r["trajectory"] = polynomial(); r["trajectory"]["at"] = {0.1, 0.5, 0.3}; }, 422, "invalid_value", "/trajectory/at/2"},
        BadRequest{"TuningAtExplicitTimes", [](json& r) { r["trajectory"] = polynomial(); r["trajectory"]["at"] = {0.5}; r["tune_duration"] = {{"velocity", true}}; }, 422, "invalid_value", "/tune_duration"},
        BadRequest{"TuningATypeThatIsNotText", [](json& r) { r["trajectory"]["type"] = 3; r["tune_duration"] = {{"velocity", true}}; }, 400, "invalid_field", "/trajectory/type"},
        BadRequest{"TuningAState", [](json& r) { r["tune_duration"] = {{"velocity", true}}; }, 422, "invalid_value", "/tune_duration"}),
    [](const auto& info) { return std::string(info.param.name); });

// A position a move reaches within rounding of its limit is not a limit warning; beyond it is.
TEST(EnergyRequest, RoundingAtALimitIsNoWarning) {
  const auto warningsAt = [](double quill) {
    return energyOf({{"model", "scara"}, {"trajectory", {{"type", "state"}, {"q", {0.1, 0.2, quill, 0.3}}}}})["warnings"];
  };
  EXPECT_EQ(warningsAt(-9.1e-20).size(), 0u);  // the waypoint spline's start, once warned about
  const json beyond = warningsAt(-1e-6);
  ASSERT_EQ(beyond.size(), 1u);
  EXPECT_EQ(beyond[0]["kind"], "position_limit");
  EXPECT_EQ(beyond[0]["joint"], "joint_3");
  // a message tells the value from the limit: 0.200001 and 0.2 are both 0.2 at 4 digits
  const json above = warningsAt(0.200001);
  ASSERT_EQ(above.size(), 1u);
  EXPECT_EQ(above[0]["message"].get<std::string>().rfind("joint_3: position 0.200001 m exceeds its limit 0.2 m", 0), 0u) << above[0]["message"];
}

// The budget is checked before anything is computed, on the text and on the series held.
TEST(EnergyRequest, ResponsesAboveTheBudgetAre413BeforeAnyWork) {
  api::EnergyLimits limits;
  limits.maxResponseBytes = 1'000'000;
  json request = pendulumRequest();
  request["trajectory"] = {{"type", "polynomial"}, {"degree", 5}, {"duration", 1.0}, {"start", {0.0}}, {"goal", {1.0}},
                           {"samples", 5000}};  // 25 numbers a sample: about 3 MB of text
  try {
    api::energy(request, bundledCatalog(), limits);
    ADD_FAILURE() << "accepted";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 413);
    EXPECT_EQ(e.code, "response_too_large");
    EXPECT_EQ(e.field, "/trajectory/samples");
    EXPECT_NE(std::string(e.what()).find("\"outputs\""), std::string::npos) << e.what();
  }
  // Fewer outputs and digits fit; the series held (8 bytes a number, all of them) still count.
  request["outputs"] = {"energy"};
  request["precision"] = 6;
  EXPECT_EQ(api::energy(request, bundledCatalog(), limits)["time"].size(), 5000u);
  request["trajectory"]["samples"] = 100'000;  // 2.1 MB of text, 20 MB of series
  EXPECT_THROW(api::energy(request, bundledCatalog(), limits), api::ApiError);
}

// A typo never falls back to a default: the key is named, with the one it resembles.
TEST(EnergyRequest, UnknownKeysSuggestTheNearestKnownOne) {
  const auto messageOf = [](const json& request) {
    try {
      energyOf(request);
    } catch (const api::ApiError& e) {
      EXPECT_EQ(e.code, "unknown_field") << e.what();
      return std::string(e.what());
    }
    ADD_FAILURE() << request.dump();
    return std::string();
  };
  json request = pendulumRequest();
  request["ouputs"] = {"energy"};
  EXPECT_NE(messageOf(request).find("did you mean \"outputs\"?"), std::string::npos);
  request = pendulumRequest();
  request["optimise"] = true;
  const std::string far = messageOf(request);
  EXPECT_EQ(far.find("did you mean"), std::string::npos) << far;
  EXPECT_NE(far.find("expected: preset, model,"), std::string::npos) << far;
  request = pendulumRequest();
  request["trajectory"]["qdd "] = {1.0};
  EXPECT_NE(messageOf(request).find("did you mean \"qdd\"?"), std::string::npos);
  request = pendulumRequest();
  request["a/b~c"] = 1;  // the pointer escapes '/' and '~' (RFC 6901)
  try {
    energyOf(request);
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, "/a~1b~0c");
  }
}

TEST(EnergyRequest, RequestMustBeAnObject) {
  try {
    energyOf(json::array());
    FAIL();
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 400);
    EXPECT_EQ(e.field, "/");
  }
}

// --- outputs, precision, and the response as text ----------------------------------------

json textOf(const json& request) { return json::parse(api::energyResponseText(request, bundledCatalog())); }

// The path of the first place where `a` and `b` differ, "" if none: the same types, keys and
// array lengths, doubles equal bit for bit (so 0.0 and -0.0 differ). An integer may be signed
// in one and unsigned in the other (a tree holds an int, its text reads back unsigned).
std::string firstDifference(const json& a, const json& b, const std::string& path = "") {
  const bool bothIntegers = a.is_number_integer() && b.is_number_integer();
  if (a.type() != b.type() && !bothIntegers) return path + " (" + a.type_name() + " vs " + b.type_name() + ")";
  if (a.is_number_float()) {
    const double x = a.get<double>(), y = b.get<double>();
    return std::bit_cast<std::uint64_t>(x) == std::bit_cast<std::uint64_t>(y) ? "" : path + " (" + a.dump() + " vs " + b.dump() + ")";
  }
  if (a.is_object()) {
    if (a.size() != b.size()) return path + " (" + std::to_string(a.size()) + " vs " + std::to_string(b.size()) + " keys)";
    for (const auto& [key, value] : a.items()) {
      if (!b.contains(key)) return path + "/" + key + " (missing)";
      if (std::string d = firstDifference(value, b[key], path + "/" + key); !d.empty()) return d;
    }
    return "";
  }
  if (a.is_array()) {
    if (a.size() != b.size()) return path + " (" + std::to_string(a.size()) + " vs " + std::to_string(b.size()) + " items)";
    for (std::size_t i = 0; i < a.size(); ++i)
      if (std::string d = firstDifference(a[i], b[i], path + "/" + std::to_string(i)); !d.empty()) return d;
    return "";
  }
  return a == b ? "" : path + " (" + a.dump() + " vs " + b.dump() + ")";
}

json fanucRequest(int samples) { return {{"preset", "negrean2015"}, {"trajectory", {{"samples", samples}}}}; }

// A samples trajectory (a fit), a sensor and orders up to 5 (q5, q6): every optional key.
json measuredArmRequest() {
  json times = json::array(), positions = json::array();
  for (int i = 0; i < 40; ++i) {
    const double t = 0.025 * i;
    times.push_back(t);
    positions.push_back({std::sin(t), 0.5 * t * t, -0.3 * t, std::cos(2 * t), 0.1 * t, 0.2});
  }
  return {{"urdf", test::sixAxisArmUrdf()},
          {"orders", {0, 2, 5}},
          {"trajectory", {{"type", "samples"}, {"times", times}, {"positions", positions}, {"samples", 17}}},
          {"sensor", {{"link", "link_6"}, {"point", {0, 0, 0.05}}, {"axis", {0, 0, 1}}}}};
}

std::set<std::string> keysOf(const json& object) {
  std::set<std::string> keys;
  for (const auto& [key, value] : object.items()) keys.insert(key);
  return keys;
}

const std::set<std::string> kAlwaysPresent = {"joints", "joint_types", "links", "mimic", "time", "summary", "warnings", "units"};

TEST(EnergyResponseText, ParsesToTheDocumentBitForBit) {
  json tuned = fanucRequest(31);
  tuned["tune_duration"] = {{"velocity", true}};
  json zeroVelocity = pendulumRequest();
  zeroVelocity["trajectory"]["qd"] = {-0.0};
  for (const json& request : {pendulumRequest(), zeroVelocity, fanucRequest(201), tuned, measuredArmRequest()}) {
    const std::string text = api::energyResponseText(request, bundledCatalog());
    const json document = energyOf(request);
    EXPECT_EQ(firstDifference(json::parse(text), document), "") << request.dump().substr(0, 200);
    // The same text as dumping the document, up to how a double is spelled.
    EXPECT_EQ(json::parse(text).dump(), document.dump());
  }
  const json measured = energyOf(measuredArmRequest());
  for (const char* key : {"fit", "sensor", "q5", "q6"}) EXPECT_TRUE(measured.contains(key)) << key;
  EXPECT_FALSE(measured.contains("q7"));
  EXPECT_TRUE(energyOf(tuned).contains("tuning"));
}

// Pieces written on two threads, of any size, join to the one text: every boundary (inside a
// series, between series, in the literal text) falls somewhere in these.
TEST(EnergyResponseText, PiecesOfAnySizeJoinToTheText) {
  json rounded = fanucRequest(201);
  rounded["precision"] = 5;
  for (const json& request : {fanucRequest(201), rounded}) {
    const auto evaluation =
        std::make_shared<const api::EnergyEvaluation>(api::evaluateEnergy(api::readEnergyRequest(request, bundledCatalog())));
    const std::string text = api::energyText(*evaluation);
    ASSERT_GT(text.size(), 100'000u);
    for (const std::size_t pieceBytes : {std::size_t{1}, std::size_t{333}, std::size_t{4096}, std::size_t{65'536}}) {
      api::EnergyTextStream stream(evaluation, pieceBytes);
      std::string joined, piece;
      int pieces = 0;
      for (; stream.next(piece); piece.clear(), ++pieces) {
        ASSERT_FALSE(piece.empty());
        joined += piece;
      }
      EXPECT_EQ(joined, text) << pieceBytes << " bytes a piece";
      EXPECT_GT(pieces, static_cast<int>(text.size() / (4 * pieceBytes + 200))) << pieceBytes;
      EXPECT_FALSE(stream.next(piece));
    }
    api::EnergyTextStream abandoned(evaluation, 4096);  // one piece taken, one being written: the destructor waits
    std::string first;
    ASSERT_TRUE(abandoned.next(first));
    EXPECT_EQ(first, text.substr(0, first.size()));
  }
}

TEST(EnergyResponseText, WithoutOutputsEverySeriesIsSent) {
  const json r = textOf(fanucRequest(5));
  std::set<std::string> expected = kAlwaysPresent;
  for (const std::string& key : api::seriesKeys(3)) expected.insert(key);
  EXPECT_EQ(keysOf(r), expected);
  EXPECT_EQ(api::seriesKeys(3), (std::vector<std::string>{"q", "qd", "qdd", "qddd", "qdddd", "energy", "energy_highest",
                                                         "energy_by_link", "energy_gradient", "generalized_force"}));
  EXPECT_EQ(api::seriesKeys(5).at(6), "q6");
}

TEST(EnergyResponseText, OutputsChooseTheSeriesAndTheSummaryStaysWhole) {
  const json full = textOf(fanucRequest(41));
  json request = fanucRequest(41);
  request["outputs"] = {"generalized_force", "qd", "energy"};
  const json some = textOf(request);
  std::set<std::string> expected = kAlwaysPresent;
  expected.insert({"generalized_force", "qd", "energy"});
  EXPECT_EQ(keysOf(some), expected);
  EXPECT_EQ(firstDifference(some, energyOf(request)), "");
  for (const char* key : {"generalized_force", "qd", "energy", "time", "summary", "warnings", "units", "joints"})
    EXPECT_EQ(firstDifference(some[key], full[key]), "") << key;
  // The speed warning of the seed's move comes from qd; it stays when qd is not sent.
  request["outputs"] = {"energy_by_link"};
  const json byLink = textOf(request);
  EXPECT_EQ(keysOf(byLink), [] { auto k = kAlwaysPresent; k.insert("energy_by_link"); return k; }());
  ASSERT_EQ(byLink["warnings"].size(), 1u);
  EXPECT_EQ(byLink["warnings"][0]["kind"], "velocity_limit");
  EXPECT_EQ(byLink["warnings"][0]["message"], "joint_3: speed 7.263 rad/s exceeds its limit 6.981 rad/s at t = 0.4055 s");
  EXPECT_EQ(byLink["summary"], full["summary"]);
  EXPECT_EQ(byLink["energy_by_link"]["3"][20], full["energy_by_link"]["3"][20]);
  // None: only the keys that are always present.
  request["outputs"] = json::array();
  EXPECT_EQ(keysOf(textOf(request)), kAlwaysPresent);
  // A preset's request is patched like any other key; higher orders open q5 and above.
  request["orders"] = {4};
  request["outputs"] = {"q5", "energy_gradient"};
  const json high = textOf(request);
  EXPECT_TRUE(high.contains("q5"));
  EXPECT_EQ(keysOf(high["energy_gradient"]), std::set<std::string>{"4"});
}

TEST(EnergyResponseText, AnUnknownOutputNamesTheValidOnes) {
  json request = fanucRequest(3);
  request["outputs"] = {"q", "torques"};
  try {
    textOf(request);
    FAIL() << "accepted";
  } catch (const api::ApiError& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.field, "/outputs/1");
    for (const std::string& key : api::seriesKeys(3)) EXPECT_NE(message.find(key), std::string::npos) << key << ": " << message;
    EXPECT_NE(message.find("\"torques\""), std::string::npos) << message;
  }
  request["outputs"] = {"energy", "time"};
  try {
    textOf(request);
    FAIL() << "accepted";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, "/outputs/1");
    EXPECT_NE(std::string(e.what()).find("time is always in the response"), std::string::npos) << e.what();
  }
}

// Each number of the series under each top-level key, as the text spells it.
class SeriesNumbers : public nlohmann::json_sax<json> {
 public:
  std::map<std::string, std::vector<std::string>> spelled;  // top-level key -> numbers, in order
  int integers = 0;                                         // numbers written without '.' or exponent

  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return count(); }
  bool number_unsigned(number_unsigned_t) override { return count(); }
  bool number_float(number_float_t, const string_t& text) override {
    if (depth_ >= 2) spelled[key_].push_back(text);
    return true;
  }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return ++depth_, true; }
  bool key(string_t& key) override {
    if (depth_ == 1) key_ = key;
    return true;
  }
  bool end_object() override { return --depth_, true; }
  bool start_array(std::size_t) override { return ++depth_, true; }
  bool end_array() override { return --depth_, true; }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override { return false; }

 private:
  bool count() {
    if (depth_ >= 2 && key_ != "summary" && key_ != "warnings" && key_ != "fit" && key_ != "tuning") ++integers;
    return true;
  }
  int depth_ = 0;
  std::string key_;
};

SeriesNumbers numbersOf(const std::string& text) {
  SeriesNumbers numbers;
  EXPECT_TRUE(json::sax_parse(text, &numbers));
  return numbers;
}

// Significant digits of a JSON number as spelled: its mantissa without sign, point, leading and trailing zeros.
int significantDigits(const std::string& number) {
  std::string digits;
  for (char c : number.substr(0, number.find_first_of("eE")))
    if (std::isdigit(static_cast<unsigned char>(c))) digits += c;
  const std::size_t first = digits.find_first_not_of('0');
  if (first == std::string::npos) return 1;
  return static_cast<int>(digits.find_last_not_of('0') - first + 1);
}

TEST(EnergyResponseText, PrecisionRoundsTheSeriesAndNothingElse) {
  const std::string fullText = api::energyResponseText(fanucRequest(101), bundledCatalog());
  json request = fanucRequest(101);
  request["precision"] = 3;
  const std::string roundedText = api::energyResponseText(request, bundledCatalog());
  EXPECT_LT(roundedText.size(), fullText.size() * 3 / 4);
  const SeriesNumbers full = numbersOf(fullText), rounded = numbersOf(roundedText);
  EXPECT_EQ(full.integers, 0);
  EXPECT_EQ(rounded.integers, 0);
  int longer = 0, changed = 0;
  for (const std::string& key : api::seriesKeys(3)) {
    const auto& a = full.spelled.at(key);
    const auto& b = rounded.spelled.at(key);
    ASSERT_EQ(a.size(), b.size()) << key;
    ASSERT_GT(a.size(), 100u) << key;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const double exact = std::stod(a[i]), near = std::stod(b[i]);
      EXPECT_LE(significantDigits(b[i]), 3) << key << " " << b[i];
      EXPECT_LE(std::abs(near - exact), 5e-3 * std::abs(exact)) << key << " " << a[i] << " -> " << b[i];
      longer += significantDigits(a[i]) > 3;
      changed += near != exact;
    }
  }
  EXPECT_GT(longer, 1000);  // the check above had something to round
  EXPECT_GT(changed, 1000);
  // time, summary and warnings keep every digit.
  const json f = json::parse(fullText), r = json::parse(roundedText);
  for (const char* key : {"time", "summary", "warnings"}) EXPECT_EQ(firstDifference(r[key], f[key]), "") << key;
  // The document holds the same rounded numbers.
  EXPECT_EQ(firstDifference(r, energyOf(request)), "");
  EXPECT_NEAR(r["energy"]["2"][50].get<double>(), 1.1e5, 0.03 * 1.1e5);
}

TEST(EnergyResponseText, SeventeenDigitsReadBackExactlyAndOneDigitIsOne) {
  const json full = textOf(fanucRequest(21));
  json request = fanucRequest(21);
  request["precision"] = 17;
  EXPECT_EQ(firstDifference(textOf(request), full), "");
  request["precision"] = 1;
  const std::string oneDigit = api::energyResponseText(request, bundledCatalog());
  for (const auto& [key, numbers] : numbersOf(oneDigit).spelled) {
    if (key == "time" || key == "summary" || key == "warnings") continue;
    for (const std::string& number : numbers) EXPECT_EQ(significantDigits(number), 1) << key << " " << number;
  }
  // E^(2) at mid-move: 1.099e5 J/s⁴ -> 1e5.
  EXPECT_EQ(json::parse(oneDigit)["energy"]["2"][10].get<double>(), 1e5);
}

TEST(JsonText, NumbersReadAsDoublesWithTheDigitsAsked) {
  const auto spelled = [](double value, int digits) {
    std::string out;
    api::appendJsonNumber(out, value, digits);
    return out;
  };
  EXPECT_EQ(spelled(2.0, api::kShortestDigits), "2.0");
  EXPECT_EQ(spelled(-0.0, api::kShortestDigits), "-0.0");
  EXPECT_EQ(spelled(0.1, api::kShortestDigits), "0.1");
  EXPECT_EQ(spelled(1e300, api::kShortestDigits), "1e+300");
  EXPECT_EQ(spelled(NAN, api::kShortestDigits), "null");
  EXPECT_EQ(spelled(109876.54321, 3), "1.1e+05");
  EXPECT_EQ(spelled(123.456, 3), "123.0");
  EXPECT_EQ(spelled(-0.000123456, 2), "-0.00012");
  EXPECT_EQ(spelled(100.0, 3), "100.0");
  EXPECT_EQ(api::roundedJsonNumber(109876.54321, 3), 1.1e5);
  EXPECT_EQ(api::roundedJsonNumber(0.1 + 0.2, api::kShortestDigits), 0.1 + 0.2);
  for (double x : {0.1 + 0.2, std::nextafter(1.0, 2.0), 6.02214076e23, -4.9e-324, 1.7976931348623157e308})
    EXPECT_EQ(json::parse(spelled(x, api::kShortestDigits)).get<double>(), x) << x;
  // rounding that would reach past the largest double (2e+308 reads as infinity) keeps every digit
  EXPECT_EQ(spelled(1.7976931348623157e308, 1), "1.7976931348623157e+308");
  EXPECT_EQ(spelled(-1.5e308, 1), "-1.5e+308");
  EXPECT_EQ(spelled(1.2e308, 1), "1e+308");
  EXPECT_EQ(api::roundedJsonNumber(1.7976931348623157e308, 2), 1.7976931348623157e308);
}

// A client that has gone stops the evaluation between blocks of samples.
TEST(EnergyRequest, StopsWhenTheClientHasGone) {
  const api::EnergyRequest request =
      api::readEnergyRequest(json{{"preset", "negrean2015"}, {"trajectory", {{"samples", 10'001}}}}, bundledCatalog());
  std::atomic<int> asked = 0;  // asked by both halves of the series
  try {
    api::evaluateEnergy(request, [&asked] { return ++asked >= 2; });
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 499);
    EXPECT_EQ(e.code, "client_gone");
  }
  EXPECT_EQ(asked, 2);
  EXPECT_EQ(api::evaluateEnergy(request, [] { return false; }).time.size(), 10'001u);
}

// A long series is computed in two halves at once; each sample has the bits of a pass over
// a part of the times that starts at a multiple of kLanes (the engine's groups are the same),
// the mass matrix and the equations' other terms too.
TEST(EnergyRequest, ALongSeriesHasTheBitsOfPassesOverItsParts) {
  const api::EnergyRequest request =
      api::readEnergyRequest(json{{"preset", "negrean2015"}, {"trajectory", {{"samples", 2'050}}}}, bundledCatalog());
  const int maxOrder = request.orders.back();
  engine::EvaluatorOptions withMass;
  withMass.massMatrix = true;
  const auto seriesOf = [&](std::size_t from, std::size_t to) {
    api::SampledTrajectory part = request.trajectory;
    part.time.assign(request.trajectory.time.begin() + static_cast<std::ptrdiff_t>(from),
                     request.trajectory.time.begin() + static_cast<std::ptrdiff_t>(to));
    engine::Evaluator evaluator(*request.model, maxOrder, api::kForceOrder, withMass);
    return api::evaluateSeries(*request.model, part, evaluator, maxOrder);
  };
  const std::size_t count = request.trajectory.time.size(), cut = 128 * engine::kLanes;
  const api::Series whole = seriesOf(0, count), first = seriesOf(0, cut), rest = seriesOf(cut, count);
  // w's rows are samples: those of a, then those of b.
  const auto expectParts = [&](const auto& w, const auto& a, const auto& b, const char* name) {
    ASSERT_EQ(static_cast<std::size_t>(w.rows()), count) << name;
    const auto rows = static_cast<Eigen::Index>(cut);
    for (Eigen::Index j = 0; j < w.rows(); ++j)
      for (Eigen::Index c = 0; c < w.cols(); ++c) {
        const double expected = j < rows ? a(j, c) : b(j - rows, c);
        ASSERT_EQ(std::bit_cast<std::uint64_t>(w(j, c)), std::bit_cast<std::uint64_t>(expected))
            << name << " sample " << j << " column " << c;
      }
  };
  for (std::size_t k = 0; k < whole.motion.size(); ++k) expectParts(whole.motion[k], first.motion[k], rest.motion[k], "q^(k)");
  for (int p = 0; p <= maxOrder; ++p) {
    expectParts(whole.energy[p], first.energy[p], rest.energy[p], "energy");
    expectParts(whole.highest[p], first.highest[p], rest.highest[p], "energy_highest");
    expectParts(whole.byLink[p], first.byLink[p], rest.byLink[p], "energy_by_link");
    expectParts(whole.gradient[p], first.gradient[p], rest.gradient[p], "energy_gradient");
    expectParts(whole.equationTerms[p], first.equationTerms[p], rest.equationTerms[p], "equation_terms");
  }
  for (int k = 0; k <= api::kForceOrder; ++k) expectParts(whole.force[k], first.force[k], rest.force[k], "generalized_force");
  expectParts(whole.massMatrix.transpose(), first.massMatrix.transpose(), rest.massMatrix.transpose(), "mass_matrix");
  EXPECT_GT(whole.energy[1].tail(static_cast<Eigen::Index>(count - cut)).maxCoeff(), 1.0);  // the second part moves
}

// The doubles of a CBOR typed array (RFC 8746 tag 86: float64, little endian).
std::vector<double> float64s(const json& value) {
  EXPECT_TRUE(value.is_binary());
  EXPECT_EQ(value.get_binary().subtype(), 86);
  const auto& bytes = value.get_binary();
  std::vector<double> out(bytes.size() / 8);
  std::memcpy(out.data(), bytes.data(), out.size() * 8);
  return out;
}

// CBOR holds the same document, every series one typed array sample by sample.
TEST(EnergyRequest, CborIsTheSameDocumentWithTypedArrays) {
  json request = {{"preset", "negrean2015"}, {"trajectory", {{"samples", 7}}}};
  request["outputs"] = {"q", "energy", "generalized_force", "mass_matrix"};
  const api::EnergyEvaluation evaluation = api::evaluateEnergy(api::readEnergyRequest(request, bundledCatalog()));
  const json expected = api::energyDocument(evaluation);
  const json cbor = json::from_cbor(api::energyCbor(evaluation, std::size_t(1) << 30), true, true, json::cbor_tag_handler_t::store);
  EXPECT_EQ(cbor["summary"], expected["summary"]);
  EXPECT_EQ(cbor["joints"], expected["joints"]);
  EXPECT_TRUE(cbor["units"]["encoding"].is_string());
  EXPECT_EQ(float64s(cbor["time"]), expected["time"].get<std::vector<double>>());
  EXPECT_EQ(float64s(cbor["energy"]["2"]), expected["energy"]["2"].get<std::vector<double>>());
  std::vector<double> q, force, mass;
  for (const json& sample : expected["q"]) for (const json& x : sample) q.push_back(x);
  for (const json& sample : expected["generalized_force"]["1"]) for (const json& x : sample) force.push_back(x);
  for (const json& sample : expected["mass_matrix"]) for (const json& row : sample) for (const json& x : row) mass.push_back(x);
  EXPECT_EQ(float64s(cbor["q"]), q);
  EXPECT_EQ(float64s(cbor["generalized_force"]["1"]), force);
  EXPECT_EQ(float64s(cbor["mass_matrix"]), mass);
  EXPECT_EQ(mass.size(), 7u * 25u);
  // Every typed array's bytes start at a multiple of 8 in the answer, short or long (4-byte lengths).
  for (const int samples : {7, 33, 9'000}) {
    request["trajectory"]["samples"] = samples;
    request["outputs"] = {"q", "qd", "energy", "energy_by_link", "generalized_force", "mass_matrix"};
    const std::string answer =
        api::energyCbor(api::evaluateEnergy(api::readEnergyRequest(request, bundledCatalog())), std::size_t(1) << 30);
    const json decoded = json::from_cbor(answer, true, true, json::cbor_tag_handler_t::store);
    int arrays = 0;
    const auto check = [&](const auto& self, const json& node, const std::string& at) -> void {
      if (node.is_object())
        for (const auto& [key, member] : node.items()) self(self, member, at + "/" + key);
      if (!node.is_binary()) return;
      ++arrays;
      const auto& bytes = node.get_binary();
      const auto found = std::search(answer.begin(), answer.end(), bytes.begin(), bytes.end(),
                                     [](char a, std::uint8_t b) { return static_cast<std::uint8_t>(a) == b; });
      ASSERT_NE(found, answer.end()) << at;
      EXPECT_EQ((found - answer.begin()) % 8, 0) << at << " at " << samples << " samples";
    };
    check(check, decoded, "");
    EXPECT_EQ(arrays, 1 + 2 + 4 + 4 + 3 + 1) << samples;
    EXPECT_EQ(decoded["energy"]["3"].get_binary().size(), samples * 8u);
  }
  try {
    api::energyCbor(evaluation, 1000);
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 413);
  }
}

}  // namespace
}  // namespace appell
