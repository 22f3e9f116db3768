// The operations of one sample's packed 3-vectors, Vec3<double> = (x, y, z, 0) in one register
// (lanes.hpp). Only the evaluator's kernel includes this file: its functions return vector
// registers, whose calling convention depends on the instruction set the file is built for.
#pragma once

#include "engine/lanes.hpp"

// Built without AVX (APPELL_NATIVE=OFF), GCC notes that returning these 4-double vectors has
// another calling convention; every caller is in the kernel's own file, built the same way.
// (Not popped: GCC reports it where the kernel's templates are instantiated, at its end.)
#pragma GCC diagnostic ignored "-Wpsabi"

namespace appell::engine {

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

}  // namespace appell::engine
