#include "api/energy_request.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>

#include "api/json_fields.hpp"
#include "api/model_source.hpp"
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

void requireFinite(const Eigen::MatrixXd& m, const std::string& what, double t) {
  if (!m.allFinite())
    throw ApiError(422, "non_finite_result", "", what + " is not finite at t = " + json(t).dump() + " s; the motion is too large for double precision");
}

}  // namespace

json energy(const json& request, const model::ModelCatalog& catalog, const EnergyLimits& limits) {
  expectObject(request, "");
  const engine::Model model = resolveModel(request, catalog);
  const std::vector<int> orders = readOrders(request, limits);
  const int maxOrder = orders.back();
  const int derivativeOrder = std::max(maxOrder + 1, kForceOrder + 2);  // K
  const Samples samples = readTrajectory(request, model.nq, derivativeOrder, limits);

  engine::Data data(model, derivativeOrder);
  const int n = model.nq;
  json joints = json::array(), links = json::array();
  for (int u = 0; u < n; ++u) joints.push_back(""), links.push_back("");
  for (int i = 0; i < n; ++i) joints[model.userIndex[i]] = model.jointNames[i], links[model.userIndex[i]] = model.bodyNames[i];

  const int shownDerivatives = std::max(4, maxOrder + 1);
  std::vector<json> motion(shownDerivatives + 1, json::array());
  json energy = json::object(), highest = json::object(), byLink = json::object(), gradient = json::object(),
       force = json::object();
  for (int p : orders) {
    const std::string key = std::to_string(p);
    energy[key] = highest[key] = byLink[key] = gradient[key] = json::array();
  }
  for (int k = 0; k <= kForceOrder; ++k) force[std::to_string(k)] = json::array();

  Eigen::MatrixXd qk(n, derivativeOrder + 1);
  for (std::size_t s = 0; s < samples.time.size(); ++s) {
    const double t = samples.time[s];
    const Eigen::MatrixXd user = samples.at(s);
    for (int i = 0; i < n; ++i) qk.row(i) = user.row(model.userIndex[i]);
    engine::motionDerivatives(model, data, qk);
    engine::accelerationEnergies(model, data, qk, maxOrder);
    engine::generalizedForces(model, data, kForceOrder);
    requireFinite(data.energy.head(maxOrder + 1), "the energy", t);
    requireFinite(data.energyGradient.leftCols(maxOrder + 1), "the energy gradient", t);
    requireFinite(data.generalizedForce.leftCols(kForceOrder + 1), "the generalized force", t);

    for (int k = 0; k <= shownDerivatives; ++k) motion[k].push_back(vectorJson(user.col(k)));
    for (int p : orders) {
      const std::string key = std::to_string(p);
      energy[key].push_back(data.energy(p));
      highest[key].push_back(data.energyHighest(p));
      byLink[key].push_back(vectorJson(engine::toUserOrder(model, data.bodyEnergy.col(p))));
      gradient[key].push_back(vectorJson(engine::toUserOrder(model, data.energyGradient.col(p))));
    }
    for (int k = 0; k <= kForceOrder; ++k)
      force[std::to_string(k)].push_back(vectorJson(engine::toUserOrder(model, data.generalizedForce.col(k))));
  }

  json response = {{"joints", joints},
                   {"joint_types", jointTypes(model)},
                   {"links", links},
                   {"time", samples.time}};
  for (int k = 0; k <= shownDerivatives; ++k) response[derivativeKey(k)] = std::move(motion[k]);
  response["energy"] = std::move(energy);
  response["energy_highest"] = std::move(highest);
  response["energy_by_link"] = std::move(byLink);
  response["energy_gradient"] = std::move(gradient);
  response["generalized_force"] = std::move(force);
  response["units"] = unitsOf(orders);
  return response;
}

}  // namespace appell::api
