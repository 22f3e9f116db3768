// A joint-space motion with its time derivatives: what every trajectory type gives the
// evaluator. Sampling writes into a caller's buffer, so a series allocates nothing per sample.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace appell::trajectory {

class Trajectory {
 public:
  virtual ~Trajectory() = default;

  virtual int dof() const = 0;
  virtual double startTime() const = 0;  // s
  virtual double endTime() const = 0;    // s

  // Column k of `out` (dof × (maxOrder + 1), sized by the caller) = q^(k)(t), k = 0..maxOrder.
  // Each type documents which t it takes; a t outside throws std::out_of_range.
  virtual void derivativesInto(double t, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const = 0;

  // The same into a new matrix. Throws std::invalid_argument for maxOrder < 0.
  Eigen::MatrixXd derivatives(double t, int maxOrder) const {
    if (maxOrder < 0) throw std::invalid_argument("maxOrder: expected a value >= 0, got " + std::to_string(maxOrder));
    Eigen::MatrixXd out(dof(), maxOrder + 1);
    derivativesInto(t, maxOrder, out);
    return out;
  }
};

// One instant, t = 0: the given derivatives, zero above them.
class InstantState final : public Trajectory {
 public:
  // derivatives: dof × (k + 1), column j = q^(j).
  explicit InstantState(Eigen::MatrixXd derivatives) : derivatives_(std::move(derivatives)) {}
  int dof() const override { return static_cast<int>(derivatives_.rows()); }
  double startTime() const override { return 0; }
  double endTime() const override { return 0; }
  void derivativesInto(double, int maxOrder, Eigen::Ref<Eigen::MatrixXd> out) const override {
    const int given = std::min<int>(maxOrder + 1, static_cast<int>(derivatives_.cols()));
    out.leftCols(given) = derivatives_.leftCols(given);
    out.rightCols(maxOrder + 1 - given).setZero();
  }

 private:
  Eigen::MatrixXd derivatives_;
};

}  // namespace appell::trajectory
