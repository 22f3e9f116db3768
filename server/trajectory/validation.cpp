#include "trajectory/validation.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace appell::trajectory {

std::string formatNumber(double v, int significantDigits) {
  std::ostringstream os;
  os.precision(significantDigits);
  os << v;
  return os.str();
}

int digitsApart(double value, double limit, int least) {
  int digits = least;
  while (digits < 17 && formatNumber(value, digits) == formatNumber(limit, digits)) ++digits;
  return digits;
}

void requireIncreasingTimes(const Eigen::VectorXd& times, Eigen::Index minimum, const std::string& why) {
  if (times.size() < minimum)
    throw std::invalid_argument("times: expected at least " + std::to_string(minimum) + (why.empty() ? " values" : " samples (" + why + ")") +
                                ", got " + std::to_string(times.size()));
  for (Eigen::Index j = 0; j < times.size(); ++j) {
    if (!std::isfinite(times(j)))
      throw std::invalid_argument("times: expected finite values, got t[" + std::to_string(j) + "] = " + formatNumber(times(j)));
    if (j > 0 && !(times(j) > times(j - 1)))
      throw std::invalid_argument("times: expected strictly increasing values, got t[" + std::to_string(j) + "] = " +
                                  formatNumber(times(j)) + " <= t[" + std::to_string(j - 1) + "] = " + formatNumber(times(j - 1)));
  }
}

}  // namespace appell::trajectory
