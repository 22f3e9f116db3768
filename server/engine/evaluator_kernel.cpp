// The fused pass of the evaluator (MATH.md §11, with §1–§3, §5 and §9), written once for one
// sample (double) and for kLanes samples (Lanes), as named stages in the order they run.
// This file alone is compiled for the machine's vector width.
#include <cassert>
#include <type_traits>

#include "engine/evaluator_layout.hpp"

// glibc's vector math library (libmvec, ≤ 4 ulp): sin and cos of every lane at once.
extern "C" {
#if APPELL_LANES == 8
appell::engine::Lanes::Register _ZGVeN8v_sin(appell::engine::Lanes::Register);
appell::engine::Lanes::Register _ZGVeN8v_cos(appell::engine::Lanes::Register);
#define APPELL_LANES_SIN _ZGVeN8v_sin
#define APPELL_LANES_COS _ZGVeN8v_cos
#elif APPELL_LANES == 4
appell::engine::Lanes::Register _ZGVdN4v_sin(appell::engine::Lanes::Register);
appell::engine::Lanes::Register _ZGVdN4v_cos(appell::engine::Lanes::Register);
#define APPELL_LANES_SIN _ZGVdN4v_sin
#define APPELL_LANES_COS _ZGVdN4v_cos
#else
appell::engine::Lanes::Register _ZGVbN2v_sin(appell::engine::Lanes::Register);
appell::engine::Lanes::Register _ZGVbN2v_cos(appell::engine::Lanes::Register);
#define APPELL_LANES_SIN _ZGVbN2v_sin
#define APPELL_LANES_COS _ZGVbN2v_cos
#endif
}

namespace appell::engine {
namespace {

inline void sinCos(const Lanes& q, Lanes& s, Lanes& c) {
  s.v = APPELL_LANES_SIN(q.v);
  c.v = APPELL_LANES_COS(q.v);
}

// sin q_i and cos q_i of every joint: one lane-wide call per joint for kLanes samples, and for
// one sample one lane-wide call per kLanes joints (instead of a scalar call per joint).
void jointSinCos(const Lanes* q, int n, Lanes* s, Lanes* c) {
  for (int i = 0; i < n; ++i) sinCos(q[i], s[i], c[i]);
}
void jointSinCos(const double* q, int n, double* s, double* c) {
  for (int first = 0; first < n; first += kLanes) {
    Lanes x{}, sl, cl;
    for (int l = 0; l < kLanes && first + l < n; ++l) x[l] = q[first + l];
    sinCos(x, sl, cl);
    for (int l = 0; l < kLanes && first + l < n; ++l) {
      s[first + l] = sl[l];
      c[first + l] = cl[l];
    }
  }
}

constexpr int kMaxBinomial = kMaxDerivativeOrder + 1;

// C(n, k) as constants, so that the unrolled sums fold the ones and twos.
struct BinomialTable {
  double c[kMaxBinomial][kMaxBinomial] = {};
  constexpr BinomialTable() {
    for (int n = 0; n < kMaxBinomial; ++n) {
      c[n][0] = 1;
      for (int k = 1; k <= n; ++k) c[n][k] = c[n - 1][k - 1] + (k < n ? c[n - 1][k] : 0);
    }
  }
};
constexpr BinomialTable kBinomial;

template <class S, class T>
inline void addScaled(Twist<S>& a, const T& k, const Twist<S>& b) {
  a.w += k * b.w;
  a.v += k * b.v;
}
// [â, b̂] (spatial.hpp lieBracket)
template <class S>
inline Twist<S> bracket(const Twist<S>& a, const Twist<S>& b) {
  return {cross(a.w, b.w), cross(a.w, b.v) + cross(a.v, b.w)};
}
// twist · wrench (ω·n + v·f)
template <class S>
inline S pairing(const Twist<S>& x, const Twist<S>& w) {
  return dotSum(x.w, w.w, x.v, w.v);
}

#define APPELL_STAGE [[gnu::always_inline]] inline

// The orders of one pass: K derivatives of q are read, E^(0..P) and Q^(0..F) written.
struct Orders {
  int derivatives;  // K
  int energies;     // P + 1
  int forces;       // F + 1
};

using Body = EvaluatorLayout::Body;

// The stages of one body's forward pass take and fill arrays, in MATH.md's symbols: Y, V, U, G
// (and the force wrenches W and energy shares) are the body's own rows of the scratch, what
// its children and the backward pass read, written in place and restrict-qualified (no other
// pointer reaches them); the others are locals of the pass. Each sum is taken in a local and
// stored once:
//   H, p     the joint frame H_i now: its rotation and origin (a point of the joint axis), base frame
//   Y[l]     Ŷ_i^(l): the joint's twist (ω, v) in the base frame and its time derivatives (§2)
//   V[l]     V_i^(l): the body's twist and its time derivatives (§3)
//   c[k]     c_i^(k): the centre of mass and its time derivatives (§3)
//   R        R_i: the body's principal axes now
//   Omega[l] Ω^(l) = R_iᵀ ω^(l): the angular velocity's derivatives in the body frame (§11)
//   Z[k]     Z_k = R_iᵀ R_i^(k), k ≥ 1 (§11; Z_0 = 𝟙 is not stored)
//   U[p]     U_i = Σ_{j ∈ anc(i)} Ŷ_j q_j^(p+1) (§9), p ≥ 1
//   G[p]     the wrench of the field x^(p+1): (∫ x × x^(p+1) dm, ∫ x^(p+1) dm)
// q[k · stride] = q_i^(k) of the body's joint.

// The wrench of the field x^(j): (m c × c^(j) + R Σ_l σ_l e_l × z_l, m c^(j)), z_l the columns
// of Z_j; mc = m c.
template <class S>
APPELL_STAGE Twist<S> fieldWrench(const Body& b, const Vec3<S>& mc, const Vec3<S>* c, const Mat3<S>& R, const Mat3<S>* Z,
                                  int j) {
  return {cross(mc, c[j]) + R * momentWithIdentity(b.sigma, Z[j]), b.mass * c[j]};
}

// H_i = H_parent L_i J(q_i), and Ŷ_i = (k, p × k) for a revolute joint, (0, k) for a prismatic
// one, k the axis (MATH.md §1; §11: joint axes turned to a local z at load time).
template <class S>
APPELL_STAGE void jointFrame(const Body& b, const EvaluatorScratch<S>& s, const S* q, const S& sinQ, const S& cosQ,
                             Mat3<S>& H, Vec3<S>& p, Twist<S>& Y0) {
  if (b.parent < 0) {
    H = constantMatrix<S>(b.jointRotation);
    p = broadcast<S>(b.jointOffset);
  } else {
    const Mat3<S>& hp = s.jointRotation[b.parent];
    H = timesConstant(hp, b.jointRotation);
    p = hp * broadcast<S>(b.jointOffset) + s.jointOrigin[b.parent];
  }
  if (b.revolute) {
    const Vec3<S> e1 = H.col[0];
    H.col[0] = cosQ * e1 + sinQ * H.col[1];
    H.col[1] = cosQ * H.col[1] - sinQ * e1;
    Y0 = {H.col[2], cross(p, H.col[2])};
  } else {
    p += q[0] * H.col[2];
    Y0 = {zero3<S>(), H.col[2]};
  }
}

// Ŷ_i^(l) = Σ_a C(l−1, a) [V_parent^(a), Ŷ_i^(l−1−a)];  V_i^(l) = V_parent^(l) + Σ_a C(l, a) q_i^(l+1−a) Ŷ_i^(a)
// (MATH.md §2, §3), l < K; Vp = V_parent (null at the base).
template <class S>
APPELL_STAGE void twistDerivatives(const Twist<S>* __restrict Vp, const S* q, int stride, const Orders& o,
                                   Twist<S>* __restrict Y, Twist<S>* __restrict V) {
  const auto& bin = kBinomial.c;
  for (int l = 0; l < o.derivatives; ++l) {  // each sum starts from its first term, not from zero
    if (l > 0) {
      Twist<S> y = zeroTwist<S>();
      if (Vp) {
        y = bracket(Vp[0], Y[l - 1]);
        for (int a = 1; a < l; ++a) addScaled(y, bin[l - 1][a], bracket(Vp[a], Y[l - 1 - a]));
      }
      Y[l] = y;
    }
    Twist<S> v = Vp ? Vp[l] : zeroTwist<S>();
    for (int a = 0; a <= l; ++a) addScaled(v, bin[l][a] * q[(l + 1 - a) * stride], Y[a]);
    V[l] = v;
  }
}

// c^(k+1) = v^(k) + Σ_l C(k,l) ω^(l) × c^(k−l), k < K  (MATH.md §3)
template <class S>
APPELL_STAGE void centreOfMassDerivatives(const Body& b, const Mat3<S>& H, const Vec3<S>& p, const Twist<S>* V,
                                          const Orders& o, Vec3<S>* c) {
  const auto& bin = kBinomial.c;
  c[0] = H * broadcast<S>(b.com) + p;
  for (int k = 0; k < o.derivatives; ++k) {
    Vec3<S> rate = V[k].v;
    for (int l = 0; l <= k; ++l) rate += bin[k][l] * cross(V[l].w, c[k - l]);
    c[k + 1] = rate;
  }
}

// Z_{k+1} = Ż_k + (Ω×) Z_k (MATH.md §11), unrolled by Leibniz: with Ω^(l) = R_iᵀ ω^(l),
// Z_{k+1} = (Ω^(k)×) + Σ_{l<k} C(k,l) (Ω^(l)×) Z_{k−l}  (R^(k+1) = Σ_l C(k,l) (ω^(l)×) R^(k−l) seen from the body).
template <class S>
APPELL_STAGE void rotationDerivatives(const Body& b, const Mat3<S>& H, const Twist<S>* V, const Orders& o, Mat3<S>& R,
                                      Vec3<S>* Omega, Mat3<S>* Z) {
  const auto& bin = kBinomial.c;
  R = timesConstant(H, b.principal);
  for (int k = 0; k < o.derivatives; ++k) Omega[k] = transposeTimes(R, V[k].w);
  for (int k = 0; k < o.derivatives; ++k) {
    Mat3<S> next = skew(Omega[k]);
    for (int l = 0; l < k; ++l) {
      // (Ω_l×) Z_1 = (Ω_l×)(Ω_0×) = Ω_0 Ω_lᵀ − (Ω_l·Ω_0) 𝟙
      const Mat3<S> term = k - l == 1 ? skewTimesSkew(Omega[l], Omega[0]) : crossColumns(Omega[l], Z[k - l]);
      for (int j = 0; j < 3; ++j) next.col[j] += bin[k][l] * term.col[j];
    }
    for (int j = 0; j < 3; ++j) Z[k + 1].col[j] = next.col[j];  // by columns: a whole-matrix copy became a memcpy call
  }
}

// The accelerometers on this body (sensors[next…], sorted by body): with x = c + R s,
// ẍ = c^(2) + R Z_2 s, so a reading (ẍ − g)·(R a) is (c^(2) − g)·(R a) + (Z_2 s)·a (MATH.md §11).
template <class S>
APPELL_STAGE void accelerometerReadings(const std::vector<EvaluatorSensor>& sensors, int body, const Vec3<S>* c,
                                        const Mat3<S>& R, const Mat3<S>* Z, const Vec3<S>& g, int& next, S* reading) {
  for (; next < static_cast<int>(sensors.size()) && sensors[next].body == body; ++next) {
    const EvaluatorSensor& sensor = sensors[next];
    const Vec3<S> axis = broadcast<S>(sensor.axis);
    const Vec3<S> acceleration = sensor.gravity ? c[2] - g : c[2];
    reading[next] = dot(acceleration, R * axis) + dot(Z[2] * broadcast<S>(sensor.offset), axis);
  }
}

// E^(p)_i = ½ m |c^(p+1)|² + ½ Σ_k d_k |Z_{p+1} e_k|² (MATH.md §11; d_k: the principal second
// moments σ_k), added to `energy`, and G_p, which ∂E^(p)/∂q^(p+1) pairs with (§9); p ≤ P.
// With withHighest, also the highest parts (MATH.md §5, §9): q^(p+1) enters x^(p+1) only
// through the field δ(x) = u + ω_u × x of U_i, so body i's highest part is
// E − ½∫|x^(p+1) − δ|² = ∫ x^(p+1)·δ dm − ½∫|δ|² dm = U_i·G_p − ½ U_iᵀ M_i U_i. The second
// term is taken here; summed over the bodies the first is q^(p+1)·∂E^(p)/∂q^(p+1), added in
// the backward pass. For p = 0, U_i is the body's twist V_i, so the second term is −E^(0)_i
// (and U_0 is not stored). Up = U_parent (null at the base). One loop for both: apart, the
// one-sample pass took a quarter more instructions.
template <class S>
APPELL_STAGE void energiesAndHighestParts(const Body& b, const S* q, int stride, const Twist<S>& Y0, const Vec3<S>* c,
                                          const Mat3<S>& R, const Mat3<S>* Z, const Twist<S>* Up, const Orders& o,
                                          bool withHighest, S* __restrict bodyEnergy, S* energy, S* highest,
                                          Twist<S>* __restrict G, Twist<S>* __restrict U) {
  const Vec3<S> mc = b.mass * c[0];
  for (int p = 0; p < o.energies; ++p) {
    const S e = kineticOf(b.mass, b.sigma, c[p + 1], Z[p + 1]);
    bodyEnergy[p] = e;
    energy[p] += e;
    G[p] = fieldWrench(b, mc, c, R, Z, p + 1);
    if (!withHighest) continue;
    if (p == 0) {  // U_i = V_i: δ is the velocity field ẋ, and ½∫|δ|² dm the body's E^(0)
      highest[0] -= e;
      continue;
    }
    Twist<S> u = Up ? Up[p] : zeroTwist<S>();
    addScaled(u, q[(p + 1) * stride], Y0);
    U[p] = u;
    const Vec3<S> comShift = u.v + cross(u.w, c[0]);
    highest[p] -= 0.5 * (b.mass * dot(comShift, comShift) + weightedSquares(b.inertia, transposeTimes(R, u.w)));
  }
}

// The body's force wrenches W^(k) = (Σ_a C(k,a) ∫ x^(a) × x^(k+2−a) dm − m c^(k) × g,
// m c^(k+2) − m g δ_k0), k ≤ F (MATH.md §9; §11 forces); the a = 0 term is the wrench of
// x^(k+2), already at hand as G_{k+1} when k+1 ≤ P.
template <class S>
APPELL_STAGE void forceWrenches(const Body& b, const Vec3<S>* c, const Mat3<S>& R, const Mat3<S>* Z, const Twist<S>* G,
                                const Vec3<S>& g, const Orders& o, Twist<S>* __restrict W) {
  const auto& bin = kBinomial.c;
  const double m = b.mass;
  const Vec3<S> mc = m * c[0];
  for (int k = 0; k < o.forces; ++k) {
    Twist<S> w = k + 1 < o.energies ? G[k + 1] : fieldWrench(b, mc, c, R, Z, k + 2);
    Vec3<S> moment = -m * cross(c[k], g);
    if (k > 0) {  // the terms a = 1..k (a = 1 is never x^(a) × x^(a) for k ≥ 1); their body part in the body frame
      Vec3<S> bodyMoment = bin[k][1] * momentOfColumns(b.sigma, Z[1], Z[k + 1]);
      moment += (bin[k][1] * m) * cross(c[1], c[k + 1]);
      for (int l = 2; l <= k; ++l) {
        if (2 * l == k + 2) continue;  // x^(l) × x^(l) = 0
        bodyMoment += bin[k][l] * momentOfColumns(b.sigma, Z[l], Z[k + 2 - l]);
        moment += (bin[k][l] * m) * cross(c[l], c[k + 2 - l]);
      }
      moment += R * bodyMoment;
    }
    w.w += moment;
    if (k == 0) w.v = w.v - m * g;
    W[k] = w;
  }
}

// The body's share of the composite inertia about the base origin (forward_dynamics.hpp): mass m,
// first moment m c, second moment Σ_O = R diag(σ) Rᵀ + m c cᵀ and its trace Σσ + m |c|².
template <class S>
APPELL_STAGE CompositeInertia<S> bodyInertia(const Body& b, const Vec3<S>& c, const Mat3<S>& R) {
  const Mat3<S> scaled = {{b.sigma[0] * R.col[0], b.sigma[1] * R.col[1], b.sigma[2] * R.col[2]}};
  const Mat3<S> Rt = transpose(R);
  const Vec3<S> mc = b.mass * c;
  const Mat3<S> mcc = outer(mc, c);
  CompositeInertia<S> out{splat<S>(b.mass), mc, {}, dot(mc, c) + (b.sigma[0] + b.sigma[1] + b.sigma[2])};
  for (int j = 0; j < 3; ++j) out.second.col[j] = scaled * Rt.col[j] + mcc.col[j];
  return out;
}

// Row j of M from the composite inertia I of j's subtree (forward_dynamics.hpp): the subtree moving
// with Ŷ_j = (ω, v) has the momentum (L, p) = (h × v + tr(Σ_O) ω − Σ_O ω, m v − h × ω), and
// M_jk = Ŷ_k · (L, p) for every k on the path from j to the base; then I joins its parent's.
template <class S>
APPELL_STAGE void massMatrixRow(EvaluatorScratch<S>& s, const EvaluatorLayout& layout, int j, int n, int derivatives) {
  CompositeInertia<S>& I = s.composite[j];
  const Twist<S>& Y = s.twist[j * derivatives];
  const Twist<S> momentum = {cross(I.moment, Y.v) + I.trace * Y.w - I.second * Y.w,
                             I.mass * Y.v - cross(I.moment, Y.w)};
  for (int k = j; k >= 0; k = layout.bodies[k].parent) {
    const S entry = pairing(s.twist[k * derivatives], momentum);
    s.mass[j * n + k] = entry;
    s.mass[k * n + j] = entry;
  }
  const int parent = layout.bodies[j].parent;
  if (parent < 0) return;
  CompositeInertia<S>& P = s.composite[parent];
  P.mass += I.mass;
  P.moment += I.moment;
  for (int c = 0; c < 3; ++c) P.second.col[c] += I.second.col[c];
  P.trace += I.trace;
}

// From the leaves: the wrenches of subtrees, paired with the joints' twists (MATH.md §9):
// ∂E^(p)/∂q_j^(p+1) = Ŷ_j · Σ_subtree G_p and d^lQ_j/dt^l = Σ_a C(l,a) Ŷ_j^(a) · Σ_subtree W^(l−a).
template <class S>
APPELL_STAGE void backwardPass(EvaluatorScratch<S>& s, const EvaluatorLayout& layout, const S* q, int stride, int n,
                               const Orders& o, bool withHighest, bool withMass, S* highest) {
  const auto& bin = kBinomial.c;
  for (int j = n - 1; j >= 0; --j) {
    const Twist<S>* Y = &s.twist[j * o.derivatives];
    Twist<S>* G = &s.gradientWrench[j * o.energies];
    Twist<S>* W = &s.forceWrench[j * o.forces];
    for (int p = 0; p < o.energies; ++p) {
      const S gradient = pairing(Y[0], G[p]);
      s.gradient[j * o.energies + p] = gradient;
      if (withHighest) highest[p] += q[(p + 1) * stride + j] * gradient;
    }
    for (int l = 0; l < o.forces; ++l) {
      S qf = pairing(Y[0], W[l]);
      for (int a = 1; a <= l; ++a) qf += bin[l][a] * pairing(Y[a], W[l - a]);
      s.force[j * o.forces + l] = qf;
    }
    if (withMass) massMatrixRow(s, layout, j, n, o.derivatives);
    const int parent = layout.bodies[j].parent;
    if (parent < 0) continue;
    for (int p = 0; p < o.energies; ++p) addScaled(s.gradientWrench[parent * o.energies + p], 1.0, G[p]);
    for (int l = 0; l < o.forces; ++l) addScaled(s.forceWrench[parent * o.forces + l], 1.0, W[l]);
  }
}

}  // namespace

// The fused pass over q[k·stride + i] = q_i^(k) (MATH.md §11): from the base, each body's
// stages in turn; then the backward pass. kK, kP, kF > 0 fix the orders at compile time (the
// loops unroll); 0 takes them from the evaluator.
template <class S, int kK, int kP, int kF>
void Evaluator::run(const S* q, int stride) {
  EvaluatorScratch<S>& s = [this]() -> EvaluatorScratch<S>& {
    if constexpr (std::is_same_v<S, double>) return *one_;
    else return *lanes_;
  }();
  const int n = nq_;
  const Orders o = kK > 0 ? Orders{kK, kP + 1, kF + 1} : Orders{derivativeOrder_, maxEnergyOrder_ + 1, forceOrder_ + 1};
  assert(o.derivatives >= 2 && o.derivatives >= o.energies && o.derivatives >= o.forces + 1);  // K = max(P + 1, F + 2)
  const Vec3<S> g = broadcast<S>(gravity_);
  S energy[kMaxBinomial], highest[kMaxBinomial];
  for (int p = 0; p < o.energies; ++p) energy[p] = highest[p] = splat<S>(0);

  jointSinCos(q, n, s.sinQ.data(), s.cosQ.data());  // q_i^(0) = q[i]
  constexpr int kCap = kK > 0 ? kK + 1 : kMaxBinomial;
  [[maybe_unused]] int nextSensor = 0;  // the next accelerometer (generic pass only)
  for (int i = 0; i < n; ++i) {
    const Body& b = layout_->bodies[i];
    const S* qi = q + i;  // qi[k · stride] = q_i^(k)
    Mat3<S> H, R;
    Vec3<S> p, c[kCap], Omega[kCap];
    // What the children (V, U) and the backward pass (Ŷ^(l), G) read, computed in place.
    Twist<S>* __restrict Y = &s.twist[i * o.derivatives];
    Twist<S>* __restrict V = &s.velocity[i * o.derivatives];
    Twist<S>* __restrict U = &s.highestTwist[i * o.energies];
    Twist<S>* __restrict G = &s.gradientWrench[i * o.energies];
    Mat3<S> Z[kCap];
    jointFrame(b, s, qi, s.sinQ[i], s.cosQ[i], H, p, Y[0]);
    s.jointRotation[i] = H;  // what the children read
    s.jointOrigin[i] = p;
    twistDerivatives(b.parent >= 0 ? &s.velocity[b.parent * o.derivatives] : nullptr, qi, stride, o, Y, V);
    centreOfMassDerivatives(b, H, p, V, o, c);
    rotationDerivatives(b, H, V, o, R, Omega, Z);
    if constexpr (kK == 0)  // the unrolled pass serves evaluators without accelerometers (dispatch)
      accelerometerReadings(sensors_, i, c, R, Z, g, nextSensor, s.sensor.data());
    energiesAndHighestParts(b, qi, stride, Y[0], c, R, Z, b.parent >= 0 ? &s.highestTwist[b.parent * o.energies] : nullptr,
                            o, options_.highestParts, &s.bodyEnergy[i * o.energies], energy, highest, G, U);
    forceWrenches(b, c, R, Z, G, g, o, &s.forceWrench[i * o.forces]);
    if (options_.massMatrix) s.composite[i] = bodyInertia(b, c[0], R);
  }
  backwardPass(s, *layout_, q, stride, n, o, options_.highestParts, options_.massMatrix, highest);
  for (int p = 0; p < o.energies; ++p) {
    s.energy[p] = energy[p];
    s.highest[p] = highest[p];
  }
}

// The orders of a full evaluation (E^(0..3), Q to d²Q/dt²) and those of forward dynamics of
// orders 1–3 (E^(0), d^(p−1)Q/dt^(p−1)) without accelerometers run unrolled.
template <class S>
void Evaluator::dispatch(const S* q, int stride) {
  const bool unrolled = sensors_.empty() && (maxEnergyOrder_ == 0 || (maxEnergyOrder_ == 3 && forceOrder_ == 2));
  if (unrolled && derivativeOrder_ == 4 && maxEnergyOrder_ == 3) run<S, 4, 3, 2>(q, stride);
  else if (unrolled && derivativeOrder_ == 2) run<S, 2, 0, 0>(q, stride);
  else if (unrolled && derivativeOrder_ == 3) run<S, 3, 0, 1>(q, stride);
  else if (unrolled && derivativeOrder_ == 4 && maxEnergyOrder_ == 0) run<S, 4, 0, 2>(q, stride);
  else run<S, 0, 0, 0>(q, stride);
}

template void Evaluator::dispatch<double>(const double*, int);
template void Evaluator::dispatch<Lanes>(const Lanes*, int);

}  // namespace appell::engine
