#include "trajectory/hermite_segments.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "trajectory/validation.hpp"

namespace appell::trajectory {

HermiteSegments::HermiteSegments(const Eigen::VectorXd& times, const Eigen::MatrixXd& positions, const Eigen::MatrixXd& velocities,
                                 const Eigen::MatrixXd& accelerations, const std::vector<int>& fields) {
  requireIncreasingTimes(times, 2);
  const Eigen::Index points = times.size();
  if (positions.cols() != points || velocities.cols() != points || accelerations.cols() != points ||
      velocities.rows() != positions.rows() || accelerations.rows() != positions.rows() ||
      static_cast<Eigen::Index>(fields.size()) != points)
    throw std::invalid_argument("positions: expected positions, velocities, accelerations and fields for every time");
  times_.assign(times.data(), times.data() + points);
  for (Eigen::Index i = 0; i + 1 < points; ++i) {
    const int given = std::min(fields[i], fields[i + 1]), degree = given == 3 ? 5 : given == 2 ? 3 : 1;
    degree_ = std::max(degree_, degree);
    const double h = times(i + 1) - times(i);
    const Eigen::VectorXd p0 = positions.col(i), delta = positions.col(i + 1) - p0;
    Eigen::MatrixXd c(positions.rows(), degree + 1);
    c.col(0) = p0;
    if (degree == 1) {
      c.col(1) = delta;
    } else {
      const Eigen::VectorXd v0 = h * velocities.col(i), v1 = h * velocities.col(i + 1);
      if (degree == 3) {
        c.col(1) = v0;
        c.col(2) = 3 * delta - 2 * v0 - v1;
        c.col(3) = -2 * delta + v0 + v1;
      } else {
        const Eigen::VectorXd a0 = h * h * accelerations.col(i), a1 = h * h * accelerations.col(i + 1);
        c.col(1) = v0;
        c.col(2) = a0 / 2;
        c.col(3) = 10 * delta - 6 * v0 - 4 * v1 - (3 * a0 - a1) / 2;
        c.col(4) = -15 * delta + 8 * v0 + 7 * v1 + (3 * a0 - 2 * a1) / 2;
        c.col(5) = 6 * delta - 3 * v0 - 3 * v1 - (a0 - a1) / 2;
      }
    }
    coefficients_.push_back(std::move(c));
  }
}

void HermiteSegments::segmentInto(int segment, double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const {
  const Eigen::MatrixXd& c = coefficients_.at(segment);
  const double h = times_[segment + 1] - times_[segment], s = (t - times_[segment]) / h;
  const int degree = static_cast<int>(c.cols()) - 1;
  out.setZero();
  for (int r = 0; r <= std::min(maxOrder, degree); ++r)
    for (int k = r; k <= degree; ++k) {
      double factor = std::pow(h, -r) * std::pow(s, k - r);  // · k! / (k − r)!
      for (int j = 0; j < r; ++j) factor *= k - j;
      out.col(r) += factor * c.col(k);
    }
}

Eigen::MatrixXd HermiteSegments::segmentDerivatives(int segment, double t, int maxOrder) const {
  Eigen::MatrixXd out(dof(), maxOrder + 1);
  segmentInto(segment, t, maxOrder, out);
  return out;
}

void HermiteSegments::derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const {
  const double start = times_.front(), end = times_.back(), slack = 1e-9 * (end - start);
  if (!(t >= start - slack && t <= end + slack))
    throw std::out_of_range("time " + formatNumber(t) + " s is outside the trajectory [" + formatNumber(start) + ", " +
                            formatNumber(end) + "] s");
  t = std::clamp(t, start, end);
  const int segment = std::min<int>(static_cast<int>(std::upper_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1,
                                    segments() - 1);
  segmentInto(segment, t, maxOrder, out);
}

}  // namespace appell::trajectory
