// Small 3D / 6D helpers shared by the engine's algorithms. Twists are (ω, v) with v the
// velocity of the point at the base origin; wrenches are (n, f) with n the moment about it.
#pragma once

#include <cmath>

#include "engine/model.hpp"

namespace appell::engine {

// (v×): the matrix of the cross product with v.
inline Matrix3 skew(const Vector3& v) {
  Matrix3 s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// vee(M − Mᵀ): the axial vector of twice the skew part of M.
inline Vector3 veeOfSkewPart(const Matrix3& m) {
  return {m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)};
}

inline Vector3 angular(const Vector6& x) { return x.head<3>(); }
inline Vector3 linear(const Vector6& x) { return x.tail<3>(); }

inline Vector6 twist(const Vector3& w, const Vector3& v) {
  Vector6 x;
  x << w, v;
  return x;
}

// ξ̂ = [[ω×, v], [0, 0]] (MATH.md §1).
inline Matrix4 twistMatrix(const Vector6& x) {
  Matrix4 m = Matrix4::Zero();
  m.topLeftCorner<3, 3>() = skew(angular(x));
  m.topRightCorner<3, 1>() = linear(x);
  return m;
}

// Ad_G ξ = G ξ̂ G⁻¹ for a rigid motion G = (R, p): (R ω, R v + p × R ω).
inline Vector6 adjoint(const Eigen::Isometry3d& g, const Vector6& x) {
  const Vector3 w = g.linear() * angular(x);
  return twist(w, g.linear() * linear(x) + g.translation().cross(w));
}

// ad_a b = [â, b̂] (matrix commutator) for twists: (ω_a × ω_b, ω_a × v_b + v_a × ω_b).
inline Vector6 lieBracket(const Vector6& a, const Vector6& b) {
  return twist(angular(a).cross(angular(b)),
               angular(a).cross(linear(b)) + linear(a).cross(angular(b)));
}

// The pairing of a twist with a wrench: ω·n + v·f (power, or a generalized force).
inline double pairing(const Vector6& x, const Vector6& w) { return x.dot(w); }

// exp(ξ̂ q) for a unit screw: Rodrigues for the rotation, (I − R)(ω × v) + ω (ω·v) q for
// the translation; a pure translation v q when ω = 0 (MATH.md §1).
inline Eigen::Isometry3d screwMotion(JointType type, const Vector6& x, double q) {
  Eigen::Isometry3d g = Eigen::Isometry3d::Identity();
  if (type == JointType::kPrismatic) {
    g.translation() = linear(x) * q;
    return g;
  }
  const Vector3 w = angular(x), v = linear(x);
  const Matrix3 k = skew(w);
  const Matrix3 r = Matrix3::Identity() + std::sin(q) * k + (1 - std::cos(q)) * k * k;
  g.linear() = r;
  g.translation() = (Matrix3::Identity() - r) * w.cross(v) + w * (w.dot(v) * q);
  return g;
}

// C(n, k) for the Leibniz and Faà di Bruno sums; n stays small (orders of derivatives).
inline double binomial(int n, int k) {
  double c = 1;
  for (int i = 1; i <= k; ++i) c = c * (n - k + i) / i;
  return c;
}

}  // namespace appell::engine
