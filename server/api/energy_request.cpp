#include "api/energy_request.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "api/json_fields.hpp"
#include "api/model_source.hpp"
#include "api/presets.hpp"
#include "api/duration_tuning.hpp"
#include "api/evaluation.hpp"
#include "api/sensor.hpp"
#include "api/trajectory_request.hpp"

namespace appell::api {
namespace {

std::vector<int> readOrders(const json& request, const EnergyLimits& limits) {
  const json* field = member(request, "", "orders");
  if (field == nullptr) return {0, 1, 2, 3};
  if (!field->is_array() || field->empty()) throw ApiError(400, "invalid_field", "/orders", "expected a non-empty array of integers");
  std::set<int> orders;
  for (std::size_t i = 0; i < field->size(); ++i) {
    const std::string ptr = "/orders/" + std::to_string(i);
    const int p = readInteger((*field)[i], ptr);
    if (p < 0 || p > limits.maxOrder) invalidValue(ptr, "expected an energy order 0.." + std::to_string(limits.maxOrder) + ", got " + std::to_string(p));
    orders.insert(p);
  }
  return {orders.begin(), orders.end()};
}

json jointTypes(const engine::Model& model) {
  json types = json::array();
  for (int u = 0; u < model.nq; ++u) types.push_back(nullptr);
  for (int i = 0; i < model.nq; ++i)
    types[model.userIndex[i]] = model.jointType[i] == engine::JointType::kRevolute ? "revolute" : "prismatic";
  return types;
}

// Per-order unit strings. ∂E^(p)/∂q^(p+1) has the unit of a generalized force times s^(1−p).
json unitsOf(const std::vector<int>& orders) {
  json energy = json::object(), gradient = json::object();
  for (int p : orders) {
    const std::string key = std::to_string(p);
    energy[key] = p == 0 ? "J" : "J/s^" + std::to_string(2 * p);
    gradient[key] = p == 0   ? "N·m·s or N·s"
                    : p == 1 ? "N·m or N"
                             : "N·m/s^" + std::to_string(p - 1) + " or N/s^" + std::to_string(p - 1);
  }
  return {{"time", "s"},
          {"q", "rad (revolute) or m (prismatic); qd, qdd, … per s, s^2, …"},
          {"energy", energy},
          {"energy_highest", energy},
          {"energy_by_link", energy},
          {"energy_gradient", gradient},
          {"generalized_force", {{"0", "N·m or N"}, {"1", "N·m/s or N/s"}, {"2", "N·m/s^2 or N/s^2"}}}};
}

json vectorJson(const Eigen::VectorXd& v) { return json(std::vector<double>(v.data(), v.data() + v.size())); }

// One array per row (sample) of a samples × joints matrix.
json rowsJson(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(vectorJson(m.row(r).transpose()));
  return rows;
}

json jointNamesInUserOrder(const engine::Model& model, const std::vector<std::string>& names) {
  std::vector<std::string> user(model.nq);
  for (int i = 0; i < model.nq; ++i) user[model.userIndex[i]] = names[i];
  return user;
}

// Trapezoid rule over the samples (0 for a single instant).
double timeIntegral(const std::vector<double>& time, const Eigen::VectorXd& value) {
  double sum = 0;
  for (std::size_t s = 1; s < time.size(); ++s) sum += 0.5 * (time[s] - time[s - 1]) * (value(s) + value(s - 1));
  return sum;
}

// Peaks and integrals of the energies; the peak |d^kQ/dt^k| of each joint.
json summaryOf(const engine::Model& model, const std::vector<double>& time, const std::vector<int>& orders,
               const std::vector<Eigen::VectorXd>& energy, const std::vector<Eigen::MatrixXd>& force) {
  json energies = json::object();
  for (int p : orders) {
    Eigen::Index at;
    const double peak = energy[p].maxCoeff(&at);
    energies[std::to_string(p)] = {{"peak", peak}, {"peak_time", time[at]}, {"integral", timeIntegral(time, energy[p])}};
  }
  const json names = jointNamesInUserOrder(model, model.jointNames);
  json forces = json::object();
  for (std::size_t k = 0; k < force.size(); ++k) {
    json perJoint = json::array();
    for (int u = 0; u < model.nq; ++u) {
      Eigen::Index at;
      const double peak = force[k].col(u).cwiseAbs().maxCoeff(&at);
      perJoint.push_back({{"joint", names[u]}, {"peak", peak}, {"peak_time", time[at]}});
    }
    forces[std::to_string(k)] = std::move(perJoint);
  }
  return {{"energy", energies}, {"generalized_force", forces}};
}

// The worst excess of each joint over its position and velocity limits (warnings, not errors).
json limitWarnings(const engine::Model& model, const std::vector<double>& time, const Eigen::MatrixXd& q,
                   const Eigen::MatrixXd& qd) {
  json warnings = json::array();
  for (int i = 0; i < model.nq; ++i) {
    const int u = model.userIndex[i];
    const engine::JointLimits& limit = model.limits[i];
    struct Check {
      const char* kind;
      Eigen::VectorXd excess;  // > 0 where the limit is exceeded
      Eigen::VectorXd value;
    };
    const Eigen::VectorXd position = q.col(u), speed = qd.col(u).cwiseAbs();
    const Check checks[] = {
        {"position_limit", (position.array() - limit.upper).max(limit.lower - position.array()).matrix(), position},
        {"velocity_limit", (speed.array() - limit.velocity).matrix(), speed}};
    for (const Check& c : checks) {
      Eigen::Index at;
      if (c.excess.maxCoeff(&at) <= 0) continue;
      const double bound = std::string(c.kind) == "velocity_limit" ? limit.velocity
                           : c.value(at) > limit.upper             ? limit.upper
                                                                   : limit.lower;
      warnings.push_back({{"kind", c.kind},
                          {"joint", model.jointNames[i]},
                          {"time", time[at]},
                          {"value", c.value(at)},
                          {"limit", bound},
                          {"message", model.jointNames[i] + ": " + (std::string(c.kind) == "velocity_limit" ? "speed " : "position ") +
                                          json(c.value(at)).dump() + " exceeds its limit " + json(bound).dump() + " at t = " +
                                          json(time[at]).dump() + " s"}});
    }
  }
  return warnings;
}

}  // namespace

json energy(const json& rawRequest, const model::ModelCatalog& catalog, const EnergyLimits& limits, UrdfCache* urdfCache) {
  json request = expandPreset(expectObject(rawRequest, ""));
  const engine::Model model = resolveModel(request, catalog, urdfCache);
  const std::vector<int> orders = readOrders(request, limits);
  const int maxOrder = orders.back();
  json tuning;
  request = tuneDuration(request, model, limits.maxSamples, tuning);
  const SampledTrajectory trajectory = readTrajectory(request, model.nq, derivativeOrderFor(maxOrder), {limits.maxSamples});
  const Series s = evaluateSeries(model, trajectory, maxOrder);

  json response = {{"joints", jointNamesInUserOrder(model, model.jointNames)},
                   {"joint_types", jointTypes(model)},
                   {"links", jointNamesInUserOrder(model, model.bodyNames)},
                   {"time", trajectory.time}};
  const int shownDerivatives = std::max(4, maxOrder + 1);
  for (int k = 0; k <= shownDerivatives; ++k) response[derivativeKey(k)] = rowsJson(s.motion[k]);
  json energy = json::object(), highest = json::object(), byLink = json::object(), gradient = json::object();
  for (int p : orders) {
    const std::string key = std::to_string(p);
    energy[key] = vectorJson(s.energy[p]);
    highest[key] = vectorJson(s.highest[p]);
    byLink[key] = rowsJson(s.byLink[p]);
    gradient[key] = rowsJson(s.gradient[p]);
  }
  json force = json::object();
  for (int k = 0; k <= kForceOrder; ++k) force[std::to_string(k)] = rowsJson(s.force[k]);
  response["energy"] = std::move(energy);
  response["energy_highest"] = std::move(highest);
  response["energy_by_link"] = std::move(byLink);
  response["energy_gradient"] = std::move(gradient);
  response["generalized_force"] = std::move(force);
  response["summary"] = summaryOf(model, trajectory.time, orders, s.energy, s.force);
  response["warnings"] = limitWarnings(model, trajectory.time, s.motion[0], s.motion[1]);
  if (!trajectory.fit.is_null()) response["fit"] = trajectory.fit;
  if (const json sensor = sensorResponse(request, model, trajectory); !sensor.is_null()) response["sensor"] = sensor;
  if (!tuning.is_null()) response["tuning"] = tuning;
  response["units"] = unitsOf(orders);
  return response;
}

}  // namespace appell::api
