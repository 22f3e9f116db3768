// URDF -> Model: document order, frames at q = 0, fixed-joint merging, limits and the
// errors a URDF can earn. Robots are written inline (MuJoCo style).
#include "model/urdf_loader.hpp"
#include "support/scratch.hpp"

#include <console_bridge/console.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>
#include <thread>
#include <unistd.h>

namespace appell::model {
namespace {

using engine::JointSpec;
using engine::JointType;
using engine::MassProperties;
using engine::Matrix3;
using engine::Matrix4;
using engine::Model;
using engine::Vector3;
using engine::Vector6;

constexpr double kTol = 1e-12;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A revolute <limit> element that urdfdom accepts.
constexpr const char* kLimit = R"(<limit lower="-1" upper="1" effort="10" velocity="2"/>)";

std::string robot(const std::string& body) { return "<robot name=\"test\">" + body + "</robot>"; }

// The ModelError message of loading `urdf`, or a recorded failure if it loads.
std::string errorOf(const std::string& urdf, const model::LoadOptions& options = {}) {
  try {
    loadUrdf(urdf, options);
  } catch (const ModelError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected ModelError, got another exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected ModelError, but the URDF loaded";
  return "";
}

void expectNear(const Vector3& actual, const Vector3& expected, double tol = kTol) {
  EXPECT_TRUE((actual - expected).cwiseAbs().maxCoeff() <= tol)
      << "actual   " << actual.transpose() << "\nexpected " << expected.transpose();
}

void expectNear(const Matrix3& actual, const Matrix3& expected, double tol = kTol) {
  EXPECT_TRUE((actual - expected).cwiseAbs().maxCoeff() <= tol)
      << "actual\n" << actual << "\nexpected\n" << expected;
}

void expectNear(const Vector6& actual, const Vector6& expected, double tol = kTol) {
  EXPECT_TRUE((actual - expected).cwiseAbs().maxCoeff() <= tol)
      << "actual   " << actual.transpose() << "\nexpected " << expected.transpose();
}

Matrix3 rotationRpy(double roll, double pitch, double yaw) {
  // URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll).
  return (Eigen::AngleAxisd(yaw, Vector3::UnitZ()) * Eigen::AngleAxisd(pitch, Vector3::UnitY()) *
          Eigen::AngleAxisd(roll, Vector3::UnitX()))
      .toRotationMatrix();
}

// ---------------------------------------------------------------------------------------
// pseudoInertia / massProperties (MATH.md §4)

TEST(PseudoInertia, BoxMatchesTheSecondMomentIntegral) {
  // Uniform box with sides a, b, c: ∫ x² dm = m a²/12 about the centre, Ixx = m (b² + c²)/12.
  const double m = 3.0, a = 0.2, b = 0.4, c = 0.6;
  MassProperties box;
  box.mass = m;
  box.com = Vector3(0.1, -0.2, 0.3);
  box.inertia = Vector3(m * (b * b + c * c) / 12, m * (a * a + c * c) / 12,
                        m * (a * a + b * b) / 12)
                    .asDiagonal();
  const Matrix4 j = engine::pseudoInertia(box);
  Matrix3 sigma = Vector3(m * a * a / 12, m * b * b / 12, m * c * c / 12).asDiagonal();
  sigma += m * box.com * box.com.transpose();  // about the origin: shifted by m c cᵀ
  expectNear(Matrix3(j.topLeftCorner<3, 3>()), sigma);
  expectNear(Vector3(j.topRightCorner<3, 1>()), Vector3(0.3, -0.6, 0.9));
  expectNear(Vector3(j.bottomLeftCorner<1, 3>().transpose()), Vector3(0.3, -0.6, 0.9));
  EXPECT_DOUBLE_EQ(j(3, 3), 3.0);
}

TEST(PseudoInertia, MassPropertiesInvertsIt) {
  MassProperties body;
  body.mass = 2.5;
  body.com = Vector3(0.12, -0.03, 0.4);
  const Matrix3 r = rotationRpy(0.3, -0.7, 1.1);
  body.inertia = r * Vector3(0.02, 0.05, 0.06).asDiagonal() * r.transpose();
  const MassProperties back = engine::massProperties(engine::pseudoInertia(body));
  EXPECT_NEAR(back.mass, 2.5, kTol);
  expectNear(back.com, body.com);
  expectNear(back.inertia, body.inertia, 1e-14);

  const MassProperties none = engine::massProperties(Matrix4::Zero());
  EXPECT_EQ(none.mass, 0.0);
  EXPECT_EQ(none.com, Vector3::Zero());
  EXPECT_EQ(none.inertia, Matrix3::Zero());
}

// ---------------------------------------------------------------------------------------
// buildModel

JointSpec spec(const std::string& name, int parent) {
  JointSpec s;
  s.jointName = name;
  s.bodyName = name + "_body";
  s.parent = parent;
  s.body.mass = 1;
  s.body.inertia = Vector3(0.01, 0.01, 0.01).asDiagonal();
  return s;
}

TEST(BuildModel, SortsStablyAndMapsOrders) {
  // User order j0(parent j2), j1(base), j2(parent j1), j3(base): j1, j2, j0, j3 after sorting.
  const Model model =
      engine::buildModel({spec("j0", 2), spec("j1", -1), spec("j2", 1), spec("j3", -1)},
                         Vector3(0, 0, -9.81));
  ASSERT_EQ(model.nq, 4);
  EXPECT_EQ(model.jointNames, (std::vector<std::string>{"j1", "j2", "j0", "j3"}));
  EXPECT_EQ(model.bodyNames[2], "j0_body");
  EXPECT_EQ(model.documentIndex, (std::vector<int>{1, 2, 0, 3}));
  EXPECT_EQ(model.parent, (std::vector<int>{-1, 0, 1, -1}));

  const Eigen::Vector4d user(0, 10, 20, 30);
  const Eigen::VectorXd internal = engine::toJointValues(model, user);
  EXPECT_EQ(internal, Eigen::Vector4d(10, 20, 0, 30));
  EXPECT_EQ(engine::toCoordinateForces(model, internal), Eigen::VectorXd(user));
  EXPECT_THROW(engine::toJointValues(model, Eigen::Vector3d(1, 2, 3)), std::invalid_argument);
  EXPECT_THROW(engine::toCoordinateForces(model, Eigen::VectorXd(5)), std::invalid_argument);
}

TEST(BuildModel, KeepsAnOrderThatIsAlreadyTopological) {
  const Model model = engine::buildModel(
      {spec("z", -1), spec("y", 0), spec("x", -1), spec("w", 2), spec("v", 1)}, Vector3::Zero());
  EXPECT_EQ(model.documentIndex, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(model.parent, (std::vector<int>{-1, 0, -1, 2, 1}));
}

TEST(BuildModel, TwistsSecondMomentsAndGravity) {
  JointSpec hinge = spec("hinge", -1);
  hinge.axis = Vector3(0, 0, 2);  // normalised to z
  hinge.point = Vector3(1, 2, 0);
  hinge.body.inertia << 0.03, 0.001, 0, 0.001, 0.04, 0, 0, 0, 0.05;
  JointSpec slide = spec("slide", 0);
  slide.type = JointType::kPrismatic;
  slide.axis = Vector3(3, 0, 4);
  slide.point = Vector3(5, 5, 5);  // irrelevant for a prismatic joint
  const Model model = engine::buildModel({hinge, slide}, Vector3(0, -9.8, 0));

  // ξ = (k, p×k) with k = z, p = (1, 2, 0): p×k = (2, -1, 0).
  Vector6 hingeTwist;
  hingeTwist << 0, 0, 1, 2, -1, 0;
  expectNear(model.jointTwist[0], hingeTwist);
  Vector6 slideTwist;
  slideTwist << 0, 0, 0, 0.6, 0, 0.8;
  expectNear(model.jointTwist[1], slideTwist);
  EXPECT_EQ(model.jointType[1], JointType::kPrismatic);

  // Σ_C = ½ tr(I) 1 − I, tr = 0.12.
  Matrix3 sigma;
  sigma << 0.03, -0.001, 0, -0.001, 0.02, 0, 0, 0, 0.01;
  expectNear(model.secondMoment[0], sigma);
  expectNear(Matrix3(model.pseudoInertia[0].topLeftCorner<3, 3>()), sigma);  // com at the origin
  EXPECT_EQ(model.gravity, Vector3(0, -9.8, 0));
}

std::string invalidArgument(const std::vector<JointSpec>& specs) {
  try {
    engine::buildModel(specs, Vector3(0, 0, -9.81));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected std::invalid_argument";
  return "";
}

TEST(BuildModel, RejectsCyclesAndBadParents) {
  EXPECT_NE(invalidArgument({spec("base_j", -1), spec("loop_a", 2), spec("loop_b", 1)})
                .find("joint 'loop_a'"),
            std::string::npos);
  EXPECT_NE(invalidArgument({spec("self", 0)}).find("joint 'self'"), std::string::npos);
  const std::string outOfRange = invalidArgument({spec("ok", -1), spec("far", 7)});
  EXPECT_NE(outOfRange.find("joint 'far'"), std::string::npos) << outOfRange;
  EXPECT_NE(outOfRange.find("7"), std::string::npos) << outOfRange;
}

TEST(BuildModel, RejectsNonPhysicalSpecs) {
  JointSpec zeroAxis = spec("zero_axis", -1);
  zeroAxis.axis = Vector3::Zero();
  EXPECT_NE(invalidArgument({zeroAxis}).find("joint 'zero_axis': axis is zero"), std::string::npos);

  JointSpec heavy = spec("neg_mass", -1);
  heavy.body.mass = -1;
  EXPECT_NE(invalidArgument({heavy}).find("joint 'neg_mass'"), std::string::npos);

  // Computed as given: loaders warn of inertias that no rigid body has.
  JointSpec triangle = spec("triangle", -1);
  triangle.body.inertia = Vector3(0.01, 0.01, 0.03).asDiagonal();
  EXPECT_EQ(engine::buildModel({triangle}, Vector3::Zero()).nq, 1);
  EXPECT_NE(engine::inertiaNotPhysical(triangle.body.inertia, 1).find("triangle inequality"), std::string::npos);
  EXPECT_NE(engine::inertiaNotPhysical(Matrix3::Zero(), 2).find("zero with a mass of 2 kg"), std::string::npos);
  EXPECT_EQ(engine::inertiaNotPhysical(Matrix3::Zero(), 0), "");
  EXPECT_EQ(engine::inertiaNotPhysical(Vector3(0.01, 0.02, 0.03).asDiagonal(), 1), "");

  JointSpec notFinite = spec("nan_point", -1);
  notFinite.point = Vector3(0, std::nan(""), 0);
  EXPECT_NE(invalidArgument({notFinite}).find("joint 'nan_point'"), std::string::npos);
}

// ---------------------------------------------------------------------------------------
// Joint order

TEST(UrdfLoader, KeepsDocumentOrderRatherThanAlphabetical) {
  // urdfdom's maps would give a_joint first; the text says z_joint.
  const Model model = loadUrdf(robot(std::string(R"(
    <link name="base"/><link name="z_link"/><link name="a_link"/>
    <joint name="z_joint" type="revolute">
      <parent link="base"/><child link="z_link"/><axis xyz="1 0 0"/>)") + kLimit + R"(
    </joint>
    <joint name="a_joint" type="revolute">
      <parent link="base"/><child link="a_link"/><axis xyz="0 1 0"/>)" + kLimit + R"(
    </joint>)"));
  ASSERT_EQ(model.nq, 2);
  EXPECT_EQ(model.jointNames, (std::vector<std::string>{"z_joint", "a_joint"}));
  EXPECT_EQ(model.bodyNames, (std::vector<std::string>{"z_link", "a_link"}));
  EXPECT_EQ(model.documentIndex, (std::vector<int>{0, 1}));
  expectNear(Vector3(model.jointTwist[0].head<3>()), Vector3::UnitX());
  expectNear(Vector3(model.jointTwist[1].head<3>()), Vector3::UnitY());
}

TEST(UrdfLoader, ChildJointListedBeforeItsParent) {
  const Model model = loadUrdf(robot(std::string(R"(
    <link name="base"/><link name="upper"/><link name="fore"/>
    <joint name="elbow" type="revolute">
      <origin xyz="0 0 0.5"/><parent link="upper"/><child link="fore"/><axis xyz="0 1 0"/>)") +
                                     kLimit + R"(
    </joint>
    <joint name="shoulder" type="revolute">
      <origin xyz="0 0 1"/><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>)" +
                                     kLimit + R"(
    </joint>)"));
  ASSERT_EQ(model.nq, 2);
  EXPECT_EQ(model.jointNames, (std::vector<std::string>{"shoulder", "elbow"}));
  EXPECT_EQ(model.documentIndex, (std::vector<int>{1, 0}));
  EXPECT_EQ(model.parent, (std::vector<int>{-1, 0}));
  // User vectors are (elbow, shoulder).
  const Eigen::VectorXd internal = engine::toJointValues(model, Eigen::Vector2d(1.5, -0.5));
  EXPECT_EQ(internal, Eigen::Vector2d(-0.5, 1.5));
  EXPECT_EQ(engine::toCoordinateForces(model, internal), Eigen::Vector2d(1.5, -0.5));
  // The elbow sits at 1 + 0.5 on the z axis: ξ = (y, p×y) with p = (0, 0, 1.5).
  Vector6 elbow;
  elbow << 0, 1, 0, -1.5, 0, 0;
  expectNear(model.jointTwist[1], elbow);
  expectNear(Vector3(model.pose0[1].translation()), Vector3(0, 0, 1.5));
}

// ---------------------------------------------------------------------------------------
// Frames at q = 0 (MATH.md §1)

TEST(UrdfLoader, AxesAndPointsOfAChainWithRpyOrigins) {
  // T1 = Trans(0,0,0.5) Rz(π/2); T2 = T1 Trans(0.3,0,0) Rx(π/2); T3 = T2 Trans(0.1,0,0) Ry(π/2).
  // Every local axis is z: k1 = z, k2 = Rz Rx z = x, k3 = Rz Rx Ry z = y;
  // p1 = (0,0,0.5), p2 = p1 + Rz x·0.3 = (0,0.3,0.5), p3 = p2 + Rz Rx x·0.1 = (0,0.4,0.5).
  const Model model = loadUrdf(robot(std::string(R"(
    <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/>
    <joint name="j1" type="revolute">
      <origin xyz="0 0 0.5" rpy="0 0 1.5707963267948966"/>
      <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>)") + kLimit + R"(
    </joint>
    <joint name="j2" type="revolute">
      <origin xyz="0.3 0 0" rpy="1.5707963267948966 0 0"/>
      <parent link="l1"/><child link="l2"/><axis xyz="0 0 2.5"/>)" + kLimit + R"(
    </joint>
    <joint name="j3" type="prismatic">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <parent link="l2"/><child link="l3"/><axis xyz="0 0 1"/>)" + kLimit + R"(
    </joint>)"));
  ASSERT_EQ(model.nq, 3);
  Vector6 xi1, xi2, xi3;
  xi1 << 0, 0, 1, 0, 0, 0;      // p1 × z = 0
  xi2 << 1, 0, 0, 0, 0.5, -0.3;  // (0,0.3,0.5) × x
  xi3 << 0, 0, 0, 0, 1, 0;      // prismatic: (0, k)
  expectNear(model.jointTwist[0], xi1);
  expectNear(model.jointTwist[1], xi2);
  expectNear(model.jointTwist[2], xi3);
  expectNear(Vector3(model.pose0[0].translation()), Vector3(0, 0, 0.5));
  expectNear(Vector3(model.pose0[1].translation()), Vector3(0, 0.3, 0.5));
  expectNear(Vector3(model.pose0[2].translation()), Vector3(0, 0.4, 0.5));
  // R3 = Rz Rx Ry (all π/2): x -> -x, y -> z, z -> y.
  Matrix3 r3;
  r3 << -1, 0, 0, 0, 0, 1, 0, 1, 0;
  expectNear(Matrix3(model.pose0[2].linear()), r3);
}

TEST(UrdfLoader, AxisOfAGeneralRpyOriginIsRotatedAndNormalised) {
  const Model model = loadUrdf(robot(std::string(R"(
    <link name="base"/><link name="l1"/>
    <joint name="tilted" type="continuous">
      <origin xyz="0.2 -0.1 0.3" rpy="0.3 -0.4 0.5"/>
      <parent link="base"/><child link="l1"/><axis xyz="1 2 2"/>
    </joint>)")));
  const Matrix3 r = rotationRpy(0.3, -0.4, 0.5);
  const Vector3 k = r * Vector3(1, 2, 2) / 3;
  const Vector3 p(0.2, -0.1, 0.3);
  expectNear(Vector3(model.jointTwist[0].head<3>()), k);
  expectNear(Vector3(model.jointTwist[0].tail<3>()), p.cross(k));
  expectNear(Matrix3(model.pose0[0].linear()), r);
}

// ---------------------------------------------------------------------------------------
// Mass properties

TEST(UrdfLoader, FixedChildIsMergedByTheParallelAxisTheorem) {
  // link1: 2 kg at (0.1, 0, 0), I = diag(0.01, 0.02, 0.03).
  // tool, fixed at (0, 0, 0.4) turned by Rz(π/2): 1 kg at tool (0, 0, 0.1) = link1 (0, 0, 0.5),
  // I = diag(0.004, 0.006, 0.002) in tool axes = diag(0.006, 0.004, 0.002) in link1 axes.
  // Together: 3 kg at c = (0.2/3, 0, 0.5/3); offsets d1 = (1/30, 0, -1/6), d2 = (-1/15, 0, 1/3);
  // I = Σ I_k + m_k (|d_k|² 1 − d_k d_kᵀ).
  const Model model = loadUrdf(robot(std::string(R"(
    <link name="base"/>
    <link name="link1">
      <inertial><origin xyz="0.1 0 0"/><mass value="2"/>
        <inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>
    </link>
    <link name="tool">
      <inertial><origin xyz="0 0 0.1"/><mass value="1"/>
        <inertia ixx="0.004" iyy="0.006" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial>
    </link>
    <link name="link2"/>
    <joint name="j1" type="revolute">
      <origin xyz="0 0 1"/><parent link="base"/><child link="link1"/><axis xyz="0 0 1"/>)") +
                                     kLimit + R"(
    </joint>
    <joint name="tool_mount" type="fixed">
      <origin xyz="0 0 0.4" rpy="0 0 1.5707963267948966"/>
      <parent link="link1"/><child link="tool"/>
    </joint>
    <joint name="j2" type="revolute">
      <origin xyz="0.2 0 0"/><parent link="tool"/><child link="link2"/><axis xyz="1 0 0"/>)" +
                                     kLimit + R"(
    </joint>)"));
  ASSERT_EQ(model.nq, 2);
  EXPECT_EQ(model.bodyNames, (std::vector<std::string>{"link1", "link2"}));
  const MassProperties& body = model.body[0];
  EXPECT_NEAR(body.mass, 3.0, kTol);
  expectNear(body.com, Vector3(0.2 / 3, 0, 0.5 / 3));
  Matrix3 inertia;
  inertia << 0.016 + 1.0 / 6, 0, 1.0 / 30,  //
      0, 0.024 + 156.0 / 900, 0,            //
      1.0 / 30, 0, 0.032 + 6.0 / 900;
  expectNear(body.inertia, inertia);
  // j2 hangs below the tool: parent body 0, at (0,0,1) + (0,0,0.4) + Rz(π/2)(0.2,0,0),
  // its x axis turned to y.
  EXPECT_EQ(model.parent[1], 0);
  expectNear(Vector3(model.pose0[1].translation()), Vector3(0, 0.2, 1.4));
  expectNear(Vector3(model.jointTwist[1].head<3>()), Vector3::UnitY());
  EXPECT_EQ(model.body[1].mass, 0.0);  // link2 has no <inertial>
}

TEST(UrdfLoader, InertialOriginRotatesTheInertia) {
  const Model model = loadUrdf(robot(std::string(R"(
    <link name="base"/>
    <link name="quarter">
      <inertial><origin xyz="0.05 0.02 -0.01" rpy="0 0 1.5707963267948966"/><mass value="1.5"/>
        <inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0.001" ixz="0" iyz="0"/></inertial>
    </link>
    <link name="general">
      <inertial><origin xyz="0 0 0" rpy="0.3 0.2 0.1"/><mass value="0.7"/>
        <inertia ixx="0.01" iyy="0.02" izz="0.025" ixy="0.002" ixz="-0.001" iyz="0.003"/></inertial>
    </link>
    <joint name="j_quarter" type="continuous">
      <parent link="base"/><child link="quarter"/><axis xyz="0 0 1"/>
    </joint>
    <joint name="j_general" type="continuous">
      <parent link="base"/><child link="general"/><axis xyz="0 0 1"/>
    </joint>)")));
  // Rz(π/2) swaps x and y and flips the sign of Ixy.
  Matrix3 quarter;
  quarter << 0.02, -0.001, 0, -0.001, 0.01, 0, 0, 0, 0.03;
  EXPECT_NEAR(model.body[0].mass, 1.5, kTol);
  expectNear(model.body[0].com, Vector3(0.05, 0.02, -0.01));
  expectNear(model.body[0].inertia, quarter);

  Matrix3 local;
  local << 0.01, 0.002, -0.001, 0.002, 0.02, 0.003, -0.001, 0.003, 0.025;
  const Matrix3 r = rotationRpy(0.3, 0.2, 0.1);
  expectNear(model.body[1].inertia, r * local * r.transpose());
}

TEST(UrdfLoader, LinksFixedToTheRootAreNotBodies) {
  const Model model = loadUrdf(robot(std::string(R"(
    <link name="world"/>
    <link name="pedestal">
      <inertial><mass value="50"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
    </link>
    <link name="plate">
      <inertial><mass value="5"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    </link>
    <link name="arm">
      <inertial><origin xyz="0.2 0 0"/><mass value="1.5"/>
        <inertia ixx="0.001" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
    </link>
    <joint name="bolt" type="fixed"><origin xyz="0 0 0.8"/><parent link="world"/><child link="pedestal"/></joint>
    <joint name="weld" type="fixed"><origin xyz="0 0 0.05"/><parent link="pedestal"/><child link="plate"/></joint>
    <joint name="turn" type="revolute">
      <origin xyz="0 0 0.1"/><parent link="plate"/><child link="arm"/><axis xyz="0 0 1"/>)") +
                                     kLimit + R"(
    </joint>)"));
  ASSERT_EQ(model.nq, 1);
  EXPECT_EQ(model.jointNames, (std::vector<std::string>{"turn"}));
  EXPECT_EQ(model.bodyNames, (std::vector<std::string>{"arm"}));
  EXPECT_EQ(model.parent, (std::vector<int>{-1}));
  EXPECT_NEAR(model.body[0].mass, 1.5, kTol);
  expectNear(model.body[0].com, Vector3(0.2, 0, 0));
  expectNear(Vector3(model.pose0[0].translation()), Vector3(0, 0, 0.95));
}

// ---------------------------------------------------------------------------------------
// Joint types and limits

TEST(UrdfLoader, PrismaticContinuousAndRevoluteLimits) {
  const Model model = loadUrdf(robot(R"(
    <link name="base"/><link name="carriage"/><link name="wheel"/><link name="hub"/><link name="arm"/>
    <joint name="slide" type="prismatic">
      <parent link="base"/><child link="carriage"/><axis xyz="1 0 0"/>
      <limit lower="-0.1" upper="0.25" effort="150" velocity="0.5"/>
    </joint>
    <joint name="spin" type="continuous">
      <parent link="carriage"/><child link="wheel"/><axis xyz="0 1 0"/>
    </joint>
    <joint name="spin_limited" type="continuous">
      <parent link="wheel"/><child link="hub"/><axis xyz="0 1 0"/>
      <limit lower="-1" upper="1" effort="5" velocity="3"/>
    </joint>
    <joint name="hinge" type="revolute">
      <parent link="hub"/><child link="arm"/><axis xyz="0 0 1"/>
      <limit lower="-2" upper="2.5" effort="20" velocity="4"/>
    </joint>)"));
  ASSERT_EQ(model.nq, 4);
  EXPECT_EQ(model.jointType, (std::vector<JointType>{JointType::kPrismatic, JointType::kRevolute,
                                                     JointType::kRevolute, JointType::kRevolute}));
  Vector6 slide;
  slide << 0, 0, 0, 1, 0, 0;
  expectNear(model.jointTwist[0], slide);

  EXPECT_EQ(model.limits[0].lower, -0.1);
  EXPECT_EQ(model.limits[0].upper, 0.25);
  EXPECT_EQ(model.limits[0].effort, 150);
  EXPECT_EQ(model.limits[0].velocity, 0.5);

  EXPECT_EQ(model.limits[1].lower, -kInf);  // continuous, no <limit>: nothing bounded
  EXPECT_EQ(model.limits[1].upper, kInf);
  EXPECT_EQ(model.limits[1].effort, kInf);
  EXPECT_EQ(model.limits[1].velocity, kInf);

  EXPECT_EQ(model.limits[2].lower, -kInf);  // continuous: position never bounded
  EXPECT_EQ(model.limits[2].upper, kInf);
  EXPECT_EQ(model.limits[2].effort, 5);
  EXPECT_EQ(model.limits[2].velocity, 3);

  EXPECT_EQ(model.limits[3].lower, -2);
  EXPECT_EQ(model.limits[3].upper, 2.5);
  EXPECT_EQ(model.limits[3].effort, 20);
  EXPECT_EQ(model.limits[3].velocity, 4);
}

TEST(UrdfLoader, StandardGravityAndTheDefaultAxis) {
  const Model model = loadUrdf(robot(R"(
    <link name="base"/><link name="l1"/>
    <joint name="j" type="continuous"><parent link="base"/><child link="l1"/></joint>)"));
  EXPECT_EQ(model.gravity, Vector3(0, 0, -9.81));
  // No <axis>: URDF's default is x.
  expectNear(Vector3(model.jointTwist[0].head<3>()), Vector3::UnitX());
}

// ---------------------------------------------------------------------------------------
// Errors: each names the joint or link at fault.

// A two-link robot around one joint element; `extra` goes inside <robot>.
std::string oneJoint(const std::string& joint, const std::string& extra = "") {
  return robot(R"(<link name="base"/><link name="l1"/>)" + joint + extra);
}

TEST(UrdfLoaderErrors, FloatingJoint) {
  const std::string message = errorOf(oneJoint(R"(
    <joint name="free_j" type="floating"><parent link="base"/><child link="l1"/></joint>)"));
  EXPECT_NE(message.find("joint 'free_j'"), std::string::npos) << message;
  EXPECT_NE(message.find("floating joints are not supported"), std::string::npos) << message;
}

TEST(UrdfLoaderErrors, PlanarJoint) {
  const std::string message = errorOf(oneJoint(R"(
    <joint name="table_j" type="planar"><parent link="base"/><child link="l1"/></joint>)"));
  EXPECT_NE(message.find("joint 'table_j'"), std::string::npos) << message;
  EXPECT_NE(message.find("planar joints are not supported"), std::string::npos) << message;
}

TEST(UrdfLoaderErrors, ZeroAxis) {
  const std::string message = errorOf(oneJoint(R"(
    <joint name="j_axis" type="continuous"><parent link="base"/><child link="l1"/>
      <axis xyz="0 0 0"/></joint>)"));
  EXPECT_NE(message.find("joint 'j_axis': axis is zero"), std::string::npos) << message;
}

TEST(UrdfLoaderErrors, NegativeMass) {
  const std::string message = errorOf(robot(R"(
    <link name="base"/>
    <link name="antimatter"><inertial><mass value="-2"/>
      <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
    <joint name="j" type="continuous"><parent link="base"/><child link="antimatter"/></joint>)"));
  EXPECT_NE(message.find("link 'antimatter': negative mass"), std::string::npos) << message;
}

TEST(UrdfLoaderErrors, TriangleInequalityWhenStrict) {
  model::LoadOptions strict;
  strict.strictInertia = true;
  // Izz = 0.5 > Ixx + Iyy = 0.2.
  const std::string message = errorOf(robot(R"(
    <link name="base"/>
    <link name="impossible"><inertial><mass value="1"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.5" ixy="0" ixz="0" iyz="0"/></inertial></link>
    <joint name="j" type="continuous"><parent link="base"/><child link="impossible"/></joint>)"),
                                      strict);
  EXPECT_NE(message.find("link 'impossible'"), std::string::npos) << message;
  EXPECT_NE(message.find("triangle inequality"), std::string::npos) << message;
}

TEST(UrdfLoaderErrors, InertiaNotPositiveSemidefinite) {
  // Eigenvalues of [[1,2,0],[2,1,0],[0,0,1]] are 3, 1, −1.
  const std::string message = errorOf(robot(R"(
    <link name="base"/>
    <link name="indefinite"><inertial><mass value="1"/>
      <inertia ixx="1" iyy="1" izz="1" ixy="2" ixz="0" iyz="0"/></inertial></link>
    <joint name="j" type="continuous"><parent link="base"/><child link="indefinite"/></joint>)"));
  EXPECT_NE(message.find("link 'indefinite'"), std::string::npos) << message;
  EXPECT_NE(message.find("not positive semidefinite"), std::string::npos) << message;
}

TEST(UrdfLoaderErrors, MissingParentLink) {
  const std::string message = errorOf(oneJoint(R"(
    <joint name="j_orphan" type="continuous"><parent link="ghost"/><child link="l1"/></joint>)"));
  EXPECT_NE(message.find("joint 'j_orphan': parent link 'ghost' does not exist"), std::string::npos)
      << message;
}

TEST(UrdfLoaderErrors, MissingChildLink) {
  const std::string message = errorOf(oneJoint(R"(
    <joint name="j_void" type="continuous"><parent link="base"/><child link="nowhere"/></joint>)"));
  EXPECT_NE(message.find("joint 'j_void': child link 'nowhere' does not exist"), std::string::npos)
      << message;
}

TEST(UrdfLoaderErrors, LinkWithTwoParentJoints) {
  // urdfdom would only say "Two root links found".
  const std::string message = errorOf(robot(R"(
    <link name="base"/><link name="a"/><link name="shared"/>
    <joint name="ja" type="continuous"><parent link="base"/><child link="a"/></joint>
    <joint name="j_first" type="fixed"><parent link="base"/><child link="shared"/></joint>
    <joint name="j_second" type="fixed"><parent link="a"/><child link="shared"/></joint>)"));
  EXPECT_NE(message.find("link 'shared': has two parent joints, 'j_first' and 'j_second'"),
            std::string::npos)
      << message;
}

TEST(UrdfLoaderErrors, Cycle) {
  // base -> l0 is a tree; ring_a <-> ring_b loop beside it.
  const std::string message = errorOf(robot(R"(
    <link name="base"/><link name="l0"/><link name="ring_a"/><link name="ring_b"/>
    <joint name="j0" type="continuous"><parent link="base"/><child link="l0"/></joint>
    <joint name="j_ab" type="continuous"><parent link="ring_a"/><child link="ring_b"/></joint>
    <joint name="j_ba" type="continuous"><parent link="ring_b"/><child link="ring_a"/></joint>)"));
  EXPECT_NE(message.find("joint 'j_ab': closes a cycle through link 'ring_a'"), std::string::npos)
      << message;
}

TEST(UrdfLoaderErrors, SelfLoop) {
  const std::string message = errorOf(oneJoint(R"(
    <joint name="j0" type="continuous"><parent link="base"/><child link="l1"/></joint>
    <joint name="j_self" type="continuous"><parent link="l1"/><child link="l1"/></joint>)"));
  EXPECT_NE(message.find("joint 'j_self'"), std::string::npos) << message;
  EXPECT_NE(message.find("cycle"), std::string::npos) << message;
}

TEST(UrdfLoaderErrors, DisconnectedGraph) {
  const std::string message = errorOf(oneJoint(R"(
    <joint name="j" type="continuous"><parent link="base"/><child link="l1"/></joint>)",
                                               R"(<link name="island"/>)"));
  EXPECT_NE(message.find("not all connected"), std::string::npos) << message;
  EXPECT_NE(message.find("link 'island'"), std::string::npos) << message;
}

TEST(UrdfLoaderErrors, MalformedXml) {
  const std::string message = errorOf(R"(<robot name="r"><link name="base"></robot>)");
  EXPECT_NE(message.find("malformed XML"), std::string::npos) << message;
  EXPECT_NE(message.find("line 1"), std::string::npos) << message;
}

TEST(UrdfLoaderErrors, NotARobot) {
  EXPECT_NE(errorOf("<model/>").find("no <robot> element"), std::string::npos);
}

TEST(UrdfLoaderErrors, NoMovableJoint) {
  const std::string message = errorOf(oneJoint(R"(
    <joint name="weld" type="fixed"><parent link="base"/><child link="l1"/></joint>)"));
  EXPECT_NE(message.find("no movable joint"), std::string::npos) << message;
  EXPECT_NE(errorOf(robot(R"(<link name="alone"/>)")).find("no movable joint"), std::string::npos);
}

TEST(UrdfLoaderErrors, UnknownJointType) {
  const std::string message = errorOf(oneJoint(R"(
    <joint name="j_ball" type="ball"><parent link="base"/><child link="l1"/></joint>)"));
  EXPECT_NE(message.find("joint 'j_ball': unknown joint type 'ball'"), std::string::npos) << message;
}

TEST(UrdfLoaderErrors, DuplicateNames) {
  EXPECT_NE(errorOf(robot(R"(<link name="base"/><link name="base"/>)")).find("link 'base': defined twice"),
            std::string::npos);
  const std::string message = errorOf(robot(R"(
    <link name="base"/><link name="l1"/><link name="l2"/>
    <joint name="twin" type="continuous"><parent link="base"/><child link="l1"/></joint>
    <joint name="twin" type="continuous"><parent link="l1"/><child link="l2"/></joint>)"));
  EXPECT_NE(message.find("joint 'twin': defined twice"), std::string::npos) << message;
}

TEST(UrdfLoaderErrors, LowerLimitAboveUpper) {
  const std::string message = errorOf(oneJoint(R"(
    <joint name="j_inverted" type="revolute"><parent link="base"/><child link="l1"/>
      <limit lower="1" upper="-1" effort="1" velocity="1"/></joint>)"));
  EXPECT_NE(message.find("joint 'j_inverted': lower limit 1 is above upper limit -1"),
            std::string::npos)
      << message;
}

TEST(UrdfLoaderErrors, UrdfdomMessagesGoIntoTheErrorNotToStderr) {
  // A revolute joint needs <limit>: only urdfdom checks that.
  testing::internal::CaptureStderr();
  const std::string message = errorOf(oneJoint(R"(
    <joint name="j_nolimit" type="revolute"><parent link="base"/><child link="l1"/></joint>)"));
  const std::string stderrText = testing::internal::GetCapturedStderr();
  EXPECT_NE(message.find("urdfdom rejected the URDF"), std::string::npos) << message;
  EXPECT_NE(message.find("Joint [j_nolimit] is of type REVOLUTE but it does not specify limits"),
            std::string::npos)
      << message;
  EXPECT_EQ(stderrText, "");
}

TEST(UrdfLoaderErrors, UrdfdomErrorWithAModelStillRejects) {
  // urdfdom logs a bad <mass>, drops it to 0 and returns a model anyway.
  const std::string message = errorOf(robot(R"(
    <link name="base"/>
    <link name="l_badmass"><inertial><mass value="heavy"/>
      <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
    <joint name="j" type="continuous"><parent link="base"/><child link="l_badmass"/></joint>)"));
  EXPECT_NE(message.find("Link [l_badmass]"), std::string::npos) << message;
}

// Records what console_bridge sends it.
class RecordingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel, const char*, int) override {
    texts.push_back(text);
  }
  std::vector<std::string> texts;
};

TEST(UrdfLoaderErrors, ConsoleHandlerAndLevelAreRestored) {
  RecordingHandler recorder;
  console_bridge::useOutputHandler(&recorder);
  const console_bridge::LogLevel levelBefore = console_bridge::getLogLevel();
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);

  // Even with logging switched off, urdfdom's reason reaches the error.
  const std::string message = errorOf(oneJoint(R"(
    <joint name="j_nolimit" type="revolute"><parent link="base"/><child link="l1"/></joint>)"));
  EXPECT_NE(message.find("does not specify limits"), std::string::npos) << message;
  EXPECT_EQ(console_bridge::getOutputHandler(), &recorder);
  EXPECT_EQ(console_bridge::getLogLevel(), console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  EXPECT_TRUE(recorder.texts.empty());  // the capture took urdfdom's messages

  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_ERROR);
  CONSOLE_BRIDGE_logError("after the load");
  EXPECT_EQ(recorder.texts, (std::vector<std::string>{"after the load"}));

  console_bridge::setLogLevel(levelBefore);
  console_bridge::restorePreviousOutputHandler();
}

TEST(UrdfLoaderErrors, ConcurrentLoadsKeepTheirOwnMessages) {
  // console_bridge has one global handler; each load must still see only its own messages.
  constexpr int kThreads = 4;
  constexpr int kRounds = 300;
  std::vector<int> wrong(kThreads, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([t, &wrong] {
      const std::string name = "j_thread" + std::to_string(t);
      const std::string expected = "urdfdom rejected the URDF: Joint [" + name +
                                   "] is of type REVOLUTE but it does not specify limits; "
                                   "joint xml is not initialized correctly";
      const std::string urdf = oneJoint("<joint name=\"" + name + R"(" type="revolute">
            <parent link="base"/><child link="l1"/></joint>)");
      for (int round = 0; round < kRounds; ++round) {
        try {
          loadUrdf(urdf);
          ++wrong[t];
        } catch (const ModelError& e) {
          if (e.what() != expected) ++wrong[t];
        }
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(wrong, std::vector<int>(kThreads, 0));
}

// ---------------------------------------------------------------------------------------
// Files

class UrdfFileTest : public testing::Test {
 protected:
  void SetUp() override {
    directory_ = test::scratchDirectory() / "urdf_loader";
    std::filesystem::create_directories(directory_);
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (directory_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

  std::filesystem::path directory_;
};

TEST_F(UrdfFileTest, LoadsAFile) {
  const std::string path = write("one.urdf", oneJoint(R"(
    <joint name="only" type="continuous"><parent link="base"/><child link="l1"/></joint>)"));
  const Model model = loadUrdfFile(path);
  EXPECT_EQ(model.jointNames, (std::vector<std::string>{"only"}));
}

TEST_F(UrdfFileTest, ErrorsNameThePath) {
  const std::string path = write("bad.urdf", oneJoint(R"(
    <joint name="j_axis" type="continuous"><parent link="base"/><child link="l1"/>
      <axis xyz="0 0 0"/></joint>)"));
  try {
    loadUrdfFile(path);
    ADD_FAILURE() << "expected ModelError";
  } catch (const ModelError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": joint 'j_axis': axis is zero");
  }
  const std::string missing = (directory_ / "missing.urdf").string();
  try {
    loadUrdfFile(missing);
    ADD_FAILURE() << "expected ModelError";
  } catch (const ModelError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(missing + ": cannot", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace appell::model
