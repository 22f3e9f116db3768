// Model construction: topological sort, validation, twists and pseudo-inertias (MATH.md §1, §4).
#include "engine/model.hpp"

#include <algorithm>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "engine/evaluator.hpp"

namespace appell::engine {
namespace {

// Relative tolerance for the physical checks on an inertia tensor (symmetry, PSD, triangle).
constexpr double kInertiaRelTol = 1e-9;
constexpr double kInertiaAbsTol = 1e-12;
// How far the rotation part of pose0 may be from orthonormal.
constexpr double kRotationTol = 1e-9;

[[noreturn]] void fail(const JointSpec& spec, const std::string& what) {
  throw std::invalid_argument("joint '" + spec.jointName + "': " + what);
}

double inertiaTolerance(const Matrix3& inertia) { return kInertiaRelTol * std::abs(inertia.trace()) + kInertiaAbsTol; }

void requireSize(const Eigen::VectorXd& v, int size, const char* what) {
  if (v.size() != size)
    throw std::invalid_argument("expected " + std::to_string(size) + " " + what + ", got " + std::to_string(v.size()));
}

std::string formatMoments(const Vector3& moments) {
  std::ostringstream out;
  out << "(" << moments(0) << ", " << moments(1) << ", " << moments(2) << ")";
  return out.str();
}

// Rejects a body that cannot exist: negative or non-finite mass or centre of mass, or an
// inertia that inertiaProblem() names.
void checkBody(const JointSpec& spec) {
  const MassProperties& body = spec.body;
  if (!std::isfinite(body.mass) || body.mass < 0) {
    std::ostringstream out;
    out << "body '" << spec.bodyName << "': mass must be finite and >= 0, got " << body.mass;
    fail(spec, out.str());
  }
  if (!body.com.allFinite()) fail(spec, "body '" + spec.bodyName + "': centre of mass is not finite");
  if (const std::string problem = inertiaProblem(body.inertia); !problem.empty())
    fail(spec, "body '" + spec.bodyName + "': " + problem);
}

void checkSpec(const JointSpec& spec) {
  if (spec.type != JointType::kRevolute && spec.type != JointType::kPrismatic) {
    fail(spec, "unknown joint type");
  }
  if (!spec.axis.allFinite()) fail(spec, "axis is not finite");
  if (spec.axis.norm() == 0) fail(spec, "axis is zero");
  if (!spec.point.allFinite()) fail(spec, "point on the axis is not finite");
  if (!spec.pose0.matrix().allFinite()) fail(spec, "initial pose is not finite");
  const Matrix3 rotation = spec.pose0.linear();
  if ((rotation.transpose() * rotation - Matrix3::Identity()).cwiseAbs().maxCoeff() > kRotationTol ||
      rotation.determinant() < 0) {
    fail(spec, "initial pose has a rotation part that is not a rotation");
  }
  checkBody(spec);
  const JointLimits& limits = spec.limits;
  if (std::isnan(limits.lower) || std::isnan(limits.upper) || limits.lower > limits.upper) {
    std::ostringstream out;
    out << "limits must satisfy lower <= upper, got [" << limits.lower << ", " << limits.upper << "]";
    fail(spec, out.str());
  }
  if (std::isnan(limits.velocity) || limits.velocity < 0) fail(spec, "velocity limit must be >= 0");
  if (std::isnan(limits.effort) || limits.effort < 0) fail(spec, "effort limit must be >= 0");
}

// Stable topological order: repeatedly the earliest spec whose parent is already placed.
// Returns order[i] = the user index of model body i.
std::vector<int> topologicalOrder(const std::vector<JointSpec>& joints) {
  const int n = static_cast<int>(joints.size());
  for (const JointSpec& spec : joints) {
    if (spec.parent < -1 || spec.parent >= n) {
      fail(spec, "parent index " + std::to_string(spec.parent) + " is out of range [-1, " +
                     std::to_string(n) + ")");
    }
  }
  std::vector<int> order;
  order.reserve(n);
  std::vector<bool> placed(n, false);
  while (static_cast<int>(order.size()) < n) {
    int next = -1;
    for (int j = 0; j < n && next < 0; ++j) {
      if (!placed[j] && (joints[j].parent == -1 || placed[joints[j].parent])) next = j;
    }
    if (next < 0) {
      // Everything left waits on something unplaced: a cycle. Name the first joint left.
      for (int j = 0; j < n; ++j) {
        if (!placed[j]) fail(joints[j], "its parent chain is a cycle (never reaches the base)");
      }
    }
    placed[next] = true;
    order.push_back(next);
  }
  return order;
}

// Sets body i's mass properties and what derives from them: J_i (eq. 9) and Σ_C (MATH.md §7).
void setBody(Model& model, int i, MassProperties body) {
  body.inertia = 0.5 * (body.inertia + body.inertia.transpose());
  model.pseudoInertia[i] = pseudoInertia(body);
  // Σ_C = ½ tr(I_C) 𝟙 − I_C (MATH.md §7).
  model.secondMoment[i] = 0.5 * body.inertia.trace() * Matrix3::Identity() - body.inertia;
  model.body[i] = body;
}

}  // namespace

// J = [[m c cᵀ + ½ tr(I_C) 𝟙 − I_C, m c], [m cᵀ, m]] (MATH.md §4, eq. 9).
Matrix4 pseudoInertia(const MassProperties& body) {
  const double m = body.mass;
  const Vector3& c = body.com;
  Matrix4 j = Matrix4::Zero();
  j.topLeftCorner<3, 3>() =
      m * c * c.transpose() + 0.5 * body.inertia.trace() * Matrix3::Identity() - body.inertia;
  j.topRightCorner<3, 1>() = m * c;
  j.bottomLeftCorner<1, 3>() = m * c.transpose();
  j(3, 3) = m;
  return j;
}

// Inverse of eq. (9): m = J₃₃, c = J[0:3,3]/m, Σ_C = Σ − m c cᵀ, I_C = tr(Σ_C) 𝟙 − Σ_C. Without
// mass (a rotor's inertia on a massless link) c is 0 and I_C = tr(Σ) 𝟙 − Σ: J is linear in what
// it holds, so that is the limit m → 0 of a body of that inertia.
MassProperties massProperties(const Matrix4& pseudoInertia) {
  MassProperties body;
  const double m = pseudoInertia(3, 3);
  body.mass = m;
  if (m != 0) body.com = pseudoInertia.topRightCorner<3, 1>() / m;
  const Matrix3 secondMoment =
      pseudoInertia.topLeftCorner<3, 3>() - m * body.com * body.com.transpose();
  body.inertia = secondMoment.trace() * Matrix3::Identity() - secondMoment;
  return body;
}

Model buildModel(const std::vector<JointSpec>& joints, const Vector3& gravity, const std::vector<Frame>& frames) {
  if (!gravity.allFinite()) throw std::invalid_argument("gravity is not finite");
  for (const JointSpec& spec : joints) checkSpec(spec);
  const std::vector<int> order = topologicalOrder(joints);
  const int n = static_cast<int>(joints.size());

  std::vector<int> modelIndex(n);  // user index -> model index
  for (int i = 0; i < n; ++i) modelIndex[order[i]] = i;

  Model model;
  model.nq = n;
  model.gravity = gravity;
  model.parent.reserve(n);
  model.pseudoInertia.resize(n);
  model.secondMoment.resize(n);
  model.body.resize(n);
  for (int i = 0; i < n; ++i) {
    const JointSpec& spec = joints[order[i]];
    const double delta = spec.type == JointType::kRevolute ? 1.0 : 0.0;  // Δ_j
    const Vector3 k = spec.axis.normalized();
    // ξ_j = (Δ k, Δ p×k + (1−Δ) k) (MATH.md §1, eq. 13).
    Vector6 twist;
    twist.head<3>() = delta * k;
    twist.tail<3>() = delta * spec.point.cross(k) + (1.0 - delta) * k;

    model.parent.push_back(spec.parent < 0 ? -1 : modelIndex[spec.parent]);
    model.jointType.push_back(spec.type);
    model.jointTwist.push_back(twist);
    model.pose0.push_back(spec.pose0);
    setBody(model, i, spec.body);
    model.limits.push_back(spec.limits);
    model.jointNames.push_back(spec.jointName);
    model.bodyNames.push_back(spec.bodyName);
    model.documentIndex.push_back(order[i]);
  }
  // Coordinates: the specs that mimic none, in the specs' (the URDF text's) order.
  std::vector<int> coordinateOfSpec(n, -1);
  for (int s = 0; s < n; ++s) {
    if (joints[s].mimic >= 0) continue;
    coordinateOfSpec[s] = model.dof++;
    model.leader.push_back(modelIndex[s]);
  }
  for (int i = 0; i < n; ++i) {
    const JointSpec& spec = joints[order[i]];
    const bool follows = spec.mimic >= 0;
    if (follows && (spec.mimic >= n || joints[spec.mimic].mimic >= 0))
      fail(spec, "mimics spec " + std::to_string(spec.mimic) + ", which is not a joint that mimics none");
    if (!std::isfinite(spec.multiplier) || !std::isfinite(spec.offset)) fail(spec, "mimic multiplier or offset is not finite");
    model.coordinate.push_back(coordinateOfSpec[follows ? spec.mimic : order[i]]);
    model.multiplier.push_back(follows ? spec.multiplier : 1.0);
    model.offset.push_back(follows ? spec.offset : 0.0);
  }
  for (Frame frame : frames) {
    if (frame.body < -1 || frame.body >= n) throw std::invalid_argument("frame '" + frame.name + "': no such body");
    if (frame.body >= 0) frame.body = modelIndex[frame.body];
    model.frames.push_back(std::move(frame));
  }
  model.evaluatorLayout = compileEvaluatorLayout(model);
  return model;
}

void attachPayload(Model& model, int body, const MassProperties& payload) {
  if (body < 0 || body >= model.nq) throw std::invalid_argument("payload: no such body");
  JointSpec check;
  check.jointName = model.jointNames[body];
  check.bodyName = "payload";
  check.body = payload;
  checkBody(check);
  setBody(model, body, massProperties(model.pseudoInertia[body] + pseudoInertia(payload)));
  model.evaluatorLayout = compileEvaluatorLayout(model);
}

const Frame* findFrame(const Model& model, std::string_view name) {
  for (const Frame& f : model.frames)
    if (f.name == name) return &f;
  return nullptr;
}

Vector3 principalMoments(const Matrix3& inertia) {
  return Eigen::SelfAdjointEigenSolver<Matrix3>(0.5 * (inertia + inertia.transpose()), Eigen::EigenvaluesOnly)
      .eigenvalues();
}

std::string inertiaProblem(const Matrix3& inertia) {
  if (!inertia.allFinite()) return "inertia is not finite";
  const double tol = inertiaTolerance(inertia);
  if ((inertia - inertia.transpose()).cwiseAbs().maxCoeff() > tol) return "inertia is not symmetric";
  const Vector3 moments = principalMoments(inertia);
  if (moments(0) < -tol) return "inertia is not positive semidefinite (principal moments " + formatMoments(moments) + ")";
  return "";
}

bool movesNothing(const MassProperties& body) { return body.mass == 0 && body.inertia.isZero(0.0); }

bool movesNothing(const Model& model) {
  return std::all_of(model.body.begin(), model.body.end(), [](const MassProperties& b) { return movesNothing(b); });
}

std::string inertiaNotPhysical(const Matrix3& inertia, double mass) {
  const Vector3 moments = principalMoments(inertia);
  if (moments(0) + moments(1) < moments(2) - inertiaTolerance(inertia))
    return "principal moments " + formatMoments(moments) + " break the triangle inequality I1 + I2 >= I3";
  if (mass > 0 && moments(2) == 0) {
    std::ostringstream out;
    out << "inertia is zero with a mass of " << mass << " kg";
    return out.str();
  }
  if (mass == 0 && moments(2) > 0) return "an inertia without mass (principal moments " + formatMoments(moments) + ")";
  return "";
}

std::vector<MimicJoint> mimicJoints(const Model& model) {
  std::vector<int> byDocument(model.nq);  // joints in the URDF text's order
  for (int i = 0; i < model.nq; ++i) byDocument[model.documentIndex[i]] = i;
  std::vector<MimicJoint> out;
  for (int i : byDocument) {
    const int leader = model.leader[model.coordinate[i]];
    if (leader != i)
      out.push_back({model.jointNames[i], model.jointNames[leader], model.multiplier[i], model.offset[i], model.coordinate[i],
                     model.jointType[i], model.limits[i]});
  }
  return out;
}

std::vector<std::string> coordinateNames(const Model& model) {
  std::vector<std::string> names(model.dof);
  toCoordinateOrder(model, model.jointNames, names);
  return names;
}

Eigen::VectorXd toJointValues(const Model& model, const Eigen::VectorXd& u, int order) {
  requireSize(u, model.dof, "coordinate values");
  Eigen::VectorXd q(model.nq);
  toJointValues(model, u, order, q);
  return q;
}

Eigen::VectorXd toCoordinateForces(const Model& model, const Eigen::VectorXd& perJoint) {
  requireSize(perJoint, model.nq, "joint values");
  Eigen::VectorXd out(model.dof);
  toCoordinateForces(model, perJoint, out);
  return out;
}

}  // namespace appell::engine
