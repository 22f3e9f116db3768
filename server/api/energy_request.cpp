#include "api/energy_request.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>

#include "api/json_fields.hpp"
#include "api/model_source.hpp"
#include "api/presets.hpp"
#include "engine/acceleration_energy.hpp"
#include "engine/generalized_forces.hpp"
#include "trajectory/polynomial.hpp"

namespace appell::api {
namespace {

constexpr int kForceOrder = 2;  // Q, dQ/dt, d²Q/dt²
// JSON keys of q^(k); orders above 4 are q5, q6, …
std::string derivativeKey(int k) {
  static const char* const kKeys[] = {"q", "qd", "qdd", "qddd", "qdddd"};
  return k < 5 ? kKeys[k] : "q" + std::to_string(k);
}

// Samples of the joint motion in the user's joint order: at(s) is n × (K+1), column k = q^(k).
struct Samples {
  std::vector<double> time;
  std::function<Eigen::MatrixXd(std::size_t)> at;
};

Samples readState(const json& t, const std::string& ptr, int nq, int order) {
  Eigen::MatrixXd qk = Eigen::MatrixXd::Zero(nq, order + 1);
  qk.col(0) = readVector(required(t, ptr, "q"), ptr + "/q", nq);
  for (int k = 1; k <= order; ++k)
    if (const json* v = member(t, ptr, derivativeKey(k))) qk.col(k) = readVector(*v, ptr + "/" + derivativeKey(k), nq);
  return {{0.0}, [qk](std::size_t) { return qk; }};
}

Samples readPolynomial(const json& t, const std::string& ptr, int nq, int order, const EnergyLimits& limits) {
  const int degree = readInteger(required(t, ptr, "degree"), ptr + "/degree");
  if (degree != 5 && degree != 7 && degree != 9) invalidValue(ptr + "/degree", "expected 5, 7 or 9, got " + std::to_string(degree));
  const double duration = readNumber(required(t, ptr, "duration"), ptr + "/duration");
  if (!(duration > 0)) invalidValue(ptr + "/duration", "expected a number > 0 (s), got " + json(duration).dump());
  const Eigen::VectorXd start = readVector(required(t, ptr, "start"), ptr + "/start", nq);
  const Eigen::VectorXd goal = readVector(required(t, ptr, "goal"), ptr + "/goal", nq);
  int samples = 101;
  if (const json* s = member(t, ptr, "samples")) samples = readInteger(*s, ptr + "/samples");
  if (samples < 2 || samples > limits.maxSamples)
    invalidValue(ptr + "/samples", "expected 2.." + std::to_string(limits.maxSamples) + ", got " + std::to_string(samples));

  auto move = std::make_shared<trajectory::PolynomialMove>(trajectory::PolynomialMove::restToRest(degree, duration, start, goal));
  std::vector<double> time(samples);
  for (int s = 0; s < samples; ++s) time[s] = duration * s / (samples - 1);
  return {time, [move, time, order](std::size_t s) { return move->derivatives(time[s], order); }};
}

Samples readTrajectory(const json& request, int nq, int order, const EnergyLimits& limits) {
  const std::string ptr = "/trajectory";
  const json& t = expectObject(required(request, "", "trajectory"), ptr);
  const std::string& type = readString(required(t, ptr, "type"), ptr + "/type");
  if (type == "state") return readState(t, ptr, nq, order);
  if (type == "polynomial") return readPolynomial(t, ptr, nq, order, limits);
  invalidValue(ptr + "/type", "expected \"state\" or \"polynomial\", got \"" + type + "\"");
}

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

void requireFinite(const Eigen::MatrixXd& m, const std::string& what, double t) {
  if (!m.allFinite())
    throw ApiError(422, "non_finite_result", "", what + " is not finite at t = " + json(t).dump() + " s; the motion is too large for double precision");
}

}  // namespace

json energy(const json& rawRequest, const model::ModelCatalog& catalog, const EnergyLimits& limits) {
  const json request = expandPreset(expectObject(rawRequest, ""));
  const engine::Model model = resolveModel(request, catalog);
  const std::vector<int> orders = readOrders(request, limits);
  const int maxOrder = orders.back();
  const int derivativeOrder = std::max(maxOrder + 1, kForceOrder + 2);  // K
  const Samples samples = readTrajectory(request, model.nq, derivativeOrder, limits);
  const int n = model.nq;
  const int count = static_cast<int>(samples.time.size());
  const int shownDerivatives = std::max(4, maxOrder + 1);

  // Every series in the user's joint order: [order](sample, joint) or [order](sample).
  std::vector<Eigen::MatrixXd> motion(shownDerivatives + 1, Eigen::MatrixXd(count, n));
  std::vector<Eigen::VectorXd> energy(maxOrder + 1, Eigen::VectorXd(count)), highest = energy;
  std::vector<Eigen::MatrixXd> byLink(maxOrder + 1, Eigen::MatrixXd(count, n)), gradient = byLink;
  std::vector<Eigen::MatrixXd> force(kForceOrder + 1, Eigen::MatrixXd(count, n));

  engine::Data data(model, derivativeOrder);
  Eigen::MatrixXd qk(n, derivativeOrder + 1);
  for (int s = 0; s < count; ++s) {
    const double t = samples.time[s];
    const Eigen::MatrixXd user = samples.at(s);
    for (int i = 0; i < n; ++i) qk.row(i) = user.row(model.userIndex[i]);
    engine::motionDerivatives(model, data, qk);
    engine::accelerationEnergies(model, data, qk, maxOrder);
    engine::generalizedForces(model, data, kForceOrder);
    requireFinite(data.energy.head(maxOrder + 1), "the energy", t);
    requireFinite(data.energyGradient.leftCols(maxOrder + 1), "the energy gradient", t);
    requireFinite(data.generalizedForce.leftCols(kForceOrder + 1), "the generalized force", t);

    for (int k = 0; k <= shownDerivatives; ++k) motion[k].row(s) = user.col(k).transpose();
    for (int p : orders) {
      energy[p](s) = data.energy(p);
      highest[p](s) = data.energyHighest(p);
      byLink[p].row(s) = engine::toUserOrder(model, data.bodyEnergy.col(p)).transpose();
      gradient[p].row(s) = engine::toUserOrder(model, data.energyGradient.col(p)).transpose();
    }
    for (int k = 0; k <= kForceOrder; ++k)
      force[k].row(s) = engine::toUserOrder(model, data.generalizedForce.col(k)).transpose();
  }

  json response = {{"joints", jointNamesInUserOrder(model, model.jointNames)},
                   {"joint_types", jointTypes(model)},
                   {"links", jointNamesInUserOrder(model, model.bodyNames)},
                   {"time", samples.time}};
  for (int k = 0; k <= shownDerivatives; ++k) response[derivativeKey(k)] = rowsJson(motion[k]);
  json energyJson = json::object(), highestJson = json::object(), byLinkJson = json::object(), gradientJson = json::object();
  for (int p : orders) {
    const std::string key = std::to_string(p);
    energyJson[key] = vectorJson(energy[p]);
    highestJson[key] = vectorJson(highest[p]);
    byLinkJson[key] = rowsJson(byLink[p]);
    gradientJson[key] = rowsJson(gradient[p]);
  }
  json forceJson = json::object();
  for (int k = 0; k <= kForceOrder; ++k) forceJson[std::to_string(k)] = rowsJson(force[k]);
  response["energy"] = std::move(energyJson);
  response["energy_highest"] = std::move(highestJson);
  response["energy_by_link"] = std::move(byLinkJson);
  response["energy_gradient"] = std::move(gradientJson);
  response["generalized_force"] = std::move(forceJson);
  response["summary"] = summaryOf(model, samples.time, orders, energy, force);
  response["warnings"] = limitWarnings(model, samples.time, motion[0], motion[1]);
  response["units"] = unitsOf(orders);
  return response;
}

}  // namespace appell::api
