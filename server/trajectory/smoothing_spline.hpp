// Smoothing spline through measured joint positions (noisy, unevenly spaced samples),
// giving derivatives up to order 4 and beyond.
//
// Model. Each joint is a spline q of odd degree d (default 7) with simple, uniform knots
// τ_j = t_1 + jΔ (continued at the same spacing beyond [t_1, t_N] = [τ_0, τ_K]), written in
// the K + d B-splines that reach the span: q(t) = Σ_m c_m B_m(t). With simple knots q is
// C^(d−1): the default septic is C^6, so velocity … snap and also q^(5), q^(6) are
// continuous; q^(7) is piecewise constant and jumps at the knots. The coefficients minimise
//
//     Σ_i w_i (y_i − q(t_i))² + λ J_r(q),
//
//   J_r(q) = Σ_{k=1}^{K−1} [q^(d)](τ_k)² / Δ     for r = d + 1 (the default),
//   J_r(q) = ∫_{t_1}^{t_N} (q^(r))² dt           for a penalty order r ≤ d,
//
// where [q^(d)](τ_k) is the jump of the d-th derivative at the interior knot τ_k. The first
// form is the discrete analogue of ∫ (q^(d+1))² dt (for uniform knots it is, up to a factor,
// the (d+1)-th difference of the B-spline coefficients: a P-spline penalty).
//
// Why the default penalty order is d + 1 and not the classical (d + 1)/2. A penalty of order r
// leaves polynomials of degree < r unpenalised, and those are the only ones a fit reproduces
// for every λ. The classical smoothing spline (degree 2k − 1, penalty ∫ (q^(k))²) is the
// natural spline: its minimiser has q^(k) = … = q^(2k−2) = 0 at t_1 and t_N, so a septic
// (k = 4) forces snap, q^(5) and q^(6) to zero at the first and last sample whatever the data
// and however small λ is. A rest-to-rest quintic move has snap ≠ 0 at its ends, so its
// samples would not give back its snap there (measured: 100 % error in q^(4) at the ends with
// penaltyOrder = 4). With r = d + 1 every polynomial of degree ≤ d (for d = 7: the degree-5
// and degree-7 moves of MATH.md §10; degree = 9 adds the degree-9 move) is reproduced for any
// λ, and no artificial end condition is imposed. penaltyOrder = (d + 1)/2 remains available.
//
// Smoothing parameter. λ is expressed by a time scale b through λ = ρ b^(2r), with
// ρ = Σ w_i / (t_N − t_1) the sample density: away from the ends the fit acts on a sinusoid of
// angular frequency ω roughly as the filter 1 / (1 + (ω b)^(2r)): components much slower than
// 1/b pass unchanged, faster ones are removed. `smoothing` gives b in units of the mean sample
// spacing h̄ = (t_N − t_1)/(N − 1), which makes it independent of the time unit and of the
// recording's length: smoothing = 40 at 1 kHz is b = 40 ms, a half-power frequency 1/(2π b) ≈ 4 Hz.
// smoothing < 0 (the default) chooses b per joint by generalised cross-validation,
//   GCV(b) = (1/N) Σ w_i (y_i − q(t_i))² / (1 − γ tr H / N)²,  H the hat matrix, γ = 1.4
// (Kim and Gu's modified GCV: with γ = 1 one noisy sample set in twenty or so was fitted with
// half the right b, and a q^(4) error ten times larger),
// minimised over a geometric grid b ∈ [h̄/2, t_N − t_1] (ratio √2) refined by a parabola in
// log b; tr H = tr((BᵀWB + λP)^(−1) BᵀWB) uses only the band of the inverse, computed from
// the triangular factor (Hutchinson–de Hoog). Residuals below 10^(−12) of the data's magnitude
// count as that level, so exact data get the smoothest fit, not one that fits rounding noise.
// GCV aims at the best q; for q^(4) a somewhat larger b can be better (give it explicitly).
//
// Knots and numerics. Knots at every sample would let λP outweigh the data by (b/Δ)^(2r) 4^r,
// beyond double precision for the b that noisy data need (b ≈ 10 … 100 h̄). The knot spacing
// is therefore tied to b: Δ ≈ b/κ with κ = max(1, (2^16 / 4^r)^(1/(2r))) (κ = 1 for r = 8), but
// at most N/2 − d and at least 1 intervals, so every coefficient is seen by about two samples
// or more; a septic on knots b apart still represents everything the penalty lets through.
// The penalty never drops below that of b = Δ/2 (so a requested smoothing below about 1 acts
// as that; smoothing() reports the value used): it is what fixes the coefficients of the
// B-splines that reach beyond the span, which the data barely see. The penalised least squares
// problem, rows √w_i B(t_i) and √λ (penalty rows), is solved by Givens rotations into a banded
// triangle (half-bandwidth d + 1), without forming the normal equations whose condition number
// is the square: O((N + K) d²) per fit and per joint column, about 30 fits for GCV.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "trajectory/trajectory.hpp"

namespace appell::trajectory {

struct SmoothingOptions {
  int degree = 7;          // odd: 5, 7 or 9
  int penaltyOrder = 0;    // 0: degree + 1 (jump penalty, reproduces degree ≤ d); else 1 … degree
  double smoothing = -1;   // ≥ 0: b / h̄ (see above); < 0: chosen per joint by GCV
  Eigen::VectorXd weights; // empty: all 1; else N positive finite weights w_i (e.g. 1/σ_i²)
};

class SmoothingSpline final : public Trajectory {
 public:
  // times: t_1 < … < t_N (s), finite, N ≥ max(2, r) (r the penalty order: 8 by default).
  // Samples at non-uniform times are fine; intervals without samples are bridged by the penalty.
  // values: n × N, column i = measured q(t_i). Throws std::invalid_argument with a message
  // that starts with the offending argument ("times: …", "values: …", "weights: …", …).
  SmoothingSpline(const Eigen::VectorXd& times, const Eigen::MatrixXd& values,
                  const SmoothingOptions& options = SmoothingOptions());

  int dof() const override { return static_cast<int>(fits_.size()); }
  int degree() const { return degree_; }
  int penaltyOrder() const { return penaltyOrder_; }
  double startTime() const override { return startTime_; }
  double endTime() const override { return endTime_; }

  // Column k = q^(k)(t), k = 0 … maxOrder (zero above the degree). t in [t_1, t_N]; a t
  // outside by at most 1e-9 (t_N − t_1) is clamped, farther or non-finite throws std::out_of_range.
  void derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const override;

  // Per joint: sqrt( (1/N) Σ_i (y_i − q(t_i))² ) (unweighted).
  Eigen::VectorXd residualRms() const;
  // Per joint: the smoothing used (b / h̄): given (raised to Δ/(2h̄) if below) or chosen by GCV.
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
