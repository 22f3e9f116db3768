#include "trajectory/spline.hpp"

#include "trajectory/bspline.hpp"
#include "trajectory/validation.hpp"

#include <Eigen/LU>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace appell::trajectory {
namespace {

constexpr int kDegree = 9;
constexpr int kCoefficients = kDegree + 1;  // 10 per piece
constexpr int kHermiteOrder = 4;            // derivatives 0 … 4 fixed at each end of a piece
constexpr int kEndValues = kHermiteOrder + 1;

// c (c−1) … (c−k+1) = d^k/ds^k s^c / s^(c−k); zero when k > c.
double fallingFactorial(int c, int k) {
  double f = 1;
  for (int i = 0; i < k; ++i) f *= c - i;
  return f;
}

// The degree-9 Hermite basis on [0, 1]: coefficients a = H δ, where
// δ = (p(0), p'(0), …, p''''(0), p(1), p'(1), …, p''''(1)) (derivatives in s) and
// p(s) = Σ a_c s^c. H is the inverse of the 10 × 10 moment matrix
//   S(k, c) = d^k s^c/ds^k at s = 0 (= k! δ_kc),  S(5 + k, c) = d^k s^c/ds^k at s = 1 (= c!/(c−k)!),
// inverted once in long double so that every entry of H is correct to double precision.
const Eigen::Matrix<double, kCoefficients, kCoefficients>& hermiteInverse() {
  static const Eigen::Matrix<double, kCoefficients, kCoefficients> inverse = [] {
    using Matrix = Eigen::Matrix<long double, kCoefficients, kCoefficients>;
    Matrix moments = Matrix::Zero();
    for (int k = 0; k < kEndValues; ++k)
      for (int c = k; c < kCoefficients; ++c) {
        if (c == k) moments(k, c) = static_cast<long double>(fallingFactorial(c, k));
        moments(kEndValues + k, c) = static_cast<long double>(fallingFactorial(c, k));
      }
    const Matrix inv = moments.fullPivLu().inverse();
    return Eigen::Matrix<double, kCoefficients, kCoefficients>(inv.cast<double>());
  }();
  return inverse;
}




void validateFinite(const Eigen::MatrixXd& m, const std::string& name) {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!std::isfinite(m(i, j)))
        throw std::invalid_argument(name + ": expected finite values, got " + name + "(" + std::to_string(i) +
                                    ", " + std::to_string(j) + ") = " + formatNumber(m(i, j)));
}

// n × 4 end derivatives (orders 1 … 4) from the caller's n × r (r ≤ 4, or 0 × 0 for rest).
Eigen::MatrixXd endConditions(const Eigen::MatrixXd& given, Eigen::Index n, const std::string& name) {
  Eigen::MatrixXd full = Eigen::MatrixXd::Zero(n, kHermiteOrder);
  if (given.size() == 0) return full;
  if (given.rows() != n || given.cols() > kHermiteOrder)
    throw std::invalid_argument(name + ": expected n × r with n = " + std::to_string(n) +
                                " joints and r <= 4 (columns: orders 1..4), got " + std::to_string(given.rows()) +
                                " × " + std::to_string(given.cols()));
  validateFinite(given, name);
  full.leftCols(given.cols()) = given;
  return full;
}

}  // namespace

WaypointSpline::WaypointSpline(const Eigen::VectorXd& times, const Eigen::MatrixXd& positions)
    : WaypointSpline(times, positions, Eigen::MatrixXd(), Eigen::MatrixXd()) {}

WaypointSpline::WaypointSpline(const Eigen::VectorXd& times, const Eigen::MatrixXd& positions,
                               const Eigen::MatrixXd& startDerivatives, const Eigen::MatrixXd& endDerivatives) {
  requireIncreasingTimes(times, 2);
  const int m = static_cast<int>(times.size()) - 1;
  if (positions.rows() < 1 || positions.cols() != m + 1)
    throw std::invalid_argument("positions: expected n × (m+1) with n >= 1 joints and m+1 = " +
                                std::to_string(m + 1) + " columns (one per time), got " +
                                std::to_string(positions.rows()) + " × " + std::to_string(positions.cols()));
  validateFinite(positions, "positions");
  dof_ = positions.rows();
  const Eigen::Index n = dof_;
  const Eigen::MatrixXd startD = endConditions(startDerivatives, n, "startDerivatives");
  const Eigen::MatrixXd endD = endConditions(endDerivatives, n, "endDerivatives");
  times_.assign(times.data(), times.data() + times.size());

  std::vector<double> h(m);  // steps
  for (int i = 0; i < m; ++i) h[i] = times(i + 1) - times(i);

  // knotDerivatives[j](joint, k) = q^(k)(t_j), k = 0 … 4.
  std::vector<Eigen::MatrixXd> knotDerivatives(m + 1, Eigen::MatrixXd::Zero(n, kEndValues));
  for (int j = 0; j <= m; ++j) knotDerivatives[j].col(0) = positions.col(j);
  knotDerivatives[0].rightCols(kHermiteOrder) = startD;
  knotDerivatives[m].rightCols(kHermiteOrder) = endD;

  if (m > 1) {
    // The inside knots' derivatives 1 … 4, from the same interpolant in B-spline form: degree 9
    // on the times as clamped knots (each inside one simple: C^8 there), its m + 9 control
    // points fixed by the m + 1 positions and the 4 derivatives at each end. B-splines keep
    // this system well conditioned however uneven the times are (de Boor); equations in the
    // knot derivatives themselves, scaled by (h̄/h)^8, lost every digit where one interval was
    // a thousand times shorter than the next (a ramp came back 2,000 rad off).
    const int controls = m + kDegree;
    const std::vector<double> inside(times.data() + 1, times.data() + m);
    const BSpline basis(kDegree, BSpline::clampedKnots(kDegree, times(0), times(m), inside), Eigen::MatrixXd::Zero(1, controls));
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(static_cast<std::size_t>(controls) * kCoefficients);
    Eigen::MatrixXd rhs(controls, n);
    int row = 0;
    // q^(k)(t) = value: one row over the control points that are nonzero at t, times step^k
    // (the end piece's length: the basis' k-th derivatives there grow as its inverse).
    const auto condition = [&](double t, int k, const Eigen::VectorXd& value, double step) {
      double ders[BSpline::kMaxDegree + 1][BSpline::kMaxDegree + 1];
      const int span = basis.spanAndBasis(t, k, ders);
      const double scale = std::pow(step, k);
      for (int j = 0; j <= kDegree; ++j)
        if (ders[k][j] != 0) entries.emplace_back(row, span - kDegree + j, scale * ders[k][j]);
      rhs.row(row++) = scale * value.transpose();
    };
    for (int k = 0; k < kEndValues; ++k) condition(times(0), k, knotDerivatives[0].col(k), h[0]);
    for (int j = 1; j < m; ++j) condition(times(j), 0, knotDerivatives[j].col(0), 1);
    for (int k = 0; k < kEndValues; ++k) condition(times(m), k, knotDerivatives[m].col(k), h[m - 1]);
    Eigen::SparseMatrix<double> system(controls, controls);
    system.setFromTriplets(entries.begin(), entries.end());
    system.makeCompressed();
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
    lu.compute(system);
    if (lu.info() != Eigen::Success) {
      throw std::invalid_argument("times: the spline system is singular in double precision (the shortest interval is " +
                                  formatNumber(*std::min_element(h.begin(), h.end())) + " s of " +
                                  formatNumber(times(m) - times(0)) + " s)");
    }
    Eigen::MatrixXd x = lu.solve(rhs);
    x += lu.solve(rhs - system * x);  // one step of iterative refinement
    const BSpline interpolant(kDegree, basis.knots(), x.transpose());
    Eigen::MatrixXd at(n, kEndValues);
    for (int j = 1; j < m; ++j) {
      interpolant.derivativesInto(times(j), kHermiteOrder, at);
      knotDerivatives[j].rightCols(kHermiteOrder) = at.rightCols(kHermiteOrder);
    }
  }

  // Each piece, expanded at both of its ends: a = H δ in s, and ã = H δ̃ in σ = 1 − s, where
  // δ̃ = ((−1)^k δ_{5+k}, (−1)^k δ_k)_k are the same end values seen from t_{i+1}. Evaluating
  // from the nearer end keeps the end values exact: a degree-9 polynomial in s summed at s = 1
  // would lose digits to cancellation.
  const auto& hermite = hermiteInverse();
  coefficients_.resize(n, static_cast<Eigen::Index>(2 * kCoefficients) * m);
  for (int i = 0; i < m; ++i) {
    Eigen::Matrix<double, Eigen::Dynamic, kCoefficients> delta(n, kCoefficients), mirrored(n, kCoefficients);
    for (int k = 0; k < kEndValues; ++k) {
      const double hk = std::pow(h[i], k), sign = k % 2 ? -1.0 : 1.0;
      delta.col(k) = hk * knotDerivatives[i].col(k);
      delta.col(kEndValues + k) = hk * knotDerivatives[i + 1].col(k);
      mirrored.col(k) = sign * delta.col(kEndValues + k);
      mirrored.col(kEndValues + k) = sign * delta.col(k);
    }
    coefficients_.middleCols(2 * kCoefficients * i, kCoefficients) = delta * hermite.transpose();
    coefficients_.middleCols(2 * kCoefficients * i + kCoefficients, kCoefficients) = mirrored * hermite.transpose();
  }
}

Eigen::MatrixXd WaypointSpline::pieceDerivatives(int piece, double t, int maxOrder) const {
  if (maxOrder < 0) throw std::invalid_argument("maxOrder: expected a value >= 0, got " + std::to_string(maxOrder));
  if (piece < 0 || piece >= pieces()) throw std::out_of_range("piece: expected 0.." + std::to_string(pieces() - 1));
  Eigen::MatrixXd out(dof_, maxOrder + 1);
  pieceDerivativesInto(piece, t, maxOrder, out);
  return out;
}

void WaypointSpline::pieceDerivativesInto(int piece, double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const {
  const double h = times_[piece + 1] - times_[piece];
  // From t_i in s, or from t_{i+1} in σ = 1 − s (d/ds = −d/dσ), whichever is nearer.
  const bool fromRight = (t - times_[piece]) / h > 0.5;
  const double s = fromRight ? (times_[piece + 1] - t) / h : (t - times_[piece]) / h;
  const auto a = coefficients_.middleCols(2 * kCoefficients * piece + (fromRight ? kCoefficients : 0), kCoefficients);
  out.setZero();
  double scale = 1;  // (±h)^(−k)
  const double step = fromRight ? -h : h;
  for (int k = 0; k <= std::min(maxOrder, kDegree); ++k, scale /= step) {
    for (Eigen::Index j = 0; j < dof_; ++j) {
      double sum = 0;
      for (int c = kDegree; c >= k; --c) sum = sum * s + a(j, c) * fallingFactorial(c, k);  // Horner in s
      out(j, k) = sum * scale;
    }
  }
}

void WaypointSpline::derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const {
  const double t0 = times_.front(), tm = times_.back();
  const double slack = 1e-9 * (tm - t0);
  if (!(t >= t0 - slack && t <= tm + slack))
    throw std::out_of_range("t: expected a time in [" + formatNumber(t0) + ", " + formatNumber(tm) + "], got " +
                            formatNumber(t));
  t = std::clamp(t, t0, tm);
  // Piece i holds [t_i, t_{i+1}); the last piece also holds t_m.
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  const int piece = std::min(static_cast<int>(it - times_.begin()) - 1, pieces() - 1);
  pieceDerivativesInto(piece, t, maxOrder, out);
}

}  // namespace appell::trajectory
