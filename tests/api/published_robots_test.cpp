// Robots as ROS description packages publish them: mimic joints, inertias that no rigid body
// has, sub-chains and locked joints, tags for other tools. Each is checked against the same
// robot written out without the feature (every joint independent, or at rest), and the
// mimic chain against Orocos KDL's RNE.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include "api/energy_request.hpp"
#include "api/errors.hpp"
#include "api/model_document.hpp"
#include "model/urdf_loader.hpp"
#include "support/api_checks.hpp"
#include "support/bundled_catalog.hpp"
#include "support/checks.hpp"
#include "support/kdl_reference.hpp"
#include "support/robots.hpp"

namespace appell {
namespace {

using nlohmann::json;
using test::relativelyNear;

constexpr int kStateOrders = 5;  // q … qdddd

// A one-sample request at the state qk (coordinates × q, qd, qdd, qddd, qdddd), orders 0..3.
json stateRequest(const std::string& urdf, const Eigen::MatrixXd& qk, json extra = json::object()) {
  json trajectory = {{"type", "state"}};
  const char* keys[kStateOrders] = {"q", "qd", "qdd", "qddd", "qdddd"};
  for (int k = 0; k < kStateOrders; ++k) trajectory[keys[k]] = std::vector<double>(qk.col(k).begin(), qk.col(k).end());
  json request = {{"urdf", urdf}, {"orders", {0, 1, 2, 3}}, {"trajectory", trajectory}};
  request.merge_patch(extra);
  return request;
}

api::EnergyEvaluation evaluate(const json& request) {
  return api::evaluateEnergy(api::readEnergyRequest(request, test::bundledCatalog()));
}

json document(const json& request) { return api::energy(request, test::bundledCatalog()); }

// Dependent coordinates as a linear map: q = M u + offset, q^(k) = M u^(k).
struct Mimic {
  Eigen::MatrixXd map;
  Eigen::VectorXd offset;
  Eigen::MatrixXd expand(const Eigen::MatrixXd& uk) const {
    Eigen::MatrixXd qk = map * uk;
    qk.col(0) += offset;
    return qk;
  }
};

// Every series of the mimic robot equals the independent robot's at the dependent state,
// forces and gradients folded back by virtual work: Q_u = Mᵀ Q_q.
void expectFoldedEqual(const api::Series& mimic, const api::Series& expanded, const Mimic& m) {
  for (int p = 0; p <= 3; ++p) {
    EXPECT_TRUE(relativelyNear(mimic.energy[p], expanded.energy[p], 1e-12)) << "E^(" << p << ")";
    EXPECT_TRUE(relativelyNear(mimic.byLink[p], expanded.byLink[p], 1e-12)) << "by link, order " << p;
    EXPECT_TRUE(relativelyNear(mimic.gradient[p], expanded.gradient[p] * m.map, 1e-12)) << "gradient " << p;
  }
  for (int k = 0; k <= 2; ++k)
    EXPECT_TRUE(relativelyNear(mimic.force[k], expanded.force[k] * m.map, 1e-12)) << "d^" << k << "Q/dt^" << k;
}

TEST(MimicJoints, AGripperEqualsItsIndependentRobotFoldedByVirtualWork) {
  // u = (joint_1, joint_2, joint_3, grip); finger_a = grip, finger_b = −grip + 0.01.
  Mimic m{Eigen::MatrixXd::Zero(6, 4), Eigen::VectorXd::Zero(6)};
  m.map.topRows(4).setIdentity();
  m.map(4, 3) = 1;
  m.map(5, 3) = -1;
  m.offset(5) = 0.01;
  std::mt19937 rng(3);
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::MatrixXd uk = test::randomState(4, kStateOrders - 1, rng, 1.0);
    const api::EnergyEvaluation mimic = evaluate(stateRequest(test::gripperUrdf(true), uk));
    const api::EnergyEvaluation expanded = evaluate(stateRequest(test::gripperUrdf(false), m.expand(uk)));
    expectFoldedEqual(mimic.series, expanded.series, m);
  }
  const json response = document(stateRequest(test::gripperUrdf(true), Eigen::MatrixXd::Zero(4, kStateOrders)));
  EXPECT_EQ(response["joints"], json({"joint_1", "joint_2", "joint_3", "grip"}));
  EXPECT_EQ(response["links"], json({"link_1", "link_2", "link_3", "slider", "finger_a", "finger_b"}));
  EXPECT_EQ(response["mimic"], json::parse(R"([
      {"joint": "finger_a_joint", "leader": "grip", "multiplier": 1.0, "offset": 0.0},
      {"joint": "finger_b_joint", "leader": "grip", "multiplier": -1.0, "offset": 0.01}])"));
  EXPECT_EQ(response["q"][0].size(), 4u);
  EXPECT_EQ(response["generalized_force"]["0"][0].size(), 4u);
}

TEST(MimicJoints, AChainOfTwoMimicsResolvesToTheFirstLeaderAndMatchesKdl) {
  // u = (j1, j2, j5); j3 = 0.5 j2 + 0.1, j4 = −2 j3 + 0.3 = −j2 + 0.1.
  Mimic m{Eigen::MatrixXd::Zero(5, 3), Eigen::VectorXd::Zero(5)};
  m.map(0, 0) = 1;
  m.map(1, 1) = 1;
  m.map(2, 1) = 0.5;
  m.map(3, 1) = -1;
  m.map(4, 2) = 1;
  m.offset << 0, 0, 0.1, 0.1, 0;
  const Eigen::Vector3d gravity(0.3, -1.1, -9.7);
  const json tilted = {{"gravity", {gravity.x(), gravity.y(), gravity.z()}}};
  std::mt19937 rng(5);
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::MatrixXd uk = test::randomState(3, kStateOrders - 1, rng, 1.0);
    const Eigen::MatrixXd qk = m.expand(uk);
    const api::EnergyEvaluation mimic = evaluate(stateRequest(test::mimicChainUrdf(true), uk, tilted));
    const api::EnergyEvaluation expanded = evaluate(stateRequest(test::mimicChainUrdf(false), qk, tilted));
    expectFoldedEqual(mimic.series, expanded.series, m);
    // KDL reads no <mimic>: its RNE on the chain at the dependent state, folded the same way.
    const test::KdlTorques kdl =
        test::kdlInverseDynamics(test::mimicChainUrdf(false), "base", "l5", qk.col(0), qk.col(1), qk.col(2), gravity);
    const Eigen::VectorXd folded = m.map.transpose() * kdl.tau;
    EXPECT_TRUE(relativelyNear(Eigen::VectorXd(mimic.series.force[0].row(0).transpose()), folded, 1e-10));
  }
  const json response = document(stateRequest(test::mimicChainUrdf(true), Eigen::MatrixXd::Zero(3, kStateOrders)));
  EXPECT_EQ(response["joints"], json({"j1", "j2", "j5"}));
  ASSERT_EQ(response["mimic"].size(), 2u);
  EXPECT_EQ(response["mimic"][1]["joint"], "j4");
  EXPECT_EQ(response["mimic"][1]["leader"], "j2");
  EXPECT_DOUBLE_EQ(response["mimic"][1]["multiplier"].get<double>(), -1.0);
  EXPECT_NEAR(response["mimic"][1]["offset"].get<double>(), 0.1, 1e-15);
}

// The model document (GET /api/v1/models/{id}) of an added robot: the coordinates as `joints`,
// the followers in full under `mimic`, which the browser's kinematics poses them by.
TEST(MimicJoints, TheModelDocumentListsTheCoordinatesAndTheFollowers) {
  model::ModelCatalog catalog(APPELL_SOURCE_DIR "/models");
  const std::string path = test::writeTempUrdf(test::gripperUrdf(true), "gripper_document");
  catalog.addRobot("gripper", path);
  const json document = api::modelDocument(catalog, "gripper");
  EXPECT_EQ(document["dof"], 4);
  ASSERT_EQ(document["joints"].size(), 4u);
  EXPECT_EQ(document["joints"][3]["name"], "grip");
  ASSERT_EQ(document["mimic"].size(), 2u);
  EXPECT_EQ(document["mimic"][1]["name"], "finger_b_joint");
  EXPECT_EQ(document["mimic"][1]["leader"], "grip");
  EXPECT_EQ(document["mimic"][1]["multiplier"], -1.0);
  EXPECT_EQ(document["mimic"][1]["type"], "prismatic");
  EXPECT_EQ(document["mimic"][1]["link"], "finger_b");
  EXPECT_THROW(catalog.addRobot("gripper", path), model::ModelError);  // the id is taken
  std::remove(path.c_str());
}

std::string loadError(const std::string& urdf, const model::LoadOptions& options = {}) {
  try {
    model::loadUrdf(urdf, options);
  } catch (const model::ModelError& e) {
    return e.what();
  }
  return "(loaded)";
}

// The chain j1..j5 with j3's <mimic> replaced by `tag`.
std::string withMimicOfJ3(const std::string& tag) {
  return std::regex_replace(test::mimicChainUrdf(false), std::regex("(<joint name=\"j3\"[^]*?)(</joint>)"), "$1" + tag + "$2");
}

TEST(MimicJoints, AnUnknownOrFixedLeaderOrACycleIsAnErrorThatNamesTheJoint) {
  EXPECT_NE(loadError(withMimicOfJ3(R"(<mimic joint="j9"/>)")).find("joint 'j3': mimics 'j9', which does not exist"),
            std::string::npos);
  std::string cycle = withMimicOfJ3(R"(<mimic joint="j4"/>)");
  cycle = std::regex_replace(cycle, std::regex("(<joint name=\"j4\"[^]*?)(</joint>)"), R"($1<mimic joint="j3"/>$2)");
  EXPECT_NE(loadError(cycle).find("its mimic chain is a cycle"), std::string::npos) << loadError(cycle);
  const std::string fixedLeader = test::gripperUrdf(false).replace(test::gripperUrdf(false).find("</robot>"), 8, R"(
  <link name="extra"/>
  <joint name="extra_joint" type="revolute"><parent link="palm"/><child link="extra"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="palm_joint"/></joint>
</robot>)");
  EXPECT_NE(loadError(fixedLeader).find("joint 'extra_joint': mimics 'palm_joint', which is fixed"), std::string::npos)
      << loadError(fixedLeader);
}

TEST(MimicJoints, ALockedLeaderHoldsItsFollowers) {
  // grip locked at 0.02: the fingers at 0.02 and −0.01, the arm's forces those of the
  // independent robot with the hand at rest there.
  std::mt19937 rng(9);
  Eigen::MatrixXd uk = test::randomState(3, kStateOrders - 1, rng, 1.0);
  Eigen::MatrixXd qk = Eigen::MatrixXd::Zero(6, kStateOrders);
  qk.topRows(3) = uk;
  qk(3, 0) = 0.02, qk(4, 0) = 0.02, qk(5, 0) = -0.01;
  const api::EnergyEvaluation locked = evaluate(stateRequest(test::gripperUrdf(true), uk, {{"locked", {{"grip", 0.02}}}}));
  const api::EnergyEvaluation free = evaluate(stateRequest(test::gripperUrdf(false), qk));
  for (int p = 0; p <= 3; ++p) EXPECT_TRUE(relativelyNear(locked.series.energy[p], free.series.energy[p], 1e-12));
  for (int k = 0; k <= 2; ++k)
    EXPECT_TRUE(relativelyNear(locked.series.force[k], Eigen::MatrixXd(free.series.force[k].leftCols(3)), 1e-12));
}

// A mimic joint is held to its own limits: j4 = −j2 + 0.1 moves as fast as j2, and j3 = 0.5 j2
// + 0.1 half as fast. Tuning the duration for speed finds the mimic joint that binds.
TEST(MimicJoints, MimicJointsAreHeldToTheirOwnLimits) {
  std::string urdf = test::mimicChainUrdf(true);
  // j4's speed limit 1 rad/s (the others 3): it binds a move of j2 by 1 rad at T = 15/8 · 1 / 1.
  const std::size_t j4 = urdf.find("<joint name=\"j4\"");
  const std::size_t velocity = urdf.find("velocity=\"3\"", j4);
  urdf.replace(velocity, 12, "velocity=\"1\"");
  json request = {{"urdf", urdf},
                  {"orders", {0}},
                  {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"start", {0, 0, 0}}, {"goal", {0, 1, 0}}, {"samples", 101}}},
                  {"tune_duration", {{"velocity", true}}}};
  const json tuned = document(request);
  EXPECT_EQ(tuned["tuning"]["binding"]["joint"], "j4") << tuned["tuning"].dump();
  EXPECT_NEAR(tuned["time"].back().get<double>(), 15.0 / 8.0, 1e-3);
  request.erase("tune_duration");
  request["trajectory"]["duration"] = 1.0;
  const json fast = document(request);
  ASSERT_FALSE(fast["warnings"].empty());
  EXPECT_EQ(fast["warnings"][0]["joint"], "j4");
  EXPECT_EQ(fast["warnings"][0]["kind"], "velocity_limit");
  EXPECT_NEAR(fast["warnings"][0]["value"].get<double>(), 15.0 / 8.0, 1e-9);  // |−1| · peak speed of j2
}

// j4 mimics j3 which mimics j2: locking j3 holds j4 at −2 · value + 0.3 (not j2's chain).
TEST(MimicJoints, LockingAJointInsideAMimicChainHoldsTheJointsBelowIt) {
  std::mt19937 rng(15);
  const Eigen::MatrixXd uk = test::randomState(2, kStateOrders - 1, rng, 1.0);  // j1, j2 (j5 locked too)
  const api::EnergyEvaluation locked =
      evaluate(stateRequest(test::mimicChainUrdf(true), uk, {{"locked", {{"j3", 0.4}, {"j5", -0.2}}}}));
  Eigen::MatrixXd qk = Eigen::MatrixXd::Zero(5, kStateOrders);
  qk.topRows(2) = uk;
  qk(2, 0) = 0.4, qk(3, 0) = -2 * 0.4 + 0.3, qk(4, 0) = -0.2;
  const api::EnergyEvaluation free = evaluate(stateRequest(test::mimicChainUrdf(false), qk));
  for (int p = 0; p <= 3; ++p) EXPECT_TRUE(relativelyNear(locked.series.energy[p], free.series.energy[p], 1e-12));
  for (int k = 0; k <= 2; ++k)
    EXPECT_TRUE(relativelyNear(locked.series.force[k], Eigen::MatrixXd(free.series.force[k].leftCols(2)), 1e-12));
  EXPECT_TRUE(document(stateRequest(test::mimicChainUrdf(true), uk, {{"locked", {{"j3", 0.4}, {"j5", -0.2}}}}))["mimic"].empty());
}

// A mimic joint that does not follow, said: one locked by name while its leader moves, and one a
// chain moves whose leader it does not; a chain of followers alone moves nothing.
TEST(MimicJoints, AFollowerThatIsHeldInsteadOfFollowingIsAWarning) {
  const auto heldJoints = [](const json& response) {
    std::vector<std::string> joints;
    for (const json& w : response["warnings"])
      if (w["kind"] == "mimic_held") joints.push_back(w["joint"]);
    return joints;
  };
  const Eigen::MatrixXd arm = Eigen::MatrixXd::Zero(4, kStateOrders);
  const json lockedFinger = document(stateRequest(test::gripperUrdf(true), arm, {{"locked", {{"finger_a_joint", 0.01}}}}));
  EXPECT_EQ(heldJoints(lockedFinger), std::vector<std::string>{"finger_a_joint"});
  EXPECT_EQ(lockedFinger["joints"].size(), 4u);  // the arm's three and grip; finger_b still follows grip
  const json lockedLeader = document(stateRequest(test::gripperUrdf(true), Eigen::MatrixXd::Zero(3, kStateOrders), {{"locked", {{"grip", 0.01}}}}));
  EXPECT_TRUE(heldJoints(lockedLeader).empty()) << lockedLeader["warnings"];
  // j3 = 0.5 j2 + 0.1 and j4 = −2 j3 + 0.3 on a chain from l2: j2 is not on it
  const json chain = document(stateRequest(test::mimicChainUrdf(true), Eigen::MatrixXd::Zero(1, kStateOrders),
                                           {{"chain", {{"root", "l2"}, {"tip", "l5"}}}}));
  EXPECT_EQ(heldJoints(chain), (std::vector<std::string>{"j3", "j4"}));
  EXPECT_EQ(chain["joints"].get<std::vector<std::string>>(), std::vector<std::string>{"j5"});
  try {
    document(stateRequest(test::mimicChainUrdf(true), Eigen::MatrixXd::Zero(1, kStateOrders), {{"chain", {{"root", "l2"}, {"tip", "l4"}}}}));
    ADD_FAILURE() << "a chain of followers accepted";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, "/chain");
    EXPECT_NE(std::string(e.what()).find("no joint between 'l2' and 'l4' moves"), std::string::npos) << e.what();
  }
  try {
    document(stateRequest(test::mimicChainUrdf(true), Eigen::MatrixXd::Zero(1, kStateOrders), {{"chain", {{"root", "l2"}, {"tip", "l2"}}}}));
    ADD_FAILURE() << "a chain from a link to itself accepted";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, "/chain/tip");
  }
}

// A message that gives a mimic joint too (a JointTrajectory of every joint, a gripper's driver's
// JointState): the mimic decides, and values it contradicts are said, with by how much.
TEST(MimicJoints, MessageValuesAMimicContradictsAreAWarning) {
  const auto point = [](double grip, double fingerB, int second) {
    return json{{"positions", {0.1, 0.2, 0.3, grip, grip, fingerB}}, {"time_from_start", {{"sec", second}, {"nanosec", 0}}}};
  };
  const auto mismatches = [&](double fingerBAtTheEnd) {
    const json message = {{"joint_names", {"joint_1", "joint_2", "joint_3", "grip", "finger_a_joint", "finger_b_joint"}},
                          {"points", {point(0, 0.01, 0), point(0.03, fingerBAtTheEnd, 1)}}};
    const json response = document({{"urdf", test::gripperUrdf(true)}, {"trajectory", {{"type", "joint_trajectory"}, {"message", message}}}});
    std::vector<std::pair<std::string, double>> out;
    for (const json& w : response["warnings"])
      if (w["kind"] == "mimic_values_ignored") out.emplace_back(w["joint"], w["difference"]);
    return out;
  };
  EXPECT_TRUE(mismatches(-0.03 + 0.01).empty());  // finger_b = −grip + 0.01
  const auto contradicted = mismatches(0.0);
  ASSERT_EQ(contradicted.size(), 1u);
  EXPECT_EQ(contradicted[0].first, "finger_b_joint");
  EXPECT_NEAR(contradicted[0].second, 0.02, 1e-15);
}

// ---------------------------------------------------------------------------------------
// Inertias as real descriptions carry them.

// ROS-Industrial's support packages (KUKA's, ABB's) carry no <inertial>: their zeros are said, a
// joint that moves no mass (a finger without one) is named, and motion design refuses to minimise
// what is 0 for every move.
TEST(ImperfectInertias, LinksWithoutMassAreSaidAndNoMassIsNothingToMinimise) {
  const std::string bare = R"(<robot name="bare"><link name="base"/><link name="upper"/><link name="lower"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="100" velocity="3"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="lower"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="100" velocity="3"/></joint></robot>)";
  Eigen::MatrixXd qk = Eigen::MatrixXd::Constant(2, kStateOrders, 0.4);
  const json none = document(stateRequest(bare, qk));
  ASSERT_EQ(none["warnings"].size(), 1u) << none["warnings"];
  EXPECT_EQ(none["warnings"][0]["kind"], "no_mass");
  EXPECT_EQ(none["energy"]["1"][0], 0.0);
  // a payload gives it mass: no warning, and the elbow moves it
  const json loaded = document(stateRequest(bare, qk, {{"payload", {{"link", "lower"}, {"mass", 2.0}}}}));
  EXPECT_TRUE(loaded["warnings"].empty()) << loaded["warnings"];
  EXPECT_GT(loaded["energy"]["1"][0].get<double>(), 0);
  // the lower link alone without mass: the elbow moves none
  std::string upperOnly = bare;
  upperOnly.replace(upperOnly.find(R"(<link name="upper"/>)"), 20,
                    R"(<link name="upper"><inertial><mass value="2"/><origin xyz="0 0 0.1"/>)" + std::string(R"(<inertia ixx="0.1" iyy="0.1" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>)"));
  const json elbow = document(stateRequest(upperOnly, qk));
  ASSERT_EQ(elbow["warnings"].size(), 1u) << elbow["warnings"];
  EXPECT_EQ(elbow["warnings"][0]["kind"], "joint_moves_no_mass");
  EXPECT_EQ(elbow["warnings"][0]["joint"], "elbow");
  EXPECT_EQ(elbow["generalized_force"]["0"][0][1], 0.0);
  const json design = {{"urdf", bare},
                       {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 1.0}, {"start", {0, 0}}, {"goal", {1, 0.5}},
                                       {"samples", 11}, {"optimize", json::object()}}}};
  EXPECT_TRUE(test::refusedAt([&] { document(design); }, "/trajectory/optimize/objective"));
}

// A rotor modelled as a link of mass 0 with an inertia (as descriptions of motors' rotors and CAD
// exports with their mass left at 0 give one), on a vertical axis: kept, as KDL and Pinocchio
// keep it, and warned of. With I_zz = 1 at q̇ = 1, q̈ = 2, q⃛ = 3: E^(0) = ½ I q̇² = 0.5,
// E^(1) = ½ I (q̈² + q̇⁴) = 2.5 (ẍ = α × x + ω × (ω × x) in the plane of the rotor), Q = I q̈ = 2
// and dQ/dt = I q⃛ = 3; it used to be 0 throughout.
TEST(ImperfectInertias, ARotorWithoutMassKeepsItsInertia) {
  const std::string rotor = R"(<robot name="rotor"><link name="base"/>
  <link name="rotor"><inertial><mass value="0"/><inertia ixx="0.5" iyy="0.5" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="spin" type="continuous"><parent link="base"/><child link="rotor"/><axis xyz="0 0 1"/></joint></robot>)";
  Eigen::MatrixXd qk(1, kStateOrders);
  qk << 0.3, 1, 2, 3, 4;
  const json r = document(stateRequest(rotor, qk));
  EXPECT_NEAR(r["energy"]["0"][0].get<double>(), 0.5, 1e-15);
  EXPECT_NEAR(r["energy"]["1"][0].get<double>(), 2.5, 1e-14);
  EXPECT_NEAR(r["generalized_force"]["0"][0][0].get<double>(), 2, 1e-14);
  EXPECT_NEAR(r["generalized_force"]["1"][0][0].get<double>(), 3, 1e-14);
  ASSERT_EQ(r["warnings"].size(), 1u) << r["warnings"];
  EXPECT_EQ(r["warnings"][0]["kind"], "inertia_not_physical");
  EXPECT_NE(r["warnings"][0]["message"].get<std::string>().find("an inertia without mass"), std::string::npos);
  // KDL keeps it too: its RNE gives the same torque
  const test::KdlTorques kdl = test::kdlInverseDynamics(rotor, "base", "rotor", qk.col(0), qk.col(1), qk.col(2), {0, 0, -9.81});
  EXPECT_NEAR(kdl.tau(0), 2, 1e-14);
  // strict_inertia refuses it, as every inertia no rigid body has
  EXPECT_TRUE(test::refusedAt([&] { document(stateRequest(rotor, qk, {{"strict_inertia", true}})); }, "/strict_inertia"));
  // the same as a link of a millionth of a gram: the same numbers, not a jump at mass 0
  std::string light = rotor;
  light.replace(light.find(R"(<mass value="0"/>)"), 17, R"(<mass value="1e-9"/>)");
  EXPECT_NEAR(document(stateRequest(light, qk))["energy"]["1"][0].get<double>(), 2.5, 1e-12);
}

std::string armWithInertias(const std::string& first, const std::string& second) {
  return R"(<robot name="imperfect"><link name="base"/>
  <link name="upper"><inertial><mass value="2"/><origin xyz="0 0 0.1"/>)" + first + R"(</inertial></link>
  <link name="lower"><inertial><mass value="1.5"/><origin xyz="0.1 0 0"/>)" + second + R"(</inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="100" velocity="3"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="lower"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="100" velocity="3"/></joint></robot>)";
}

// Izz = 0.5 > Ixx + Iyy = 0.2, as PR2 and TALOS links have; and a massive link with no inertia.
const std::string kTriangleBroken = R"(<inertia ixx="0.1" iyy="0.1" izz="0.5" ixy="0" ixz="0" iyz="0"/>)";
const std::string kZero = R"(<inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>)";

TEST(ImperfectInertias, AreComputedAsGivenWithAWarningPerLink) {
  Eigen::MatrixXd qk = Eigen::MatrixXd::Zero(2, kStateOrders);
  qk.col(0) << 0.3, -0.5;
  qk.col(1) << 1.0, 0.5;
  qk.col(2) << -0.7, 2.0;
  const json response = document(stateRequest(armWithInertias(kTriangleBroken, kZero), qk));
  ASSERT_EQ(response["warnings"].size(), 2u) << response["warnings"].dump();
  EXPECT_EQ(response["warnings"][0]["kind"], "inertia_not_physical");
  EXPECT_EQ(response["warnings"][0]["link"], "upper");
  EXPECT_EQ(response["warnings"][0]["principal_moments"], json({0.1, 0.1, 0.5}));
  EXPECT_NE(response["warnings"][0]["message"].get<std::string>().find("triangle inequality"), std::string::npos);
  EXPECT_EQ(response["warnings"][1]["link"], "lower");
  EXPECT_NE(response["warnings"][1]["message"].get<std::string>().find("zero with a mass of 1.5 kg"), std::string::npos);
  // As given: the kinetic energy of the two planar links, in closed form (both axes y):
  // upper: ½ (m r² + Iyy) q̇1², r = 0.1; lower: a point mass at 0.1 along its x axis, 0.3 above the elbow.
  const double q2 = qk(1, 0), w1 = qk(0, 1), w2 = w1 + qk(1, 1);
  // Lower's centre: elbow at (0, 0, 0.3) in upper, then 0.1 along the lower's x axis.
  // Both axes are y, so its speed² = w1² |e|² + w2² |c|² + 2 w1 w2 e·c with e = (0, 0, 0.3) and
  // c = R_y(q2) (0.1, 0, 0) = 0.1 (cos q2, 0, −sin q2) in the upper link's frame.
  const double e = 0.3, c = 0.1;
  const double speed2 = w1 * w1 * e * e + w2 * w2 * c * c - 2 * w1 * w2 * e * c * std::sin(q2);
  const double kinetic = 0.5 * (2 * 0.01 + 0.1) * w1 * w1 + 0.5 * 1.5 * speed2;
  EXPECT_NEAR(response["energy"]["0"][0].get<double>(), kinetic, 1e-12 * kinetic);
}

TEST(ImperfectInertias, StrictInertiaMakesThemTheErrorTheyAre) {
  const json request = stateRequest(armWithInertias(kTriangleBroken, kZero), Eigen::MatrixXd::Zero(2, kStateOrders),
                                    {{"strict_inertia", true}});
  try {
    document(request);
    ADD_FAILURE() << "expected a 422";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 422);
    EXPECT_EQ(e.field, "/strict_inertia");
    EXPECT_NE(std::string(e.what()).find("link 'upper'"), std::string::npos) << e.what();
  }
  // A massive link with no inertia alone on its body, its centre off the joint and turned:
  // refused by name (merged, rounding gave it a 1e-17 inertia that passed).
  std::string turned = armWithInertias(R"(<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>)", kZero);
  turned.replace(turned.find(R"(<origin xyz="0.1 0 0"/>)"), 23, R"(<origin xyz="0.123 0.456 0.789" rpy="0.3 0.2 0.1"/>)");
  turned.replace(turned.find(R"(<origin xyz="0 0 0.3"/>)"), 23, R"(<origin xyz="0 0 0.3" rpy="0.4 -0.2 0.7"/>)");
  try {
    document(stateRequest(turned, Eigen::MatrixXd::Zero(2, kStateOrders), {{"strict_inertia", true}}));
    ADD_FAILURE() << "expected a 422";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, "/strict_inertia");
    EXPECT_NE(std::string(e.what()).find("link 'lower': inertia is zero with a mass of 1.5 kg"), std::string::npos) << e.what();
  }
  // What never moves, or merges into a body that is physical, is no body of its own: the frames
  // onshape-to-robot adds (SO-101's baseframe on the base, gripperframe on the last link: 1e-9
  // kg and no inertia) pass strict_inertia, and only warn without it.
  const std::string good = R"(<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>)";
  std::string framed = armWithInertias(good, good);
  const std::string dummy = R"(<inertial><mass value="1e-9"/>)" + kZero + "</inertial>";
  framed.insert(framed.find("<joint "), R"(<link name="baseframe">)" + dummy + R"(</link><link name="gripperframe">)" + dummy +
                                            R"(</link><joint name="b" type="fixed"><parent link="base"/><child link="baseframe"/></joint>
  <joint name="g" type="fixed"><parent link="lower"/><child link="gripperframe"/><origin xyz="0.2 0 0"/></joint>)");
  const json strict = document(stateRequest(framed, Eigen::MatrixXd::Zero(2, kStateOrders), {{"strict_inertia", true}}));
  ASSERT_EQ(strict["warnings"].size(), 1u) << strict["warnings"];
  EXPECT_EQ(strict["warnings"][0]["link"], "gripperframe");
  EXPECT_EQ(document(stateRequest(framed, Eigen::MatrixXd::Zero(2, kStateOrders)))["warnings"], strict["warnings"]);
  // Negative principal moments stay errors, strict or not.
  const std::string negative = R"(<inertia ixx="1" iyy="1" izz="1" ixy="2" ixz="0" iyz="0"/>)";
  EXPECT_NE(loadError(armWithInertias(negative, kZero)).find("not positive semidefinite"), std::string::npos);
}

// CAD exporters write zeros where a limit is not known (SolidWorks' exporter: lower = upper = 0,
// velocity = 0): read as no limit, with a warning that names them, so that a move
// is not warned against a range of width 0, and speed limits and duration tuning ignore them.
TEST(ExportedLimits, ZerosAreNoLimitWithAWarning) {
  std::string exported = armWithInertias(kTriangleBroken, kTriangleBroken);
  const std::string limit = R"(<limit lower="-2" upper="2" effort="100" velocity="3"/>)";
  exported.replace(exported.find(limit), limit.size(), R"(<limit lower="0" upper="0" effort="0" velocity="0"/>)");
  const engine::Model model = model::loadUrdf(exported);
  EXPECT_TRUE(std::isinf(model.limits[0].lower) && std::isinf(model.limits[0].upper));
  EXPECT_TRUE(std::isinf(model.limits[0].velocity));
  EXPECT_EQ(model.limits[1].velocity, 3);
  // Another range of width zero pins the joint on purpose: kept.
  std::string pinned = exported;
  pinned.replace(pinned.find(R"(lower="0" upper="0")"), 19, R"(lower="0.5" upper="0.5")");
  EXPECT_EQ(model::loadUrdf(pinned).limits[0].lower, 0.5);
  json request = {{"urdf", exported},
                  {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"start", {0, 0}}, {"goal", {1, 1}}, {"duration", 1}, {"samples", 11}}}};
  const json response = document(request);
  std::vector<std::string> kinds;
  for (const json& w : response["warnings"]) kinds.push_back(w["kind"]);
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), "limit_placeholder"), 1) << response["warnings"];
  EXPECT_EQ(std::count(kinds.begin(), kinds.end(), "position_limit"), 0) << response["warnings"];
  const auto placeholder = std::find(kinds.begin(), kinds.end(), "limit_placeholder") - kinds.begin();
  EXPECT_EQ(response["warnings"][placeholder]["joint"], "shoulder");
  EXPECT_NE(response["warnings"][placeholder]["message"].get<std::string>().find("lower = upper = 0, velocity = 0 read as no limit"),
            std::string::npos)
      << response["warnings"][placeholder];
  // Duration tuning to the speed limits: the elbow's 3 rad/s binds, the shoulder has none.
  request["trajectory"].erase("duration");
  request["tune_duration"] = {{"velocity", true}};
  const json tuned = document(request);
  EXPECT_NEAR(tuned["tuning"]["duration"].get<double>(), 15.0 / 8.0 * 1.0 / 3.0, 1e-6) << tuned["tuning"];
  // With no speed limit left, tuning to speed limits says so.
  std::string none = exported;
  none.replace(none.find(limit), limit.size(), R"(<limit lower="0" upper="0" effort="0" velocity="0"/>)");
  request["urdf"] = none;
  try {
    document(request);
    ADD_FAILURE() << "expected a 422";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, "/tune_duration/velocity");
    EXPECT_NE(std::string(e.what()).find("no joint of the robot has a speed limit"), std::string::npos) << e.what();
  }
}

// urdfdom's warnings (an undefined material) are the response's, not lines on standard error.
TEST(ExportedLimits, UrdfdomWarningsAreTheModelsWarnings) {
  std::string grey = armWithInertias(kTriangleBroken, kTriangleBroken);
  grey.replace(grey.find("</link>"), 7, R"(<visual><geometry><box size="0.1 0.1 0.1"/></geometry><material name="grey"/></visual></link>)");
  testing::internal::CaptureStderr();
  const engine::Model model = model::loadUrdf(grey);
  const std::string printed = testing::internal::GetCapturedStderr();
  EXPECT_EQ(printed, "");
  int named = 0;  // once, though urdfdom says it twice
  for (const engine::ModelWarning& w : model.warnings)
    named += w.kind == "urdf_warning" && w.message.find("grey") != std::string::npos;
  EXPECT_EQ(named, 1);
  // a colour of three numbers (RGB), which urdfdom reads as black without a word, is said, with its link
  std::string rgb = armWithInertias(kTriangleBroken, kTriangleBroken);
  rgb.replace(rgb.find("</link>"), 7,
              R"(<visual><geometry><box size="0.1 0.1 0.1"/></geometry><material name="red"><color rgba="0.8 0.2 0.2"/></material></visual></link>)");
  const engine::Model coloured = model::loadUrdf(rgb);
  const auto said = std::find_if(coloured.warnings.begin(), coloured.warnings.end(),
                                 [](const engine::ModelWarning& w) { return w.message.find("rgba=\"0.8 0.2 0.2\" holds 3 numbers") != std::string::npos; });
  ASSERT_NE(said, coloured.warnings.end());
  EXPECT_EQ(said->kind, "urdf_warning");
  EXPECT_EQ(said->link, "upper");
}

// ---------------------------------------------------------------------------------------
// Sub-chains and locked joints of a tree of 100+ links.

const std::vector<std::string> kLeftArm = {"left_j1", "left_j2", "left_j3", "left_j4", "left_j5", "left_j6", "left_j7"};

// The humanoid's joints in text order, 21 of them.
std::vector<std::string> humanoidJoints() {
  const json response = document(stateRequest(test::humanoidUrdf(), Eigen::MatrixXd::Zero(21, kStateOrders)));
  return response["joints"].get<std::vector<std::string>>();
}

// The state of the whole tree: `moving` joints at uk's rows (in that order), the others at
// `rest` (default 0) with zero derivatives.
Eigen::MatrixXd wholeTreeState(const std::vector<std::string>& joints, const std::vector<std::string>& moving,
                               const Eigen::MatrixXd& uk, const std::map<std::string, double>& rest) {
  Eigen::MatrixXd qk = Eigen::MatrixXd::Zero(static_cast<int>(joints.size()), kStateOrders);
  for (int j = 0; j < static_cast<int>(joints.size()); ++j) {
    const auto at = std::find(moving.begin(), moving.end(), joints[j]);
    if (at != moving.end()) qk.row(j) = uk.row(at - moving.begin());
    else if (rest.contains(joints[j])) qk(j, 0) = rest.at(joints[j]);
  }
  return qk;
}

// Columns of the whole tree's series for the `moving` joints.
Eigen::MatrixXd columns(const Eigen::MatrixXd& series, const std::vector<std::string>& joints,
                        const std::vector<std::string>& moving) {
  Eigen::MatrixXd out(series.rows(), static_cast<int>(moving.size()));
  for (int c = 0; c < out.cols(); ++c)
    out.col(c) = series.col(std::find(joints.begin(), joints.end(), moving[c]) - joints.begin());
  return out;
}

void expectChainEqualsWholeTreeAtRest(const json& chain, const json& locked, const std::vector<std::string>& moving,
                                      const std::map<std::string, double>& rest) {
  const std::vector<std::string> joints = humanoidJoints();
  std::mt19937 rng(11);
  const Eigen::MatrixXd uk = test::randomState(static_cast<int>(moving.size()), kStateOrders - 1, rng, 1.0);
  const json options = {{"chain", chain}, {"locked", locked}, {"gravity", {0.4, 0.2, -9.8}}};
  const api::EnergyEvaluation sub = evaluate(stateRequest(test::humanoidUrdf(), uk, options));
  const api::EnergyEvaluation whole =
      evaluate(stateRequest(test::humanoidUrdf(), wholeTreeState(joints, moving, uk, rest), {{"gravity", {0.4, 0.2, -9.8}}}));
  for (int p = 0; p <= 3; ++p) {
    EXPECT_TRUE(relativelyNear(sub.series.energy[p], whole.series.energy[p], 1e-12)) << "E^(" << p << ")";
    EXPECT_TRUE(relativelyNear(sub.series.gradient[p], columns(whole.series.gradient[p], joints, moving), 1e-12));
  }
  for (int k = 0; k <= 2; ++k)
    EXPECT_TRUE(relativelyNear(sub.series.force[k], columns(whole.series.force[k], joints, moving), 1e-12)) << k;
}

TEST(SubChains, TheHumanoidHasOverAHundredLinks) {
  const std::string urdf = test::humanoidUrdf();
  int links = 0;
  for (std::size_t at = urdf.find("<link "); at != std::string::npos; at = urdf.find("<link ", at + 1)) ++links;
  EXPECT_GE(links, 100);
  EXPECT_EQ(humanoidJoints().size(), 21u);
}

TEST(SubChains, AnArmFromTheBaseEqualsTheWholeTreeWithTheOtherJointsAtRest) {
  std::vector<std::string> moving = {"torso_joint"};
  moving.insert(moving.end(), kLeftArm.begin(), kLeftArm.end());
  const std::map<std::string, double> rest = {{"head_pan", -0.3}, {"right_j2", 0.4}, {"right_finger_a_joint", 0.02}};
  expectChainEqualsWholeTreeAtRest({{"root", "base_link"}, {"tip", "left_tool"}}, rest, moving, rest);
}

TEST(SubChains, ARootAboveTheBaseBecomesTheFixedBaseWhereItsLockedJointPutsIt) {
  // torso_joint is above the root: it places the torso and the rest is dropped.
  const std::map<std::string, double> rest = {{"torso_joint", 0.5}, {"left_finger_b_joint", 0.03}, {"head_tilt", 0.2}};
  expectChainEqualsWholeTreeAtRest({{"root", "torso"}, {"tip", "left_link_7"}}, rest, kLeftArm, rest);
  const json response = document(stateRequest(test::humanoidUrdf(), Eigen::MatrixXd::Zero(7, kStateOrders),
                                              {{"chain", {{"root", "torso"}, {"tip", "left_link_7"}}}}));
  EXPECT_EQ(response["joints"].get<std::vector<std::string>>(), kLeftArm);
}

void expectLoadErrorAt(const json& extra, const std::string& field, const std::string& text) {
  try {
    document(stateRequest(test::humanoidUrdf(), Eigen::MatrixXd::Zero(7, kStateOrders), extra));
    ADD_FAILURE() << "expected an error at " << field;
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, field) << e.what();
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

// A floating joint from a world link (as Gazebo-ready descriptions have) only places a chain's
// root below it; without such a chain it is refused with what to do.
TEST(SubChains, AFloatingJointAboveTheRootPlacesIt) {
  std::string floating = test::sixAxisArmUrdf();
  floating.insert(floating.find("<link name=\"base_link\""), R"(<link name="world"/>
  <joint name="world_to_base" type="floating"><parent link="world"/><child link="base_link"/><origin xyz="0.2 0 0.5"/></joint>
  )");
  const std::string message = loadError(floating);
  EXPECT_NE(message.find("joint 'world_to_base': floating joints are not supported (a chain from a link below it leaves it out)"),
            std::string::npos) << message;
  std::mt19937 rng(21);
  const Eigen::MatrixXd qk = test::randomState(6, kStateOrders - 1, rng, 1.0);
  const api::EnergyEvaluation chained = evaluate(stateRequest(floating, qk, {{"chain", {{"root", "base_link"}, {"tip", "link_6"}}}}));
  const api::EnergyEvaluation plain = evaluate(stateRequest(test::sixAxisArmUrdf(), qk));
  for (int p = 0; p <= 3; ++p) EXPECT_TRUE(relativelyNear(chained.series.energy[p], plain.series.energy[p], 1e-12)) << p;
  for (int k = 0; k <= 2; ++k) EXPECT_TRUE(relativelyNear(chained.series.force[k], plain.series.force[k], 1e-12)) << k;
  // inside the chain it would move the robot: refused
  std::string inside = floating;
  inside.replace(inside.find("type=\"floating\""), 15, "type=\"planar\"");
  EXPECT_NE(loadError(inside, {model::SubChain{"world", "link_6"}, {}, false}).find("planar joints are not supported"), std::string::npos);
}

TEST(SubChains, BadChainsAndLocksNameTheirField) {
  const json arm = {{"root", "torso"}, {"tip", "left_link_7"}};
  expectLoadErrorAt({{"chain", {{"root", "torso"}, {"tip", "no_such_link"}}}}, "/chain/tip", "no link named 'no_such_link'");
  expectLoadErrorAt({{"chain", {{"root", "left_link_7"}, {"tip", "torso"}}}}, "/chain/tip", "is not below link 'left_link_7'");
  expectLoadErrorAt({{"chain", arm}, {"locked", {{"left_j9", 0}}}}, "/locked/left_j9", "no joint named 'left_j9'");
  expectLoadErrorAt({{"chain", arm}, {"locked", {{"left_tool_joint", 0}}}}, "/locked/left_tool_joint", "is fixed");
  // a prismatic finger locked at 1e200 m: named, where the merged inertia's overflow was blamed on the model
  expectLoadErrorAt({{"chain", arm}, {"locked", {{"left_finger_a_joint", 1e200}}}}, "/locked/left_finger_a_joint", "is beyond any pose");
  expectLoadErrorAt({{"chain", {{"root", "torso"}, {"tipp", "left_link_7"}}}}, "/chain/tipp", "did you mean \"tip\"");
  try {  // every joint locked: the locks are at fault, not the model
    document(stateRequest(test::randomChainUrdf(2, 1), Eigen::MatrixXd::Zero(2, kStateOrders), {{"locked", {{"j1", 0}, {"j2", 0.1}}}}));
    ADD_FAILURE() << "expected an error at /locked";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.field, "/locked") << e.what();
    EXPECT_NE(std::string(e.what()).find("no joint is left to move"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------
// What other tools put in a description.

TEST(OtherTools, GazeboTransmissionRos2ControlAndSensorTagsAreIgnored) {
  std::string tagged = test::sixAxisArmUrdf();
  tagged.insert(tagged.find("</robot>"), R"(
  <gazebo reference="link_1"><material>Gazebo/Orange</material><mu1>0.2</mu1></gazebo>
  <gazebo><plugin name="control" filename="libgazebo_ros2_control.so"><parameters>c.yaml</parameters></plugin></gazebo>
  <transmission name="t1"><type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="m1"><mechanicalReduction>100</mechanicalReduction></actuator></transmission>
  <ros2_control name="arm" type="system"><hardware><plugin>mock_components/GenericSystem</plugin></hardware>
    <joint name="joint_1"><command_interface name="position"/><state_interface name="position"/></joint></ros2_control>
  <sensor name="camera" update_rate="30"><parent link="tool"/><origin xyz="0 0 0.1"/><camera><image width="640" height="480"/></camera></sensor>
)");
  std::mt19937 rng(13);
  const Eigen::MatrixXd qk = test::randomState(6, kStateOrders - 1, rng, 1.0);
  const api::EnergyEvaluation plain = evaluate(stateRequest(test::sixAxisArmUrdf(), qk));
  const api::EnergyEvaluation withTags = evaluate(stateRequest(tagged, qk));
  for (int k = 0; k <= 2; ++k) EXPECT_EQ(plain.series.force[k], withTags.series.force[k]);
  for (int p = 0; p <= 3; ++p) EXPECT_EQ(plain.series.energy[p], withTags.series.energy[p]);
}

TEST(OtherTools, XacroIsRefusedWithWhatToDo) {
  const std::string xacro = R"(<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="arm">
  <xacro:property name="length" value="0.3"/>
  <link name="base"/>
</robot>)";
  const std::string message = loadError(xacro);
  EXPECT_NE(message.find("xacro"), std::string::npos) << message;
  EXPECT_NE(message.find("expand it first"), std::string::npos) << message;
  // xacro's output keeps the namespace attribute (moveit_resources' panda.urdf does): it loads.
  std::string expanded = test::sixAxisArmUrdf();
  expanded.replace(expanded.find("<robot "), 7, R"(<robot xmlns:xacro="http://www.ros.org/wiki/xacro" )");
  EXPECT_EQ(model::loadUrdf(expanded).dof, 6);
  // So does a $(find …) in a comment, or in a mesh's filename, where it names the package's folder
  // (that panda.urdf's meshes are named so); an $(arg …) anywhere, or a $(find …) elsewhere, is
  // xacro, and the message says where.
  std::string commented = expanded;
  commented.insert(commented.find("<link"), "<!-- generated by xacro from $(find arm_description)/urdf/arm.xacro -->\n  ");
  EXPECT_EQ(model::loadUrdf(commented).dof, 6);
  std::string meshes = expanded;
  meshes.insert(meshes.find("</robot>"), R"(<link name="camera"><visual><geometry><mesh filename="$(find arm_description)/meshes/camera.stl"/></geometry></visual></link>
  <joint name="camera_mount" type="fixed"><parent link="base_link"/><child link="camera"/></joint>
)");
  EXPECT_EQ(model::loadUrdf(meshes).dof, 6);
  std::string argument = expanded;
  argument.replace(argument.find("name=\"joint_1\""), 14, "name=\"$(arg prefix)joint_1\"");
  const std::string argMessage = loadError(argument);
  EXPECT_NE(argMessage.find("this is xacro"), std::string::npos) << argMessage;
  EXPECT_NE(argMessage.find("$(arg prefix)joint_1"), std::string::npos) << argMessage;
  EXPECT_NE(argMessage.find("line "), std::string::npos) << argMessage;
  std::string include = expanded;
  include.insert(include.find("</robot>"), R"(<material name="m"><texture filename="$(find arm_description)/t.png"/></material>
)");
  EXPECT_NE(loadError(include).find("this is xacro"), std::string::npos);
  // A ${…} property alone is xacro too, and of several the first in the text is named.
  std::string property = expanded;
  property.replace(property.find("name=\"joint_1\""), 14, "name=\"${prefix}joint_1\"");
  const std::string propertyMessage = loadError(property);
  EXPECT_NE(propertyMessage.find("this is xacro"), std::string::npos) << propertyMessage;
  property.insert(property.find("</robot>"), "<xacro:arm_macro name=\"later\"/>\n");
  const std::string firstMessage = loadError(property);
  EXPECT_NE(firstMessage.find("${prefix}joint_1"), std::string::npos) << firstMessage;
  EXPECT_EQ(firstMessage.find("xacro:arm_macro"), std::string::npos) << firstMessage;
}

}  // namespace
}  // namespace appell
