// The evaluator's per-body constants and buffers, shared by its set-up (evaluator.cpp) and
// its fused pass (evaluator_kernel.cpp, the one file built for this machine's SIMD width).
#pragma once

#include <vector>

#include "engine/evaluator.hpp"
#include "engine/vec3.hpp"

namespace appell::engine {

inline constexpr int kMaxDerivativeOrder = 15;  // the highest K an evaluator takes

template <class S>
struct Twist {
  Vec3<S> w, v;  // (ω, v): v is the velocity of the point at the base origin
};

template <class S>
inline Twist<S> zeroTwist() {
  return {zero3<S>(), zero3<S>()};
}
// Per body, constants of the fused pass: what a model compiles to once (compileEvaluatorLayout),
// shared by every evaluator of the model. The joint frame F_i has its z axis on the joint
// axis; H_i = G_i F_i is that frame now, H_i = H_parent L_i J(q_i) with L_i = F_parent⁻¹ F_i
// and J(q) the joint's own motion: a rotation about, or a translation along, its z axis.
struct EvaluatorLayout {
  struct Body {
    int parent = -1;
    bool revolute = true;
    double jointRotation[3][3];  // L_i
    double jointOffset[3];
    double com[3];               // centre of mass in the joint frame
    double principal[3][3];      // principal axes of the body in the joint frame
    double mass = 0;
    double sigma[3];             // principal second moments ∫ s_j² dm, kg·m²
    double inertia[3];           // principal moments of inertia about the centre of mass, kg·m²
    double bodyRotation[3][3];   // the body frame in the joint frame: rotation
    double bodyOffset[3];        // and origin
  };
  std::vector<Body> bodies;
};

// An accelerometer seen from its body's principal frame: with s its offset from the centre
// of mass and a its axis there, it reads (c^(2) − g)·(R a) + (Z_2 s)·a (MATH.md §11).
struct EvaluatorSensor {
  int body;
  double offset[3];  // s, m
  double axis[3];    // a, unit
  bool gravity;
};

// The mass, first and second moments of bodies about the base origin, base axes (forward_dynamics.hpp).
template <class S>
struct CompositeInertia {
  S mass;          // kg
  Vec3<S> moment;  // h = ∫ x dm, kg·m
  Mat3<S> second;  // Σ_O = ∫ x xᵀ dm, kg·m²
  S trace;         // tr Σ_O = ∫ |x|² dm, kg·m²
};

template <class S>
struct EvaluatorScratch {
  EvaluatorScratch(int nq, int order, int energies, int forces, int sensors, bool massMatrix)
      : sinQ(nq),
        cosQ(nq),
        jointRotation(nq),
        jointOrigin(nq),
        twist(nq * order),
        velocity(nq * order),
        highestTwist(nq * energies),
        gradientWrench(nq * energies),
        forceWrench(nq * forces),
        energy(energies),
        highest(energies),
        bodyEnergy(nq * energies),
        gradient(nq * energies),
        force(nq * forces),
        sensor(sensors),
        composite(massMatrix ? nq : 0),
        mass(massMatrix ? nq * nq : 0) {}
  // per body
  std::vector<S> sinQ, cosQ;            // sin q_i, cos q_i
  std::vector<Mat3<S>> jointRotation;  // H_i
  std::vector<Vec3<S>> jointOrigin;
  std::vector<Twist<S>> twist;          // Ŷ_i^(k), k < K, base frame
  std::vector<Twist<S>> velocity;       // V_i^(k), k < K
  std::vector<Twist<S>> highestTwist;   // U_i = Σ_{j ∈ anc(i)} Ŷ_j q_j^(p+1), p ≤ P
  std::vector<Twist<S>> gradientWrench; // (∫ x × x^(p+1) dm, ∫ x^(p+1) dm), subtree sums after the pass
  std::vector<Twist<S>> forceWrench;    // W^(m), m ≤ F, subtree sums after the pass
  // results
  std::vector<S> energy, highest, bodyEnergy, gradient, force;
  std::vector<S> sensor;  // per EvaluatorSensor of the evaluator
  std::vector<CompositeInertia<S>> composite;  // per body: its own, then its subtree's after the pass
  std::vector<S> mass;                          // M, nq × nq row-major
};

}  // namespace appell::engine
