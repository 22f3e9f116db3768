// The fused pass of the evaluator (MATH.md §3, §5, §9), written once for one sample (double)
// and for kLanes samples (Lanes). This file alone is compiled for the machine's vector width.
#include <type_traits>

#include "engine/evaluator_layout.hpp"
#include "engine/packed.hpp"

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

}  // namespace

// The fused pass over q[k·stride + i] = q_i^(k). kK, kP, kF > 0 fix the orders at compile
// time (the loops unroll); 0 takes them from the evaluator.
template <class S, int kK, int kP, int kF>
void Evaluator::run(const S* q, int stride) {
  Scratch<S>& s = [this]() -> Scratch<S>& {
    if constexpr (std::is_same_v<S, double>) return *one_;
    else return *lanes_;
  }();
  const int n = nq_;
  const int order = kK > 0 ? kK : derivativeOrder_;
  const int energies = kK > 0 ? kP + 1 : maxEnergyOrder_ + 1;
  const int forces = kK > 0 ? kF + 1 : forceOrder_ + 1;
  const auto& bin = kBinomial.c;
  const Vec3<S> g = broadcast<S>(layout_->gravity);
  S energy[kMaxBinomial], highest[kMaxBinomial];
  for (int p = 0; p < energies; ++p) energy[p] = highest[p] = S{} + 0.0;

  jointSinCos(q, n, s.sinQ.data(), s.cosQ.data());  // q_i^(0) = q[i]
  for (int i = 0; i < n; ++i) {
    const Layout::Body& b = layout_->bodies[i];
    const S* qi = q + i;  // qi[k · stride] = q_i^(k)
    const int parent = b.parent;

    // Joint frame now: H_i = H_parent L_i Z(q_i) (MATH.md §1).
    Mat3<S> rot;
    Vec3<S> origin;
    if (parent < 0) {
      rot = constantMatrix<S>(b.jointRotation);
      origin = broadcast<S>(b.jointOffset);
    } else {
      const Mat3<S>& hp = s.jointRotation[parent];
      rot = timesConstant(hp, b.jointRotation);
      origin = hp * broadcast<S>(b.jointOffset) + s.jointOrigin[parent];
    }
    // Per-body values live in local arrays (no aliasing with the stores below); what children
    // and the backward pass read is copied to the scratch at the end.
    constexpr int kCap = kK > 0 ? kK + 1 : kMaxBinomial;
    Twist<S> y[kCap], v[kCap];
    if (b.revolute) {
      const S sn = s.sinQ[i], cs = s.cosQ[i];
      const Vec3<S> x = rot.col[0];
      rot.col[0] = cs * x + sn * rot.col[1];
      rot.col[1] = cs * rot.col[1] - sn * x;
      y[0] = {rot.col[2], cross(origin, rot.col[2])};  // Ŷ_i = (k, p × k)
    } else {
      origin += qi[0] * rot.col[2];
      y[0] = {zero3<S>(), rot.col[2]};  // Ŷ_i = (0, k)
    }
    s.jointRotation[i] = rot;
    s.jointOrigin[i] = origin;

    // Ŷ_i^(l) = Σ_a C(l−1, a) [V_parent^(a), Ŷ_i^(l−1−a)];  V_i^(l) = V_parent^(l) + Σ_a C(l, a) q_i^(l+1−a) Ŷ_i^(a)
    const Twist<S>* vp = parent >= 0 ? &s.velocity[parent * order] : nullptr;
    for (int l = 0; l < order; ++l) {
      if (l > 0) {
        y[l] = zeroTwist<S>();
        if (vp)
          for (int a = 0; a < l; ++a) addScaled(y[l], bin[l - 1][a], bracket(vp[a], y[l - 1 - a]));
      }
      v[l] = vp ? vp[l] : zeroTwist<S>();
      for (int a = 0; a <= l; ++a) addScaled(v[l], bin[l][a] * qi[(l + 1 - a) * stride], y[a]);
    }

    // c^(k+1) = v^(k) + Σ_l C(k,l) ω^(l) × c^(k−l)   (MATH.md §3)
    Vec3<S> c[kCap];
    c[0] = rot * broadcast<S>(b.com) + origin;
    for (int k = 0; k < order; ++k) {
      c[k + 1] = v[k].v;
      for (int l = 0; l <= k; ++l) c[k + 1] += bin[k][l] * cross(v[l].w, c[k - l]);
    }
    // Principal axes R; A_{k+1} = (ω_b^(k)×) + Σ_{l<k} C(k,l) (ω_b^(l)×) A_{k−l} with ω_b^(l) = Rᵀ ω^(l)
    // (R^(k+1) = Σ_l C(k,l) (ω^(l)×) R^(k−l) seen from the body).
    const Mat3<S> r = timesConstant(rot, b.principal);
    Vec3<S> wb[kCap];
    Mat3<S> a[kCap];
    for (int k = 0; k < order; ++k) wb[k] = transposeTimes(r, v[k].w);
    for (int k = 0; k < order; ++k) {
      Mat3<S>& next = a[k + 1];
      next = skew(wb[k]);
      for (int l = 0; l < k; ++l) {
        // (w_l×) A_1 = (w_l×)(w_0×) = w_0 w_lᵀ − (w_l·w_0) 𝟙
        const Mat3<S> term = k - l == 1 ? skewTimesSkew(wb[l], wb[0]) : crossColumns(wb[l], a[k - l]);
        for (int j = 0; j < 3; ++j) next.col[j] += bin[k][l] * term.col[j];
      }
    }

    // The wrench of the field x^(j): (∫ x × x^(j) dm, ∫ x^(j) dm) = (m c × c^(j) + R Σ_l σ_l e_l × a_l, m c^(j)).
    const double m = b.mass;
    const Vec3<S> mc = m * c[0];
    auto fieldWrench = [&](int j) -> Twist<S> {
      return {cross(mc, c[j]) + r * momentWithIdentity(b.sigma, a[j]), m * c[j]};
    };

    // Energies and their highest parts (MATH.md §5, §9): q^(p+1) enters x^(p+1) only through
    // the field δ(x) = u + ω_u × x of U_i = Σ_{j ∈ anc(i)} Ŷ_j q_j^(p+1), so body i's highest
    // part is E − ½∫|x^(p+1) − δ|² = ∫ x^(p+1)·δ dm − ½∫|δ|² dm = U_i·(wrench of x^(p+1)) − ½ U_iᵀ M_i U_i.
    // Summed over the bodies the first terms are q^(p+1)·∂E^(p)/∂q^(p+1), added in the backward pass.
    const Twist<S>* up = parent >= 0 ? &s.highestTwist[parent * energies] : nullptr;
    Twist<S> u[kCap], grad[kCap];
    for (int p = 0; p < energies; ++p) {
      const S e = kineticOf(m, b.sigma, c[p + 1], a[p + 1]);
      s.bodyEnergy[i * energies + p] = e;
      energy[p] += e;
      grad[p] = fieldWrench(p + 1);
      if (!highestParts_) continue;
      u[p] = up ? up[p] : zeroTwist<S>();
      addScaled(u[p], qi[(p + 1) * stride], y[0]);
      const Vec3<S> comShift = u[p].v + cross(u[p].w, c[0]);
      const S selfEnergy = 0.5 * (m * dot(comShift, comShift) + weightedSquares(b.inertia, transposeTimes(r, u[p].w)));
      highest[p] -= selfEnergy;
    }

    // W^(k) = (Σ_a C(k,a) ∫ x^(a) × x^(k+2−a) dm − m c^(k) × g, m c^(k+2) − m g δ_k0)  (MATH.md §9);
    // the a = 0 term is the wrench of x^(k+2), already at hand as grad[k+1] when k+1 ≤ P.
    Twist<S>* w = &s.forceWrench[i * forces];
    for (int k = 0; k < forces; ++k) {
      w[k] = k + 1 < energies ? grad[k + 1] : fieldWrench(k + 2);
      Vec3<S> bodyMoment = zero3<S>();
      Vec3<S> moment = -m * cross(c[k], g);
      for (int l = 1; l <= k; ++l) {
        if (2 * l == k + 2) continue;  // x^(l) × x^(l) = 0
        bodyMoment += bin[k][l] * momentOfColumns(b.sigma, a[l], a[k + 2 - l]);
        moment += (bin[k][l] * m) * cross(c[l], c[k + 2 - l]);
      }
      w[k].w += moment + r * bodyMoment;
      if (k == 0) w[k].v = w[k].v - m * g;
    }
    for (int l = 0; l < order; ++l) {
      if (l < forces) s.twist[i * order + l] = y[l];  // the backward pass reads Ŷ^(l) for l ≤ F
      s.velocity[i * order + l] = v[l];
    }
    for (int p = 0; p < energies; ++p) {
      if (highestParts_) s.highestTwist[i * energies + p] = u[p];
      s.gradientWrench[i * energies + p] = grad[p];
    }
  }

  // From the leaves: wrenches of subtrees, paired with the joints' twists.
  for (int j = n - 1; j >= 0; --j) {
    const Twist<S>* y = &s.twist[j * order];
    Twist<S>* grad = &s.gradientWrench[j * energies];
    Twist<S>* w = &s.forceWrench[j * forces];
    for (int p = 0; p < energies; ++p) {
      const S gradient = pairing(y[0], grad[p]);
      s.gradient[j * energies + p] = gradient;
      if (highestParts_) highest[p] += q[(p + 1) * stride + j] * gradient;
    }
    for (int l = 0; l < forces; ++l) {
      S qf = S{} + 0.0;
      for (int a = 0; a <= l; ++a) qf += bin[l][a] * pairing(y[a], w[l - a]);
      s.force[j * forces + l] = qf;
    }
    const int parent = layout_->bodies[j].parent;
    if (parent < 0) continue;
    for (int p = 0; p < energies; ++p) addScaled(s.gradientWrench[parent * energies + p], 1.0, grad[p]);
    for (int l = 0; l < forces; ++l) addScaled(s.forceWrench[parent * forces + l], 1.0, w[l]);
  }
  for (int p = 0; p < energies; ++p) {
    s.energy[p] = energy[p];
    s.highest[p] = highest[p];
  }
}

// The orders of a full evaluation (E^(0..3), Q to d²Q/dt²) run unrolled.
template <class S>
void Evaluator::dispatch(const S* q, int stride) {
  if (derivativeOrder_ == 4 && maxEnergyOrder_ == 3 && forceOrder_ == 2)
    run<S, 4, 3, 2>(q, stride);
  else
    run<S, 0, 0, 0>(q, stride);
}

template void Evaluator::dispatch<double>(const double*, int);
template void Evaluator::dispatch<Lanes>(const Lanes*, int);

}  // namespace appell::engine
