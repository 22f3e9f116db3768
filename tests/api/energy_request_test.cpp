// The v1 energy contract: response keys and numbers, the user's joint order, and every
// bad request's error (code, status, field).
#include <gtest/gtest.h>

#include <cmath>

#include "api/energy_request.hpp"
#include "api/errors.hpp"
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
        BadRequest{"PayloadImpossibleInertia", [](json& r) { r["payload"] = {{"mass", 1}, {"inertia", {1, 0.1, 0.1, 0, 0, 0}}}; }, 422, "invalid_value", "/payload/inertia"},
        BadRequest{"UnknownBundledModel", [](json& r) { r.erase("urdf"); r["model"] = "no_such_robot"; }, 404, "unknown_model", "/model"},
        BadRequest{"Overflow", [](json& r) { r["trajectory"]["qd"] = {1e200}; }, 422, "non_finite_result", ""}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(EnergyRequest, RequestMustBeAnObject) {
  try {
    energyOf(json::array());
    FAIL();
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 400);
    EXPECT_EQ(e.field, "/");
  }
}

}  // namespace
}  // namespace appell
