// Small 3D types over a scalar S that is either double (one sample) or Lanes (kLanes
// samples side by side in one SIMD register, lanes.hpp): the fused evaluation is written once
// for both. With AVX (4 or 8 lanes) one sample's 3-vectors are packed too: Vec3<double> holds
// (x, y, z, 0) in one 4-double register, with its own operations at the end. Included by the evaluator's files
// only; the packed operations return vector registers, whose calling convention depends on
// the instruction set a file is built for, so they are called from the kernel alone.
#pragma once

#include "engine/lanes.hpp"

// In files built without AVX (all but the kernel's), GCC notes that returning the 4- and
// 8-double vectors has another calling convention; every caller is in the kernel's own file.
// (Not popped: GCC reports it where the kernel's templates are instantiated, at its end.)
#pragma GCC diagnostic ignored "-Wpsabi"

namespace appell::engine {

// A 3-vector: for Lanes, one register per component (kLanes samples); for one sample with
// AVX, Vec3<double> below packs (x, y, z, 0) into one 4-double register.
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
  return {splat<S>(0), splat<S>(0), splat<S>(0)};
}
template <class S>
inline Vec3<S> broadcast(const double (&v)[3]) {
  return {splat<S>(v[0]), splat<S>(v[1]), splat<S>(v[2])};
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
  const S zero = splat<S>(0);
  return {{{zero, w.z, -w.y}, {-w.z, zero, w.x}, {w.y, -w.x, zero}}};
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
// mᵀ
template <class S>
inline Mat3<S> transpose(const Mat3<S>& m) {
  return {{{m.col[0].x, m.col[1].x, m.col[2].x}, {m.col[0].y, m.col[1].y, m.col[2].y}, {m.col[0].z, m.col[1].z, m.col[2].z}}};
}
// a bᵀ
template <class S>
inline Mat3<S> outer(const Vec3<S>& a, const Vec3<S>& b) {
  return {{b.x * a, b.y * a, b.z * a}};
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
// Only where 4-double registers exist (AVX: the build's 4 or 8 lanes, for every file alike);
// with SSE2 alone they would be emulated in pairs and passed through memory, several times
// slower than the three scalars of the general Vec3.
#if APPELL_LANES >= 4
template <>
struct alignas(4 * sizeof(double)) Vec3<double> {
  typedef double Register __attribute__((vector_size(4 * sizeof(double))));
  Register p;
};

// --- Vec3<double>: the packed operations ------------------------------------------------

// Lane 3 is 0 while the values are finite; an infinite component can make it NaN (∞·0), which
// the shuffles of skew and momentWithIdentity may carry into a component: the result is
// non-finite either way (a request rejects it), only ∞ may read as NaN.
using Packed = Vec3<double>;
using PackedRegister = Packed::Register;

template <int i, int j, int k>
inline PackedRegister shuffle(const PackedRegister& a) {
  return __builtin_shufflevector(a, a, i, j, k, 3);
}
template <int i>
inline PackedRegister spread(const PackedRegister& a) {  // lane i in every lane
  return __builtin_shufflevector(a, a, i, i, i, i);
}
inline double sum3(const PackedRegister& a) { return a[0] + a[1] + a[2]; }

inline Packed operator+(const Packed& a, const Packed& b) { return {a.p + b.p}; }
inline Packed operator-(const Packed& a, const Packed& b) { return {a.p - b.p}; }
inline Packed operator*(double k, const Packed& a) { return {k * a.p}; }
inline Packed& operator+=(Packed& a, const Packed& b) {
  a.p += b.p;
  return a;
}
// a × b = yzx(a ∘ yzx(b) − yzx(a) ∘ b)
inline Packed cross(const Packed& a, const Packed& b) {
  return {shuffle<1, 2, 0>(a.p * shuffle<1, 2, 0>(b.p) - shuffle<1, 2, 0>(a.p) * b.p)};
}
inline double dot(const Packed& a, const Packed& b) { return sum3(a.p * b.p); }
inline double dotSum(const Packed& a, const Packed& b, const Packed& c, const Packed& d) {
  return sum3(a.p * b.p + c.p * d.p);
}
inline double weightedSquares(const double (&k)[3], const Packed& a) {
  return sum3(PackedRegister{k[0], k[1], k[2], 0.0} * a.p * a.p);
}
template <>
inline Packed zero3<double>() {
  return {PackedRegister{}};
}
template <>
inline Packed broadcast<double>(const double (&v)[3]) {
  return {PackedRegister{v[0], v[1], v[2], 0.0}};
}
inline Packed operator*(const Mat3<double>& m, const Packed& v) {
  return {spread<0>(v.p) * m.col[0].p + spread<1>(v.p) * m.col[1].p + spread<2>(v.p) * m.col[2].p};
}
// mᵀ by shuffles (repeated transposes of one matrix are shared once inlined)
inline Mat3<double> transpose(const Mat3<double>& m) {
  const PackedRegister xy01 = __builtin_shufflevector(m.col[0].p, m.col[1].p, 0, 4, 2, 6);  // x0 x1 z0 z1
  const PackedRegister yw01 = __builtin_shufflevector(m.col[0].p, m.col[1].p, 1, 5, 3, 7);  // y0 y1 0 0
  const PackedRegister& c2 = m.col[2].p;
  return {{{__builtin_shufflevector(xy01, c2, 0, 1, 4, 7)}, {__builtin_shufflevector(yw01, c2, 0, 1, 5, 7)},
           {__builtin_shufflevector(xy01, c2, 2, 3, 6, 7)}}};
}
inline Packed transposeTimes(const Mat3<double>& m, const Packed& v) { return transpose(m) * v; }
inline Mat3<double> outer(const Packed& a, const Packed& b) {
  return {{{spread<0>(b.p) * a.p}, {spread<1>(b.p) * a.p}, {spread<2>(b.p) * a.p}}};
}
inline Mat3<double> skew(const Packed& w) {
  return {{{shuffle<3, 2, 1>(w.p) * PackedRegister{0, 1, -1, 0}},
           {shuffle<2, 3, 0>(w.p) * PackedRegister{-1, 0, 1, 0}},
           {shuffle<1, 0, 3>(w.p) * PackedRegister{1, -1, 0, 0}}}};
}
inline Mat3<double> skewTimesSkew(const Packed& a, const Packed& b) {
  const double ab = dot(a, b);
  return {{{spread<0>(a.p) * b.p - PackedRegister{ab, 0, 0, 0}},
           {spread<1>(a.p) * b.p - PackedRegister{0, ab, 0, 0}},
           {spread<2>(a.p) * b.p - PackedRegister{0, 0, ab, 0}}}};
}
// e_x × a = (0, −a_z, a_y), e_y × a = (a_z, 0, −a_x), e_z × a = (−a_y, a_x, 0)
inline Packed momentWithIdentity(const double (&sigma)[3], const Mat3<double>& a) {
  return {shuffle<3, 2, 1>(a.col[0].p) * PackedRegister{0, -sigma[0], sigma[0], 0} +
          shuffle<2, 3, 0>(a.col[1].p) * PackedRegister{sigma[1], 0, -sigma[1], 0} +
          shuffle<1, 0, 3>(a.col[2].p) * PackedRegister{-sigma[2], sigma[2], 0, 0}};
}
inline double kineticOf(double mass, const double (&sigma)[3], const Packed& comRate, const Mat3<double>& a) {
  return 0.5 * sum3(mass * comRate.p * comRate.p + sigma[0] * a.col[0].p * a.col[0].p +
                    sigma[1] * a.col[1].p * a.col[1].p + sigma[2] * a.col[2].p * a.col[2].p);
}
#endif  // APPELL_LANES >= 4

}  // namespace appell::engine
