// Small 3D types over a scalar S that is either double (one sample) or Lanes (kLanes
// samples side by side in one SIMD register): the fused evaluation is written once for both.
// One sample's vectors are packed too (Vec3<double>, at the end).
#pragma once

namespace appell::engine {

// Samples side by side: as many doubles as the vector registers the evaluator's kernel is
// built for hold (APPELL_LANES, set by the build: 8 with AVX-512, 4 with AVX2, 2 with SSE2).
#ifndef APPELL_LANES
#define APPELL_LANES 2
#endif
inline constexpr int kLanes = APPELL_LANES;
// A class, not a bare vector typedef: its alignment is part of the type in every file, also
// in those built without the kernel's vector extensions (a typedef's alignment is dropped
// when it is a template argument, e.g. in std::vector<Vec3<Lanes>>).
struct alignas(kLanes * sizeof(double)) Lanes {
  typedef double Register __attribute__((vector_size(kLanes * sizeof(double))));
  Register v;
  double operator[](int l) const { return v[l]; }
  double& operator[](int l) { return v[l]; }
};
inline Lanes operator+(const Lanes& a, const Lanes& b) { return {a.v + b.v}; }
inline Lanes operator-(const Lanes& a, const Lanes& b) { return {a.v - b.v}; }
inline Lanes operator*(const Lanes& a, const Lanes& b) { return {a.v * b.v}; }
inline Lanes operator+(const Lanes& a, double b) { return {a.v + b}; }
inline Lanes operator*(double a, const Lanes& b) { return {a * b.v}; }
inline Lanes operator*(const Lanes& a, double b) { return {a.v * b}; }
inline Lanes& operator+=(Lanes& a, const Lanes& b) { return a = a + b; }
inline Lanes& operator-=(Lanes& a, const Lanes& b) { return a = a - b; }

inline double lane(double x, int) { return x; }
inline double lane(const Lanes& x, int l) { return x[l]; }

// A 3-vector: for Lanes, one register per component (kLanes samples); for one sample,
// Vec3<double> below packs (x, y, z, 0) into one 4-double register.
template <class S>
struct Vec3 {
  S x, y, z;
};

template <class S>
inline Vec3<S> operator+(const Vec3<S>& a, const Vec3<S>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class S>
inline Vec3<S> operator-(const Vec3<S>& a, const Vec3<S>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class S, class T>
inline Vec3<S> operator*(const T& k, const Vec3<S>& a) {
  return {k * a.x, k * a.y, k * a.z};
}
template <class S>
inline Vec3<S>& operator+=(Vec3<S>& a, const Vec3<S>& b) {
  a.x += b.x;
  a.y += b.y;
  a.z += b.z;
  return a;
}
template <class S>
inline Vec3<S> cross(const Vec3<S>& a, const Vec3<S>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class S>
inline S dot(const Vec3<S>& a, const Vec3<S>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
// a·b + c·d
template <class S>
inline S dotSum(const Vec3<S>& a, const Vec3<S>& b, const Vec3<S>& c, const Vec3<S>& d) {
  return dot(a, b) + dot(c, d);
}
// Σ_j k_j a_j²
template <class S>
inline S weightedSquares(const double (&k)[3], const Vec3<S>& a) {
  return k[0] * a.x * a.x + k[1] * a.y * a.y + k[2] * a.z * a.z;
}
template <class S>
inline Vec3<S> zero3() {
  return {S{} + 0.0, S{} + 0.0, S{} + 0.0};
}
template <class S>
inline Vec3<S> broadcast(const double (&v)[3]) {
  return {S{} + v[0], S{} + v[1], S{} + v[2]};
}

// A 3×3 matrix by columns.
template <class S>
struct Mat3 {
  Vec3<S> col[3];
};

template <class S>
inline Vec3<S> operator*(const Mat3<S>& m, const Vec3<S>& v) {
  return v.x * m.col[0] + v.y * m.col[1] + v.z * m.col[2];
}
// mᵀ v
template <class S>
inline Vec3<S> transposeTimes(const Mat3<S>& m, const Vec3<S>& v) {
  return {dot(m.col[0], v), dot(m.col[1], v), dot(m.col[2], v)};
}
// A constant matrix (row-major double[3][3]).
template <class S>
inline Mat3<S> constantMatrix(const double (&c)[3][3]) {
  Mat3<S> m;
  for (int j = 0; j < 3; ++j) {
    const double column[3] = {c[0][j], c[1][j], c[2][j]};
    m.col[j] = broadcast<S>(column);
  }
  return m;
}
// m · c for a constant matrix c (row-major double[3][3]).
template <class S>
inline Mat3<S> timesConstant(const Mat3<S>& m, const double (&c)[3][3]) {
  Mat3<S> r;
  for (int j = 0; j < 3; ++j) r.col[j] = c[0][j] * m.col[0] + c[1][j] * m.col[1] + c[2][j] * m.col[2];
  return r;
}
// (w×) m: the cross product with w applied to each column.
template <class S>
inline Mat3<S> crossColumns(const Vec3<S>& w, const Mat3<S>& m) {
  return {{cross(w, m.col[0]), cross(w, m.col[1]), cross(w, m.col[2])}};
}
// (w×)
template <class S>
inline Mat3<S> skew(const Vec3<S>& w) {
  const S zero = S{} + 0.0;
  return {{{zero, w.z, -1.0 * w.y}, {-1.0 * w.z, zero, w.x}, {w.y, -1.0 * w.x, zero}}};
}
// (a×)(b×) = b aᵀ − (a·b) 𝟙
template <class S>
inline Mat3<S> skewTimesSkew(const Vec3<S>& a, const Vec3<S>& b) {
  const S ab = dot(a, b);
  Mat3<S> m = {{a.x * b, a.y * b, a.z * b}};
  m.col[0].x -= ab;
  m.col[1].y -= ab;
  m.col[2].z -= ab;
  return m;
}
// Σ_j σ_j (e_j × a_j), a_j the columns of A: ∫ s × (A s) dm for the diagonal second moment σ.
template <class S>
inline Vec3<S> momentWithIdentity(const double (&sigma)[3], const Mat3<S>& a) {
  return {sigma[1] * a.col[1].z - sigma[2] * a.col[2].y, sigma[2] * a.col[2].x - sigma[0] * a.col[0].z,
          sigma[0] * a.col[0].y - sigma[1] * a.col[1].x};
}
// Σ_j σ_j (a_j × b_j) = ∫ (A s) × (B s) dm.
template <class S>
inline Vec3<S> momentOfColumns(const double (&sigma)[3], const Mat3<S>& a, const Mat3<S>& b) {
  return sigma[0] * cross(a.col[0], b.col[0]) + sigma[1] * cross(a.col[1], b.col[1]) +
         sigma[2] * cross(a.col[2], b.col[2]);
}
// ½ ∫ |c' + A s|² dm = ½ (m |c'|² + Σ_j σ_j |a_j|²)
template <class S>
inline S kineticOf(double mass, const double (&sigma)[3], const Vec3<S>& comRate, const Mat3<S>& a) {
  return 0.5 * (mass * dot(comRate, comRate) + sigma[0] * dot(a.col[0], a.col[0]) +
                sigma[1] * dot(a.col[1], a.col[1]) + sigma[2] * dot(a.col[2], a.col[2]));
}

// One sample's 3-vector in one register, (x, y, z, 0): a sum or a scaling is one
// instruction, a cross product three shuffles and two multiplies. The fourth lane stays 0.
template <>
struct alignas(4 * sizeof(double)) Vec3<double> {
  typedef double Register __attribute__((vector_size(4 * sizeof(double))));
  Register p;
};
// Its operations are in packed.hpp, which only the kernel includes (they need its vector ISA).

}  // namespace appell::engine
