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
  // <mimic>: q = multiplier · q_leader + offset, leader = index of a spec that mimics none.
  int mimic = -1;
  double multiplier = 1;
  double offset = 0;                      // rad or m
};

// Something in a description (or in how it is loaded) that is computed as given but that the
// user should know: an inertia no rigid body has, a mimic joint held instead of following.
struct ModelWarning {
  std::string kind;     // "inertia_not_physical", "mimic_held"
  std::string link;     // the URDF link ("" for a joint's warning)
  std::string message;  // what is wrong, with the numbers
  Vector3 principalMoments = Vector3::Zero();  // of the link's inertia, ascending, kg·m²
  std::string joint = {};                      // the URDF joint ("" for a link's warning)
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
  // The independent coordinates u that requests and responses hold: the joints that mimic no
  // other, in the URDF text's order. Joint i moves by q_i = multiplier[i] · u[coordinate[i]] +
  // offset[i] (1 and 0 unless it mimics), so q_i^(k) = multiplier[i] · u^(k) for k >= 1.
  int dof = 0;                            // independent coordinates
  std::vector<int> coordinate;            // per joint: the coordinate that moves it
  std::vector<double> multiplier;         // per joint
  std::vector<double> offset;             // per joint, rad or m
  std::vector<int> leader;                // per coordinate: the joint that is it
  std::vector<int> documentIndex;         // per joint: its place among the movable joints of the URDF text
  std::vector<std::string> immobileJoints;  // the description's joints that do not move here: fixed, locked, off the chain
  std::vector<ModelWarning> warnings;     // what the loader accepted but flags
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

// What keeps `inertia` (about the centre of mass, kg·m²) from being computed with, for a
// message: "" if nothing; else that it is not finite, not symmetric or not positive
// semidefinite (to a relative tolerance of 1e-9 of the trace). The engine's one check.
std::string inertiaProblem(const Matrix3& inertia);

// Why no rigid body of `mass` has `inertia` though it can be computed with, for a message: ""
// if it can; else that its principal moments break the triangle inequality I1 + I2 >= I3, that
// it is zero with a mass > 0, or non-zero with none (a rotor modelled as a massless link). Real descriptions carry such values (loaders warn of them).
std::string inertiaNotPhysical(const Matrix3& inertia, double mass);

// Whether a body has neither mass nor inertia, and whether no moving body has either (a
// description without <inertial>).
bool movesNothing(const MassProperties& body);
bool movesNothing(const Model& model);

// The principal moments of a symmetric inertia, ascending.
Vector3 principalMoments(const Matrix3& inertia);

// Rigidly attaches a payload to a body (mass properties in that body's frame): the
// pseudo-inertias add (MATH.md §4). Throws std::invalid_argument for an impossible payload.
void attachPayload(Model& model, int body, const MassProperties& payload);

// Joint-indexed values (model order, topological) and the user's coordinates (URDF text order,
// mimics folded in): the only readers of coordinate, multiplier, offset, leader and
// documentIndex (and mimicJoints). Into a given place (Eigen vectors, rows or columns, std::vector; nothing
// allocated); sizes are the caller's: dof for coordinates, nq for joints.
//
// The joints' values of derivative order k (0 = positions) from the coordinates'.
template <class Coordinates, class Joints>
void toJointValues(const Model& model, const Coordinates& u, int order, Joints&& q) {
  assert(static_cast<int>(u.size()) == model.dof && static_cast<int>(q.size()) == model.nq);
  for (int i = 0; i < model.nq; ++i)
    q[i] = model.multiplier[i] * u[model.coordinate[i]] + (order == 0 ? model.offset[i] : 0.0);
}
// Generalized forces or energy gradients of the joints as those of the coordinates, by virtual
// work: each coordinate's is Σ multiplier[i] · joint i's over the joints it moves.
template <class Joints, class Coordinates>
void toCoordinateForces(const Model& model, const Joints& perJoint, Coordinates&& out) {
  assert(static_cast<int>(out.size()) == model.dof && static_cast<int>(perJoint.size()) == model.nq);
  if (model.dof == model.nq) {  // no mimic joints: each coordinate is one joint, its multiplier 1
    for (int c = 0; c < model.dof; ++c) out[c] = 0.0 + perJoint[model.leader[c]];  // the same bits as the sum below
    return;
  }
  for (int c = 0; c < model.dof; ++c) out[c] = 0;
  for (int i = 0; i < model.nq; ++i) out[model.coordinate[i]] += model.multiplier[i] * perJoint[i];
}
// A joint-space matrix of the kinetic energy's form (the mass matrix) as that of the
// coordinates: Sᵀ M S, with S_ic = multiplier[i] where coordinate[i] = c.
template <class JointMatrix, class CoordinateMatrix>
void toCoordinateMatrix(const Model& model, const JointMatrix& perJoint, CoordinateMatrix&& out) {
  assert(static_cast<int>(out.rows()) == model.dof && static_cast<int>(perJoint.rows()) == model.nq);
  out.setZero();
  for (int i = 0; i < model.nq; ++i)
    for (int j = 0; j < model.nq; ++j)
      out(model.coordinate[i], model.coordinate[j]) += model.multiplier[i] * model.multiplier[j] * perJoint(i, j);
}
// A joint property (name, type, limits) per coordinate: its leader joint's.
template <class Joints, class Coordinates>
void toCoordinateOrder(const Model& model, const Joints& perJoint, Coordinates&& out) {
  assert(static_cast<int>(out.size()) == model.dof && static_cast<int>(perJoint.size()) == model.nq);
  for (int c = 0; c < model.dof; ++c) out[c] = perJoint[model.leader[c]];
}
// Per moving link (every joint, followers included) in the URDF text's order.
template <class Joints, class Document>
void toDocumentOrder(const Model& model, const Joints& perJoint, Document&& out) {
  assert(static_cast<int>(out.size()) == model.nq && static_cast<int>(perJoint.size()) == model.nq);
  for (int i = 0; i < model.nq; ++i) out[model.documentIndex[i]] = perJoint[i];
}
// The joints that mimic another, in the URDF text's order, with their coordinate's leader.
struct MimicJoint {
  std::string joint, leader;
  double multiplier = 1, offset = 0;  // q_joint = multiplier · q_leader + offset
  int coordinate = -1;                // the leader's place among the coordinates
  JointType type = JointType::kRevolute;
  JointLimits limits;                 // the mimic joint's own
};
std::vector<MimicJoint> mimicJoints(const Model& model);

// The coordinates' joint names (the URDF's joints that mimic none, in its order).
std::vector<std::string> coordinateNames(const Model& model);

// The same into new vectors; throw std::invalid_argument for a size other than dof or nq.
Eigen::VectorXd toJointValues(const Model& model, const Eigen::VectorXd& u, int order = 0);
Eigen::VectorXd toCoordinateForces(const Model& model, const Eigen::VectorXd& perJoint);

}  // namespace appell::engine
