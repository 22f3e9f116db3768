#include "api/evaluation.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "api/errors.hpp"
#include "engine/acceleration_energy.hpp"
#include "engine/generalized_forces.hpp"

namespace appell::api {
namespace {

void requireFinite(const Eigen::MatrixXd& m, const std::string& what, double t) {
  if (!m.allFinite())
    throw ApiError(422, "non_finite_result", "",
                   what + " is not finite at t = " + nlohmann::json(t).dump() + " s; the motion is too large for double precision");
}

}  // namespace

int derivativeOrderFor(int maxOrder) { return std::max(maxOrder + 1, kForceOrder + 2); }

Series evaluateSeries(const engine::Model& model, const SampledTrajectory& trajectory, int maxOrder) {
  const int n = model.nq;
  const int count = static_cast<int>(trajectory.time.size());
  const int order = derivativeOrderFor(maxOrder);  // K
  Series s;
  s.motion.assign(order + 1, Eigen::MatrixXd(count, n));
  s.energy.assign(maxOrder + 1, Eigen::VectorXd(count));
  s.highest = s.energy;
  s.byLink.assign(maxOrder + 1, Eigen::MatrixXd(count, n));
  s.gradient = s.byLink;
  s.force.assign(kForceOrder + 1, Eigen::MatrixXd(count, n));

  engine::Data data(model, order);
  Eigen::MatrixXd qk(n, order + 1);
  for (int j = 0; j < count; ++j) {
    const double t = trajectory.time[j];
    const Eigen::MatrixXd user = trajectory.at(t);
    for (int i = 0; i < n; ++i) qk.row(i) = user.row(model.userIndex[i]);
    engine::motionDerivatives(model, data, qk);
    engine::accelerationEnergies(model, data, qk, maxOrder);
    engine::generalizedForces(model, data, kForceOrder);
    requireFinite(data.energy.head(maxOrder + 1), "the energy", t);
    requireFinite(data.energyGradient.leftCols(maxOrder + 1), "the energy gradient", t);
    requireFinite(data.generalizedForce.leftCols(kForceOrder + 1), "the generalized force", t);
    for (int k = 0; k <= order; ++k) s.motion[k].row(j) = user.col(k).transpose();
    for (int p = 0; p <= maxOrder; ++p) {
      s.energy[p](j) = data.energy(p);
      s.highest[p](j) = data.energyHighest(p);
      s.byLink[p].row(j) = engine::toUserOrder(model, data.bodyEnergy.col(p)).transpose();
      s.gradient[p].row(j) = engine::toUserOrder(model, data.energyGradient.col(p)).transpose();
    }
    for (int k = 0; k <= kForceOrder; ++k)
      s.force[k].row(j) = engine::toUserOrder(model, data.generalizedForce.col(k)).transpose();
  }
  return s;
}

}  // namespace appell::api
