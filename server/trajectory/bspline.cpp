#include "trajectory/bspline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "trajectory/validation.hpp"

namespace appell::trajectory {

BSpline::BSpline(int degree, std::vector<double> knots, Eigen::MatrixXd controlPoints)
    : degree_(degree), knots_(std::move(knots)), controlPoints_(std::move(controlPoints)) {
  const int d = degree_;
  if (d < 1 || d > kMaxDegree)
    throw std::invalid_argument("degree: expected 1.." + std::to_string(kMaxDegree) + ", got " + std::to_string(d));
  const int count = static_cast<int>(knots_.size());
  if (count < 2 * (d + 1))
    throw std::invalid_argument("knots: a clamped spline of degree " + std::to_string(d) + " needs at least " +
                                std::to_string(2 * (d + 1)) + " knots, got " + std::to_string(count));
  for (int i = 0; i < count; ++i) {
    if (!std::isfinite(knots_[i])) throw std::invalid_argument("knots: knot " + std::to_string(i) + " is not finite");
    if (i > 0 && knots_[i] < knots_[i - 1])
      throw std::invalid_argument("knots: knot " + std::to_string(i) + " (" + formatNumber(knots_[i]) + ") is below the one before it");
  }
  const double start = knots_.front(), end = knots_.back();
  if (!(end > start)) throw std::invalid_argument("knots: the last knot must lie after the first");
  for (int i = 1; i <= d; ++i)
    if (knots_[i] != start || knots_[count - 1 - i] != end)
      throw std::invalid_argument("knots: clamped means the first " + std::to_string(d + 1) + " knots equal the start time and the last " +
                                  std::to_string(d + 1) + " the end time (degree " + std::to_string(d) + ")");
  for (int i = d + 1; i < count - d - 1; ++i)
    if (!(knots_[i] > start && knots_[i] < end))
      throw std::invalid_argument("knots: knot " + std::to_string(i) + " (" + formatNumber(knots_[i]) +
                                  ") should lie strictly inside, or the ends hold more than " + std::to_string(d + 1) + " knots");
  for (int i = d + 1; i + d < count - d - 1; ++i)
    if (knots_[i] == knots_[i + d])
      throw std::invalid_argument("knots: the inside knot " + formatNumber(knots_[i]) + " is repeated more than " + std::to_string(d) +
                                  " times (the degree)");
  if (controlPoints_.cols() != count - d - 1)
    throw std::invalid_argument("control points: expected " + std::to_string(count - d - 1) + " (knots − degree − 1), got " +
                                std::to_string(controlPoints_.cols()));
  if (!controlPoints_.allFinite()) throw std::invalid_argument("control points: not all finite");
}

std::vector<Breakpoint> BSpline::breakpoints() const {
  std::vector<Breakpoint> out;
  const int last = static_cast<int>(controlPoints_.cols());  // knots_[last] is the first end knot
  for (int i = degree_ + 1; i < last;) {
    int j = i;
    while (j < last && knots_[j] == knots_[i]) ++j;
    out.push_back({knots_[i], degree_ - (j - i)});
    i = j;
  }
  return out;
}

std::vector<double> BSpline::clampedKnots(int degree, double start, double end, const std::vector<double>& interior) {
  std::vector<double> knots(degree + 1, start);
  knots.insert(knots.end(), interior.begin(), interior.end());
  knots.insert(knots.end(), degree + 1, end);
  return knots;
}

int BSpline::spanAndBasis(double t, int maxOrder, double (&ders)[kMaxDegree + 1][kMaxDegree + 1]) const {
  const double start = startTime(), end = endTime();
  const double slack = 1e-9 * (end - start);
  if (!(t >= start - slack && t <= end + slack))
    throw std::out_of_range("time " + formatNumber(t) + " s is outside the spline [" + formatNumber(start) + ", " + formatNumber(end) + "] s");
  t = std::clamp(t, start, end);
  const int d = degree_, m = static_cast<int>(controlPoints_.cols());
  // The span s with u_s ≤ t < u_{s+1}; at the end, the last non-empty one.
  int s = m - 1;
  if (t < end) s = static_cast<int>(std::upper_bound(knots_.begin() + d, knots_.begin() + m, t) - knots_.begin()) - 1;

  // Cox–de Boor, triangle by triangle: basis[j][r] holds N of degree j at row r (upper
  // triangle, r ≤ j), and width[j][r] the knot difference u_{s+r+1} − u_{s+1−j+r} (lower).
  double basis[kMaxDegree + 1][kMaxDegree + 1], left[kMaxDegree + 1], right[kMaxDegree + 1];
  basis[0][0] = 1;
  for (int j = 1; j <= d; ++j) {
    left[j] = t - knots_[s + 1 - j];
    right[j] = knots_[s + j] - t;
    double carried = 0;
    for (int r = 0; r < j; ++r) {
      basis[j][r] = right[r + 1] + left[j - r];  // lower triangle: the knot difference
      const double ratio = basis[r][j - 1] / basis[j][r];
      basis[r][j] = carried + right[r + 1] * ratio;
      carried = left[j - r] * ratio;
    }
    basis[j][j] = carried;
  }
  for (int j = 0; j <= d; ++j) ders[0][j] = basis[j][d];

  // Derivatives: N^(k) of degree d is a combination of the degree d − k functions, with
  // coefficients a_{k,j} from the recursion a_{k,j} = (a_{k−1,j} − a_{k−1,j−1}) / (knot difference).
  const int orders = std::min(maxOrder, d);
  double a[2][kMaxDegree + 1];
  for (int r = 0; r <= d; ++r) {
    int previous = 0, current = 1;
    a[0][0] = 1;
    for (int k = 1; k <= orders; ++k) {
      double sum = 0;
      const int rk = r - k, pk = d - k;
      if (r >= k) {
        a[current][0] = a[previous][0] / basis[pk + 1][rk];
        sum = a[current][0] * basis[rk][pk];
      }
      const int first = rk >= -1 ? 1 : -rk, last = r - 1 <= pk ? k - 1 : d - r;
      for (int j = first; j <= last; ++j) {
        a[current][j] = (a[previous][j] - a[previous][j - 1]) / basis[pk + 1][rk + j];
        sum += a[current][j] * basis[rk + j][pk];
      }
      if (r <= pk) {
        a[current][k] = -a[previous][k - 1] / basis[pk + 1][r];
        sum += a[current][k] * basis[r][pk];
      }
      ders[k][r] = sum;
      std::swap(previous, current);
    }
  }
  double factor = d;  // d! / (d − k)!
  for (int k = 1; k <= orders; ++k) {
    for (int j = 0; j <= d; ++j) ders[k][j] *= factor;
    factor *= d - k;
  }
  return s;
}

void BSpline::derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const {
  double ders[kMaxDegree + 1][kMaxDegree + 1];
  const int s = spanAndBasis(t, maxOrder, ders), d = degree_;
  out.setZero();
  for (int k = 0; k <= std::min(maxOrder, d); ++k)
    for (int j = 0; j <= d; ++j) out.col(k) += ders[k][j] * controlPoints_.col(s - d + j);
}

void BSpline::basisInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const {
  double ders[kMaxDegree + 1][kMaxDegree + 1];
  const int s = spanAndBasis(t, maxOrder, ders), d = degree_;
  out.setZero();
  for (int k = 0; k <= std::min(maxOrder, d); ++k)
    for (int j = 0; j <= d; ++j) out(k, s - d + j) = ders[k][j];
}

}  // namespace appell::trajectory
