// The immutable description of a robot in the exponential form of MATH.md §1.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cassert>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace appell::engine {

struct EvaluatorLayout;  // evaluator_layout.hpp

using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using Matrix4 = Eigen::Matrix4d;
using Vector6 = Eigen::Matrix<double, 6, 1>;  // twist (ω, v) or wrench (n, f)

// Δ_j of the paper: 1 for a revolute joint, 0 for a prismatic one.
enum class JointType { kRevolute, kPrismatic };

struct JointLimits {
  double lower = -std::numeric_limits<double>::infinity();  // rad or m
  double upper = std::numeric_limits<double>::infinity();   // rad or m
  double velocity = std::numeric_limits<double>::infinity();  // rad/s or m/s
  double effort = std::numeric_limits<double>::infinity();    // N·m or N
};

// Mass properties of one rigid body, in its own frame.
struct MassProperties {
  double mass = 0;                    // kg
  Vector3 com = Vector3::Zero();      // centre of mass, body frame, m
  Matrix3 inertia = Matrix3::Zero();  // inertia about the centre of mass, body axes, kg·m²
};

// One movable joint and the rigid body it moves, as a loader describes it.
struct JointSpec {
  std::string jointName;
  std::string bodyName;                   // the link the joint moves (fixed children merged in)
  int parent = -1;                        // index of the parent joint's spec, -1 = the fixed base
  JointType type = JointType::kRevolute;
  Vector3 axis = Vector3::UnitZ();        // k_j^(0): unit axis at q = 0, base frame
  Vector3 point = Vector3::Zero();        // p_j^(0): a point on the axis at q = 0, base frame, m
  Eigen::Isometry3d pose0 = Eigen::Isometry3d::Identity();  // T_i(0): body frame at q = 0
  MassProperties body;                    // body frame
  JointLimits limits;
};

// A named frame rigidly attached to a body: every URDF link is one, fixed links included.
struct Frame {
  std::string name;
  int body = -1;                                                // -1 = the fixed base
  Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();  // in the body frame (base frame for -1)
};

// Built once, then shared read-only by every thread. Bodies are in topological order
// (parent[i] < i); body i is moved by joint i. Fields are indexed by body unless noted.
struct Model {
  int nq = 0;                             // movable joints = moving bodies
  std::vector<int> parent;                // parent body, -1 = the fixed base
  std::vector<JointType> jointType;
  std::vector<Vector6> jointTwist;        // ξ_j = (Δ k, Δ p×k + (1−Δ) k) at q = 0, base frame (eq. 13)
  std::vector<Eigen::Isometry3d> pose0;   // T_i(0), base frame
  std::vector<Matrix4> pseudoInertia;     // J_i of eq. (9), body frame, SI units
  std::vector<MassProperties> body;       // mass, centre of mass and inertia, body frame
  std::vector<Matrix3> secondMoment;      // Σ_C = ∫ s sᵀ dm about the centre of mass, body axes, kg·m²
  std::vector<JointLimits> limits;
  std::vector<std::string> jointNames;
  std::vector<std::string> bodyNames;
  std::vector<int> userIndex;             // userIndex[i]: place of joint i in the user's joint order
  std::vector<Frame> frames;              // every link of the description, in its document order
  Vector3 gravity{0, 0, -9.81};           // m/s², base frame
  // The evaluator's compiled form of the fields above but gravity (evaluator.hpp), made by
  // buildModel and attachPayload; shared by copies, which may change gravity freely.
  std::shared_ptr<const EvaluatorLayout> evaluatorLayout;
};

// Pseudo-inertia J = [[m c cᵀ + ½ tr(I_C) 𝟙 − I_C, m c], [m cᵀ, m]] (MATH.md §4, eq. 9).
Matrix4 pseudoInertia(const MassProperties& body);

// The inverse of pseudoInertia(): mass, centre of mass and inertia from J.
MassProperties massProperties(const Matrix4& pseudoInertia);

// Builds the model from specs in the user's joint order (each parent an index into the
// same list): sorts them topologically, keeping the user's order where it already is one,
// and derives twists and pseudo-inertias. Throws std::invalid_argument naming the joint
// (cycle, bad parent, zero axis, negative mass, inertia that is not physical).
// Frames name their body by its spec index (or -1); buildModel renumbers them.
Model buildModel(const std::vector<JointSpec>& joints, const Vector3& gravity,
                 const std::vector<Frame>& frames = {});

// The frame (URDF link) named `name`, or nullptr: the one lookup of frames by name.
const Frame* findFrame(const Model& model, std::string_view name);

// What keeps `inertia` (about the centre of mass, kg·m²) from being a rigid body's, for a
// message: "" if nothing; else that it is not finite, not symmetric, not positive
// semidefinite, or that its principal moments break the triangle inequality I1 + I2 >= I3
// (each to a relative tolerance of 1e-9 of the trace). The one check of the loader and the engine.
std::string inertiaProblem(const Matrix3& inertia);

// Rigidly attaches a payload to a body (mass properties in that body's frame): the
// pseudo-inertias add (MATH.md §4). Throws std::invalid_argument for an impossible payload.
void attachPayload(Model& model, int body, const MassProperties& payload);

// Joint-indexed values between the user's joint order (the URDF text's) and the model's
// (topological), the only two places that read userIndex. Into a given place: Eigen vectors,
// rows or columns of matrices (nothing allocated), std::vector; sizes are the caller's.
template <class User, class Internal>
void toModelOrder(const Model& model, const User& user, Internal&& internal) {
  assert(static_cast<int>(user.size()) == model.nq && static_cast<int>(internal.size()) == model.nq);
  for (int i = 0; i < model.nq; ++i) internal[i] = user[model.userIndex[i]];
}
template <class Internal, class User>
void toUserOrder(const Model& model, const Internal& internal, User&& user) {
  assert(static_cast<int>(user.size()) == model.nq && static_cast<int>(internal.size()) == model.nq);
  for (int i = 0; i < model.nq; ++i) user[model.userIndex[i]] = internal[i];
}
// The same into a new vector; throws std::invalid_argument for a size other than nq.
Eigen::VectorXd toModelOrder(const Model& model, const Eigen::VectorXd& user);
Eigen::VectorXd toUserOrder(const Model& model, const Eigen::VectorXd& internal);

}  // namespace appell::engine
