#include "trajectory/smoothing_spline.hpp"

#include "trajectory/validation.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace appell::trajectory {
namespace {

// The knot spacing is Δ = b/κ with κ^(2r) 4^r = kConditionTarget: the largest penalty
// eigenvalue per coefficient, relative to the data's, stays below this (see the header).
constexpr double kConditionTarget = 65536.0;
// The penalty never falls below that of b = Δ/2: it is what fixes the d coefficients of the
// B-splines that reach beyond the sample span, which the data alone barely see.
constexpr double kLeastSmoothing = 0.5;
// GCV with each degree of freedom counted 1.4 times (Kim & Gu's modified GCV, also mgcv's
// `gamma`): plain GCV now and then undersmooths badly, which the fourth derivative shows most.
constexpr double kGcvGamma = 1.4;

double fallingFactorial(int c, int k) {
  double f = 1;
  for (int i = 0; i < k; ++i) f *= c - i;
  return f;
}


// Uniform B-splines of degree d, knots τ_j = t_1 + jΔ for all integers j (extended beyond the
// span [τ_0, τ_K] at the same spacing), B_m supported on [τ_{m−d}, τ_{m+1}], m = 0 … K + d − 1.
// On interval i (u = (t − τ_i)/Δ ∈ [0, 1]) the splines that do not vanish are B_{i+l},
// l = 0 … d, and B_{i+l}(t) = Σ_p Q(l, p) u^p with the same Q on every interval. Q follows
// from the Cox–de Boor recursion done on polynomials in u (knots in units of Δ, interval 0):
//   B_{m,0} = [m = d],
//   B_{m,p} = (u − ξ_m)/(ξ_{m+p} − ξ_m) B_{m,p−1} + (ξ_{m+p+1} − u)/(ξ_{m+p+1} − ξ_{m+1}) B_{m+1,p−1},
// ξ_m = m − d, so both denominators equal p.
Eigen::MatrixXd uniformBasis(int d) {
  auto timesU = [&](const Eigen::VectorXd& v) {  // v(u) · u; the degree stays ≤ d
    Eigen::VectorXd w = Eigen::VectorXd::Zero(d + 1);
    w.tail(d) = v.head(d);
    return w;
  };
  std::vector<Eigen::VectorXd> b(d + 1, Eigen::VectorXd::Zero(d + 1));  // b[l] = B_{l,p}
  b[d](0) = 1;
  for (int p = 1; p <= d; ++p) {
    std::vector<Eigen::VectorXd> next(d + 1, Eigen::VectorXd::Zero(d + 1));
    for (int l = d - p; l <= d; ++l) {
      const double xi = l - d;  // ξ_l
      if (l >= d - p + 1) next[l] += (timesU(b[l]) - xi * b[l]) / p;
      if (l + 1 <= d) next[l] += ((xi + p + 1) * b[l + 1] - timesU(b[l + 1])) / p;
    }
    b = std::move(next);
  }
  Eigen::MatrixXd q(d + 1, d + 1);
  for (int l = 0; l <= d; ++l) q.row(l) = b[l].transpose();
  return q;
}

// Rows whose squares sum to the penalty, in u-derivatives, each over coefficients first … first + len − 1.
//   r = d + 1: one row per interior knot τ_k, first = k − 1: the jump of d^d p/du^d,
//     d! (Σ_l Q(l, d) c_{k+l} − Σ_l Q(l, d) c_{k−1+l})  (the (d+1)-th difference of c, up to sign);
//   r ≤ d: per interval i, first = i: the factors √μ vᵀ of M = ∫_0^1 B^(r) B^(r)ᵀ du = Σ μ v vᵀ,
//     with B_l^(r)(u) = Σ_{p≥r} Q(l, p) p!/(p−r)! u^(p−r).
Eigen::MatrixXd penaltyRows(const Eigen::MatrixXd& q, int r) {
  const int d = static_cast<int>(q.rows()) - 1;
  if (r == d + 1) {
    Eigen::MatrixXd jump(1, d + 2);
    for (int e = 0; e <= d + 1; ++e)
      jump(0, e) = fallingFactorial(d, d) * ((e >= 1 ? q(e - 1, d) : 0.0) - (e <= d ? q(e, d) : 0.0));
    return jump;
  }
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(d + 1, d + 1);
  for (int l = 0; l <= d; ++l)
    for (int k = 0; k <= d; ++k)
      for (int p = r; p <= d; ++p)
        for (int s = r; s <= d; ++s)
          m(l, k) += q(l, p) * fallingFactorial(p, r) * q(k, s) * fallingFactorial(s, r) / (p + s - 2 * r + 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(m);
  const double top = eigen.eigenvalues().maxCoeff();
  Eigen::MatrixXd rows(0, d + 1);
  for (int e = 0; e <= d; ++e) {
    const double mu = eigen.eigenvalues()(e);
    if (mu <= 1e-12 * top) continue;  // the d + 1 − r … polynomials of degree < r
    rows.conservativeResize(rows.rows() + 1, Eigen::NoChange);
    rows.row(rows.rows() - 1) = std::sqrt(mu) * eigen.eigenvectors().col(e).transpose();
  }
  return rows;
}

// Band matrix, symmetric, lower half-bandwidth p: (i, j), 0 ≤ i − j ≤ p, at i (p + 1) + i − j.
// Holds a unit-lower L and D of A = L D Lᵀ and gives the band of A^(−1).
class BandMatrix {
 public:
  BandMatrix(int size, int bandwidth)
      : n_(size), p_(bandwidth), a_(static_cast<size_t>(size) * (bandwidth + 1), 0.0) {}
  double& at(int i, int j) { return a_[static_cast<size_t>(i) * (p_ + 1) + (i - j)]; }  // i ≥ j
  double at(int i, int j) const { return a_[static_cast<size_t>(i) * (p_ + 1) + (i - j)]; }
  double symmetric(int i, int j) const { return i >= j ? at(i, j) : at(j, i); }

  // With at(i, j) = L_ij (i > j) and at(i, i) = D_i: Σ = A^(−1) within the band, from
  // Lᵀ Σ = D^(−1) L^(−1) (lower triangular, diagonal 1/D):
  //   Σ_ij = −Σ_{k=i+1}^{i+p} L_ki Σ_kj  (j > i),   Σ_ii = 1/D_i − Σ_{k=i+1}^{i+p} L_ki Σ_ki.
  BandMatrix inverseBand() const {
    BandMatrix s(n_, p_);
    for (int i = n_ - 1; i >= 0; --i) {
      const int last = std::min(n_ - 1, i + p_);
      for (int j = last; j > i; --j) {
        double v = 0;
        for (int k = i + 1; k <= last; ++k) v -= at(k, i) * s.symmetric(k, j);
        s.at(j, i) = v;
      }
      double v = 1.0 / at(i, i);
      for (int k = i + 1; k <= last; ++k) v -= at(k, i) * s.at(k, i);
      s.at(i, i) = v;
    }
    return s;
  }

 private:
  int n_, p_;
  std::vector<double> a_;
};

// min ‖M x − z‖² for a tall M whose rows each have at most w consecutive non-zeros, by Givens
// rotations into an upper band triangle R (row j over columns j … j + w − 1), row by row
// (de Boor's and Dierckx's way): no normal equations, so no squared condition number.
class BandedLeastSquares {
 public:
  BandedLeastSquares(int unknowns, int width, int rhsColumns)
      : n_(unknowns), w_(width), r_(static_cast<size_t>(unknowns) * width, 0.0),
        z_(RowMajor::Zero(unknowns, rhsColumns)), used_(unknowns, false), buffer_(2 * static_cast<size_t>(width), 0.0), rhs_(rhsColumns) {}

  // Adds the row (row[0 … len−1] at columns first …, len ≤ w) with right-hand side `rhs`.
  // Rows must come in non-decreasing `first`: then R rows beyond first + w − 1 are still empty
  // and a row is absorbed after at most w rotations (O(w (w + m)) per row).
  template <class Rhs>
  void addRow(int first, const double* row, int len, const Rhs& rhs) {
    // buffer_[offset + k] holds the entry at column j + k while the row meets R row j; with
    // the ordering above nothing reaches beyond column first + w − 1.
    std::fill(buffer_.begin(), buffer_.end(), 0.0);
    std::copy(row, row + len, buffer_.begin());
    rhs_ = rhs;
    const int last = std::min(n_, first + w_);
    for (int j = first, offset = 0; j < last; ++j, ++offset) {
      double* x = &buffer_[offset];
      if (x[0] == 0) continue;
      double* rj = &r_[static_cast<size_t>(j) * w_];
      if (!used_[j]) {
        std::copy(x, x + w_, rj);
        z_.row(j) = rhs_;
        used_[j] = true;
        return;
      }
      const double h = std::sqrt(rj[0] * rj[0] + x[0] * x[0]), c = rj[0] / h, s = x[0] / h;
      rj[0] = h;
      x[0] = 0;
      for (int k = 1; k < w_; ++k) {
        const double a = rj[k], b = x[k];
        rj[k] = c * a + s * b;
        x[k] = c * b - s * a;
      }
      for (Eigen::Index k = 0; k < rhs_.size(); ++k) {
        const double a = z_(j, k), b = rhs_(k);
        z_(j, k) = c * a + s * b;
        rhs_(k) = c * b - s * a;
      }
    }
  }

  // x = R^(−1) z; false if R is (numerically) singular.
  bool solve(Eigen::MatrixXd& solution) const {
    double largest = 0;
    for (int j = 0; j < n_; ++j) largest = std::max(largest, std::abs(r(j, 0)));
    for (int j = 0; j < n_; ++j)
      if (!used_[j] || !(std::abs(r(j, 0)) > 1e-13 * largest)) return false;
    RowMajor x = z_;
    for (int i = n_ - 1; i >= 0; --i) {
      for (int k = 1; k < w_ && i + k < n_; ++k) x.row(i) -= r(i, k) * x.row(i + k);
      x.row(i) /= r(i, 0);
    }
    solution = x;
    return true;
  }

  // Band of (MᵀM)^(−1) = (RᵀR)^(−1): RᵀR = L D Lᵀ with L_ij = R_ji / R_jj, D_j = R_jj².
  BandMatrix inverseBand() const {
    BandMatrix ldl(n_, w_ - 1);
    for (int j = 0; j < n_; ++j) {
      ldl.at(j, j) = r(j, 0) * r(j, 0);
      for (int k = 1; k < w_ && j + k < n_; ++k) ldl.at(j + k, j) = r(j, k) / r(j, 0);
    }
    return ldl.inverseBand();
  }

 private:
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  double r(int j, int k) const { return r_[static_cast<size_t>(j) * w_ + k]; }  // R(j, j + k)
  int n_, w_;
  std::vector<double> r_;
  RowMajor z_;
  std::vector<bool> used_;
  std::vector<double> buffer_;
  Eigen::RowVectorXd rhs_;
};

// One penalised least-squares fit of every joint for a time scale b.
struct Fit {
  bool ok = false;
  double b = 0;                  // effective time scale, ≥ Δ/2
  double spacing = 0;            // Δ
  int intervals = 0;             // K
  Eigen::MatrixXd coefficients;  // (K + d) × n
  Eigen::VectorXd weightedRss, rss;
  double trace = 0;              // tr H
};

struct Problem {
  const Eigen::VectorXd& times;
  const Eigen::MatrixXd& values;  // n × N
  Eigen::VectorXd weights;
  int degree, order;
  double span, meanSpacing, density, kappa;
  Eigen::MatrixXd basis;      // Q
  Eigen::MatrixXd penalty;    // penaltyRows(Q, r)

  // Knot intervals for a time scale b: Δ ≈ b/κ, at most N/2 − d intervals (so K + d ≤ N/2
  // coefficients, each seen by about two samples or more), at least one.
  int intervalsFor(double b) const {
    const int samples = static_cast<int>(times.size());
    const int most = std::max(1, samples / 2 - degree);
    const double forB = std::floor(span * kappa / b * (1 + 1e-12));
    return static_cast<int>(std::clamp(forB, 1.0, static_cast<double>(most)));
  }

  Fit fit(double b, bool withTrace) const {
    Fit out;
    const int d = degree, n = static_cast<int>(values.rows()), samples = static_cast<int>(times.size());
    out.intervals = intervalsFor(b);
    out.spacing = span / out.intervals;
    out.b = std::max(b, kLeastSmoothing * out.spacing);
    const int unknowns = out.intervals + d;
    const bool jumpPenalty = order == d + 1;
    BandedLeastSquares ls(unknowns, jumpPenalty ? d + 2 : d + 1, n);

    // Rows in order of their first column (see BandedLeastSquares): the penalty rows with first
    // column ≤ i go in before the data rows of interval i.
    // Penalty rows, scaled by √(λ Δ^(1−2r)) = √(ρ Δ (b/Δ)^(2r)) (the penalty in u-derivatives):
    // one jump row per interior knot τ_k (first column k − 1), or the rows of interval i (first i).
    const Eigen::MatrixXd rows = std::sqrt(density * out.spacing * std::pow(out.b / out.spacing, 2 * order)) * penalty;
    const Eigen::RowVectorXd zero = Eigen::RowVectorXd::Zero(n);
    const int rowLength = static_cast<int>(rows.cols());
    Eigen::RowVectorXd row(rowLength);
    const int penaltyFirst = jumpPenalty ? 1 : 0, penaltyEnd = out.intervals;  // τ_k or interval i
    int nextPenalty = penaltyFirst;
    auto addPenaltyUpTo = [&](int column) {
      for (; nextPenalty < penaltyEnd && nextPenalty - penaltyFirst <= column; ++nextPenalty)
        for (Eigen::Index e = 0; e < rows.rows(); ++e) {
          row = rows.row(e);
          ls.addRow(nextPenalty - penaltyFirst, row.data(), rowLength, zero);
        }
    };

    // Data rows √w_s B(t_s) with right-hand side √w_s y_s; BᵀWB for tr H.
    BandMatrix gram(unknowns, d);
    std::vector<int> first(samples);
    Eigen::MatrixXd at(samples, d + 1);  // B_{first+l}(t_s)
    Eigen::RowVectorXd weighted(d + 1);
    for (int s = 0; s < samples; ++s) {
      const double x = (times(s) - times(0)) / out.spacing;
      const int i = std::clamp(static_cast<int>(std::floor(x)), 0, out.intervals - 1);
      const double u = x - i;
      first[s] = i;
      for (int l = 0; l <= d; ++l) {
        double v = 0;
        for (int p = d; p >= 0; --p) v = v * u + basis(l, p);
        at(s, l) = v;
      }
      const double w = weights(s), root = std::sqrt(w);
      weighted = root * at.row(s);
      addPenaltyUpTo(i);
      ls.addRow(i, weighted.data(), d + 1, root * values.col(s).transpose());
      if (withTrace)
        for (int l = 0; l <= d; ++l)
          for (int m = 0; m <= l; ++m) gram.at(i + l, i + m) += w * at(s, l) * at(s, m);
    }
    addPenaltyUpTo(unknowns);
    if (!ls.solve(out.coefficients)) return out;

    out.weightedRss = Eigen::VectorXd::Zero(n);
    out.rss = Eigen::VectorXd::Zero(n);
    for (int j = 0; j < n; ++j)
      for (int s = 0; s < samples; ++s) {
        double fitted = 0;
        for (int l = 0; l <= d; ++l) fitted += out.coefficients(first[s] + l, j) * at(s, l);
        const double r2 = (values(j, s) - fitted) * (values(j, s) - fitted);
        out.rss(j) += r2;
        out.weightedRss(j) += weights(s) * r2;
      }
    if (withTrace) {
      // tr H = tr((BᵀWB + λP)^(−1) BᵀWB) = Σ_ij Σ_ij G_ij over the band of G = BᵀWB.
      const BandMatrix inverse = ls.inverseBand();
      double trace = 0;
      for (int i = 0; i < unknowns; ++i) {
        trace += inverse.at(i, i) * gram.at(i, i);
        for (int j = std::max(0, i - d); j < i; ++j) trace += 2 * inverse.at(i, j) * gram.at(i, j);
      }
      out.trace = trace;
    }
    out.ok = true;
    return out;
  }

  // GCV(b) = (1/N) Σ w_i r_i² / (1 − γ tr H/N)² for joint j, γ = kGcvGamma. An RMS residual
  // below 10^(−12) of the data's magnitude is below what the fit resolves in double precision
  // (the rounding of N rotations) and counts as that level: exact data then get the smoothest
  // fit (smallest tr H) instead of one that chases rounding noise.
  double gcv(const Fit& f, int j) const {
    const double samples = static_cast<double>(times.size());
    const double freedom = 1 - kGcvGamma * f.trace / samples;
    if (!f.ok || !(freedom > 1e-9)) return std::numeric_limits<double>::infinity();
    const double rounding = 1e-12 * values.row(j).cwiseAbs().maxCoeff();
    const double rss = std::max(f.weightedRss(j), weights.sum() * rounding * rounding);
    return rss / samples / (freedom * freedom);
  }
};

void validate(const Eigen::VectorXd& times, const Eigen::MatrixXd& values, const SmoothingOptions& options,
              int order) {
  if (options.degree != 5 && options.degree != 7 && options.degree != 9)
    throw std::invalid_argument("degree: expected 5, 7 or 9, got " + std::to_string(options.degree));
  if (options.penaltyOrder < 0 || options.penaltyOrder > options.degree)
    throw std::invalid_argument("penaltyOrder: expected 0 (degree + 1) or 1.." + std::to_string(options.degree) +
                                ", got " + std::to_string(options.penaltyOrder));
  if (std::isnan(options.smoothing) || std::isinf(options.smoothing))
    throw std::invalid_argument("smoothing: expected a finite number (< 0: cross-validation), got " +
                                formatNumber(options.smoothing));
  requireIncreasingTimes(times, std::max(2, order), "penalty order " + std::to_string(order));
  if (values.rows() < 1 || values.cols() != times.size())
    throw std::invalid_argument("values: expected n × N with n >= 1 joints and N = " + std::to_string(times.size()) +
                                " columns (one per time), got " + std::to_string(values.rows()) + " × " +
                                std::to_string(values.cols()));
  for (Eigen::Index s = 0; s < values.cols(); ++s)
    for (Eigen::Index i = 0; i < values.rows(); ++i)
      if (!std::isfinite(values(i, s)))
        throw std::invalid_argument("values: expected finite values, got values(" + std::to_string(i) + ", " +
                                    std::to_string(s) + ") = " + formatNumber(values(i, s)));
  if (options.weights.size() != 0) {
    if (options.weights.size() != times.size())
      throw std::invalid_argument("weights: expected N = " + std::to_string(times.size()) + " values, got " +
                                  std::to_string(options.weights.size()));
    for (Eigen::Index s = 0; s < options.weights.size(); ++s)
      if (!(options.weights(s) > 0) || !std::isfinite(options.weights(s)))
        throw std::invalid_argument("weights: expected finite values > 0, got w[" + std::to_string(s) +
                                    "] = " + formatNumber(options.weights(s)));
  }
}

}  // namespace

SmoothingSpline::SmoothingSpline(const Eigen::VectorXd& times, const Eigen::MatrixXd& values,
                                 const SmoothingOptions& options) {
  const int order = options.penaltyOrder == 0 ? options.degree + 1 : options.penaltyOrder;
  validate(times, values, options, order);
  degree_ = options.degree;
  penaltyOrder_ = order;
  startTime_ = times(0);
  endTime_ = times(times.size() - 1);
  const int d = degree_, n = static_cast<int>(values.rows());
  const double samples = static_cast<double>(times.size());

  Problem problem{times, values, {}, d, order, 0, 0, 0, 0, uniformBasis(d), {}};
  problem.weights = options.weights.size() ? options.weights : Eigen::VectorXd::Ones(times.size());
  problem.span = endTime_ - startTime_;
  problem.meanSpacing = problem.span / (samples - 1);
  problem.density = problem.weights.sum() / problem.span;
  problem.kappa = std::max(1.0, std::pow(kConditionTarget / std::pow(4.0, order), 1.0 / (2 * order)));
  problem.penalty = penaltyRows(problem.basis, order);
  // Per joint: the chosen fit.
  std::vector<double> bestScore(n, std::numeric_limits<double>::infinity()), bestB(n, 0);
  std::vector<Fit> best(n);
  auto keep = [&](const Fit& f, int j, double score) {
    bestScore[j] = score;
    bestB[j] = f.b;
    best[j].ok = true;
    best[j].spacing = f.spacing;
    best[j].intervals = f.intervals;
    best[j].coefficients = f.coefficients.col(j);
    best[j].rss = f.rss.segment(j, 1);
  };

  if (options.smoothing >= 0) {
    const double b = options.smoothing * problem.meanSpacing;
    const Fit f = problem.fit(b, false);
    if (!f.ok)
      throw std::invalid_argument("smoothing: " + formatNumber(options.smoothing) +
                                  " leaves the fit undetermined (knot intervals without samples); use a larger value");
    for (int j = 0; j < n; ++j) keep(f, j, 0);
  } else {
    // Geometric grid in b, then a parabola through the three grid values around each joint's minimum.
    const double low = 0.5 * problem.meanSpacing, high = problem.span, ratio = std::sqrt(2.0);
    std::vector<double> grid;
    for (double b = low; b < high * ratio; b *= ratio) grid.push_back(std::min(b, high));
    Eigen::MatrixXd scores(grid.size(), n);
    for (size_t g = 0; g < grid.size(); ++g) {
      const Fit f = problem.fit(grid[g], true);
      for (int j = 0; j < n; ++j) {
        scores(g, j) = problem.gcv(f, j);
        if (scores(g, j) < bestScore[j]) keep(f, j, scores(g, j));
      }
    }
    for (int j = 0; j < n; ++j) {
      Eigen::Index g = 0;
      scores.col(j).minCoeff(&g);
      if (g == 0 || g + 1 >= static_cast<Eigen::Index>(grid.size())) continue;
      const double x0 = std::log(grid[g - 1]), x1 = std::log(grid[g]), x2 = std::log(grid[g + 1]);
      const double f0 = std::log(scores(g - 1, j)), f1 = std::log(scores(g, j)), f2 = std::log(scores(g + 1, j));
      if (!std::isfinite(f0) || !std::isfinite(f1) || !std::isfinite(f2)) continue;
      // Vertex of the parabola through (x0, f0), (x1, f1), (x2, f2).
      const double num = (x1 - x0) * (x1 - x0) * (f1 - f2) - (x1 - x2) * (x1 - x2) * (f1 - f0);
      const double den = (x1 - x0) * (f1 - f2) - (x1 - x2) * (f1 - f0);
      if (!(std::abs(den) > 0)) continue;
      const double x = x1 - 0.5 * num / den;
      if (!(x > x0 && x < x2)) continue;
      const Fit f = problem.fit(std::exp(x), true);
      const double score = problem.gcv(f, j);
      if (score < bestScore[j]) keep(f, j, score);
    }
    for (int j = 0; j < n; ++j) {
      if (best[j].ok) continue;
      // GCV's denominator 1 − γ tr H / N stays positive only with more than γ (d + 1) samples
      // (tr H ≥ d + 1: the polynomials of degree ≤ d are not penalised).
      const double needed = kGcvGamma * (d + 1);
      if (samples <= needed)
        throw std::invalid_argument(std::to_string(times.size()) + " samples are too few for cross-validation to choose the "
                                    "smoothing of a degree-" + std::to_string(d) + " fit (it needs more than 1.4 (degree + 1) = " +
                                    formatNumber(needed, 3) + "); give more samples, a lower degree or a smoothing");
      throw std::invalid_argument("cross-validation found no smoothing that determines the fit (knot intervals "
                                  "without samples); give a smoothing");
    }
  }

  fits_.resize(n);
  for (int j = 0; j < n; ++j) {
    JointFit& fit = fits_[j];
    fit.spacing = best[j].spacing;
    fit.intervals = best[j].intervals;
    fit.smoothing = bestB[j] / problem.meanSpacing;
    fit.residualRms = std::sqrt(best[j].rss(0) / samples);
    // poly(i, p) = Σ_l Q(l, p) c_{i+l}.
    fit.poly.resize(fit.intervals, d + 1);
    for (int i = 0; i < fit.intervals; ++i)
      fit.poly.row(i) = best[j].coefficients.col(0).segment(i, d + 1).transpose() * problem.basis;
  }
}

void SmoothingSpline::derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const {
  if (maxOrder < 0) throw std::invalid_argument("maxOrder: expected a value >= 0, got " + std::to_string(maxOrder));
  const double slack = 1e-9 * (endTime_ - startTime_);
  if (!(t >= startTime_ - slack && t <= endTime_ + slack))
    throw std::out_of_range("t: expected a time in [" + formatNumber(startTime_) + ", " + formatNumber(endTime_) +
                            "], got " + formatNumber(t));
  t = std::clamp(t, startTime_, endTime_);
  out.setZero();
  for (int j = 0; j < dof(); ++j) {
    const JointFit& fit = fits_[j];
    const double x = (t - startTime_) / fit.spacing;
    const int i = std::clamp(static_cast<int>(std::floor(x)), 0, fit.intervals - 1);
    const double u = x - i;
    double scale = 1;  // Δ^(−k)
    for (int k = 0; k <= std::min(maxOrder, degree_); ++k, scale /= fit.spacing) {
      double sum = 0;
      for (int p = degree_; p >= k; --p) sum = sum * u + fit.poly(i, p) * fallingFactorial(p, k);
      out(j, k) = sum * scale;
    }
  }
}

Eigen::VectorXd SmoothingSpline::residualRms() const {
  Eigen::VectorXd r(dof());
  for (int j = 0; j < dof(); ++j) r(j) = fits_[j].residualRms;
  return r;
}

Eigen::VectorXd SmoothingSpline::smoothing() const {
  Eigen::VectorXd r(dof());
  for (int j = 0; j < dof(); ++j) r(j) = fits_[j].smoothing;
  return r;
}

Eigen::VectorXi SmoothingSpline::knotIntervals() const {
  Eigen::VectorXi r(dof());
  for (int j = 0; j < dof(); ++j) r(j) = fits_[j].intervals;
  return r;
}

}  // namespace appell::trajectory
