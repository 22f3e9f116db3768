// Small 3D types over a scalar S that is either double (one sample) or Lanes (kLanes
// samples side by side in one SIMD register): the fused evaluation is written once for both.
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

}  // namespace appell::engine
