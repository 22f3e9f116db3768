// Samples side by side in one SIMD register: the scalar type of the evaluator's batch
// (vec3.hpp builds its 3D types over double or Lanes).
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

// The floating-point operations of the kernel, counted: a build with APPELL_COUNT_FLOPS (the
// tool appell_flops, tests/bench/flop_count.cpp) adds each lane-wide +, − or × here, kLanes
// FLOPs each (a fused multiply-add is two), but a scaling by exactly 1: the binomial
// coefficients C(n, 0) = C(n, n), constants the unrolled pass folds. (A model's own constants
// that are exactly 1 are multiplied all the same and would go uncounted: the tool counts
// random chains, which have none.) Otherwise the count compiles away.
#ifdef APPELL_COUNT_FLOPS
inline long long laneOperations = 0;
#define APPELL_COUNT_LANE_OPERATION() (++::appell::engine::laneOperations)
#define APPELL_COUNT_SCALING(k) ((k) != 1.0 && ++::appell::engine::laneOperations)
#else
#define APPELL_COUNT_LANE_OPERATION() ((void)0)
#define APPELL_COUNT_SCALING(k) ((void)0)
#endif

inline Lanes operator+(const Lanes& a, const Lanes& b) { return APPELL_COUNT_LANE_OPERATION(), Lanes{a.v + b.v}; }
inline Lanes operator-(const Lanes& a, const Lanes& b) { return APPELL_COUNT_LANE_OPERATION(), Lanes{a.v - b.v}; }
inline Lanes operator*(const Lanes& a, const Lanes& b) { return APPELL_COUNT_LANE_OPERATION(), Lanes{a.v * b.v}; }
inline Lanes operator+(const Lanes& a, double b) { return APPELL_COUNT_LANE_OPERATION(), Lanes{a.v + b}; }
inline Lanes operator*(double a, const Lanes& b) { return APPELL_COUNT_SCALING(a), Lanes{a * b.v}; }
inline Lanes operator*(const Lanes& a, double b) { return APPELL_COUNT_SCALING(b), Lanes{a.v * b}; }
inline Lanes operator-(const Lanes& a) { return {-a.v}; }  // a sign flip, not counted
inline Lanes& operator+=(Lanes& a, const Lanes& b) { return a = a + b; }
inline Lanes& operator-=(Lanes& a, const Lanes& b) { return a = a - b; }

// x in every lane (or x itself for one sample): a constant, no operation.
template <class S>
inline S splat(double x) {
  if constexpr (sizeof(S) == sizeof(double)) return x;
  else return S{typename S::Register{} + x};
}

inline double lane(double x, int) { return x; }
inline double lane(const Lanes& x, int l) { return x[l]; }

}  // namespace appell::engine
