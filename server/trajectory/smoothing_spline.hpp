// Smoothing spline through measured joint positions (noisy, unevenly spaced samples),
// giving derivatives up to order 4 and beyond.
//
// Model. Each joint is a spline q of odd degree d (default 7) on uniform knots
// τ_j = t_1 + jΔ, j = 0 … K, over the sample span [t_1, t_N], written in B-splines:
// q(t) = Σ_m c_m B_m(t), K + d coefficients. With simple knots q is C^(d−1): the default
// septic is C^6, so velocity … snap and also q^(5), q^(6) are continuous; q^(7) jumps.
// The coefficients minimise
//
//     Σ_i w_i (y_i − q(t_i))² + λ J_r(q),
//
//   J_r(q) = ∫ (q^(r))² dt                        for a penalty order r ≤ d, and
//   J_r(q) = Σ_{interior knots} [q^(d)]_j² / Δ     for r = d + 1 (the default),
//
// where [q^(d)]_j is the jump of the (piecewise constant) d-th derivative at τ_j. The
// second form is the discrete analogue of ∫ (q^(d+1))² dt (for uniform knots it is the
// (d+1)-th difference of the B-spline coefficients, a P-spline penalty). The normal equations
// (BᵀWB + λP) c = BᵀWy are banded (half-bandwidth d, or d + 1 for the jump penalty) and
// solved by a banded LDLᵀ factorisation, O(N d² + K d²) per joint.
//
// Why the default penalty order is d + 1 and not the classical (d + 1)/2. A penalty of order r
// leaves polynomials of degree < r unpenalised, and those are the only ones a fit reproduces
// for every λ. The classical smoothing spline (degree 2k − 1, penalty ∫ (q^(k))²) is the
// natural spline: its minimiser satisfies q^(k) = … = q^(2k−2) = 0 at both ends, so a septic
// (k = 4) forces snap, q^(5) and q^(6) to zero at the first and last sample — whatever the data
// and however small λ is. A rest-to-rest quintic move has snap ≠ 0 at its ends, so its
// samples would not give back its snap there. With r = d + 1 every polynomial of degree ≤ d
// (for d = 7: the degree-5 and degree-7 moves of MATH.md §10) is reproduced exactly, and no
// artificial end condition is imposed: near the ends the fit behaves like a local polynomial
// of degree d. penaltyOrder = (d + 1)/2 gives the classical (natural) penalty for comparison.
//
// Smoothing parameter. λ is expressed by a time scale b through λ = ρ b^(2r), with ρ = Σ w_i / (t_N − t_1)
// the sample density: away from the ends the fit acts on a sinusoid of angular frequency ω
// roughly as the filter 1 / (1 + (ω b)^(2r)), so b is the period/2π at which the signal is
// halved and components much slower than that pass unchanged. `smoothing` gives b in units of
// the mean sample spacing h̄ = (t_N − t_1)/(N − 1), which makes it invariant under a change
// of time unit and independent of the recording's length: smoothing = 10 means b = 10 h̄,
// i.e. about 20 samples per radian of the half-power frequency.
// smoothing < 0 (the default) chooses b per joint by generalised cross-validation,
//   GCV(b) = (1/N) Σ w_i (y_i − q(t_i))² / (1 − tr H / N)²,  H the hat matrix,
// minimised over a geometric grid b ∈ [h̄/2, t_N − t_1] (ratio 2^(1/4)) refined by a
// parabola in log b; tr H comes from the band of (BᵀWB + λP)^(−1) (Hutchinson–de Hoog).
// GCV estimates the noise from the data; it aims at the best q, and for derivatives of order 4
// a larger b than the GCV choice can be better (give smoothing explicitly then).
//
// Knots. Knots at every sample would make λP dominate BᵀWB by (b/Δ)^(2r) 4^r, far beyond
// double precision for the b that noisy data need (b ≈ 10 … 100 h̄). The knot spacing is
// therefore tied to b: Δ = max(b/κ, h̄) with κ = (10^8 / 4^r)^(1/(2r)) (κ ≈ 1.58 for r = 8),
// which keeps that ratio ≤ 10^8, and K = ⌊(t_N − t_1)/Δ⌋ ≥ 1 intervals. A septic on knots
// b/κ apart resolves everything the penalty lets through (frequencies up to ≈ 1/b), so the
// knot set does not limit the fit; the penalty does.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace appell::trajectory {

struct SmoothingOptions {
  int degree = 7;          // odd: 5, 7 or 9
  int penaltyOrder = 0;    // 0: degree + 1 (jump penalty, reproduces degree ≤ d); else 1 … degree
  double smoothing = -1;   // ≥ 0: b / h̄ (see above); < 0: chosen per joint by GCV
  Eigen::VectorXd weights; // empty: all 1; else N positive finite weights w_i (e.g. 1/σ_i²)
};

class SmoothingSpline {
 public:
  // times: t_1 < … < t_N (s), finite, N ≥ max(2, r) (r the penalty order: 8 by default).
  // values: n × N, column i = measured q(t_i). Throws std::invalid_argument with a message
  // that starts with the offending argument ("times: …", "values: …", "weights: …", …).
  SmoothingSpline(const Eigen::VectorXd& times, const Eigen::MatrixXd& values,
                  const SmoothingOptions& options = SmoothingOptions());

  int dof() const { return static_cast<int>(fits_.size()); }
  int degree() const { return degree_; }
  int penaltyOrder() const { return penaltyOrder_; }
  double startTime() const { return startTime_; }
  double endTime() const { return endTime_; }

  // Column k = q^(k)(t), k = 0 … maxOrder (zero above the degree). t in [t_1, t_N]; a t
  // outside by at most 1e-9 (t_N − t_1) is clamped, farther or non-finite throws std::out_of_range.
  Eigen::MatrixXd derivatives(double t, int maxOrder) const;

  // Per joint: sqrt( (1/N) Σ_i (y_i − q(t_i))² ) (unweighted).
  Eigen::VectorXd residualRms() const;
  // Per joint: the smoothing used (b / h̄), given or chosen by GCV.
  Eigen::VectorXd smoothing() const;
  // Per joint: the number of knot intervals K.
  Eigen::VectorXi knotIntervals() const;

 private:
  struct JointFit {
    double spacing = 0;        // Δ
    int intervals = 0;         // K
    double smoothing = 0;      // b / h̄
    double residualRms = 0;
    Eigen::MatrixXd poly;      // K × (d + 1): q on interval j = Σ_p poly(j, p) u^p, u = (t − τ_j)/Δ
  };
  int degree_ = 7;
  int penaltyOrder_ = 8;
  double startTime_ = 0, endTime_ = 0;
  std::vector<JointFit> fits_;
};

}  // namespace appell::trajectory
