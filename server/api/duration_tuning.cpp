#include "api/duration_tuning.hpp"

#include <cmath>
#include <optional>

#include "api/evaluation.hpp"
#include "api/json_fields.hpp"

namespace appell::api {
namespace {

struct Limits {
  bool velocity = false;
  std::vector<std::optional<double>> force, forceRate;  // per user joint
  std::vector<std::pair<int, double>> energy;           // (order, maximum)
};

std::vector<std::optional<double>> readPerJoint(const json& field, const std::string& ptr, int nq) {
  if (!field.is_array() || static_cast<int>(field.size()) != nq)
    invalidValue(ptr, "expected " + std::to_string(nq) + " limits (one per joint, null for none)");
  std::vector<std::optional<double>> out(nq);
  for (int u = 0; u < nq; ++u) {
    if (field[u].is_null()) continue;
    const double x = readNumber(field[u], ptr + "/" + std::to_string(u));
    if (!(x > 0)) invalidValue(ptr + "/" + std::to_string(u), "expected a limit > 0");
    out[u] = x;
  }
  return out;
}

Limits readLimits(const json& field, int nq) {
  const std::string ptr = "/tune_duration";
  expectObject(field, ptr);
  Limits l;
  if (const json* v = member(field, ptr, "velocity")) {
    if (!v->is_boolean()) throw ApiError(400, "invalid_field", ptr + "/velocity", "expected true or false");
    l.velocity = v->get<bool>();
  }
  if (const json* f = member(field, ptr, "generalized_force")) l.force = readPerJoint(*f, ptr + "/generalized_force", nq);
  if (const json* f = member(field, ptr, "generalized_force_rate"))
    l.forceRate = readPerJoint(*f, ptr + "/generalized_force_rate", nq);
  if (const json* e = member(field, ptr, "energy")) {
    expectObject(*e, ptr + "/energy");
    for (const auto& [key, value] : e->items()) {
      const std::string at = ptr + "/energy/" + key;
      if (key.size() != 1 || key[0] < '0' || key[0] > '6') invalidValue(at, "expected an energy order 0..6 as the key");
      const double x = readNumber(value, at);
      if (!(x > 0)) invalidValue(at, "expected a limit > 0");
      l.energy.emplace_back(key[0] - '0', x);
    }
  }
  if (!l.velocity && l.force.empty() && l.forceRate.empty() && l.energy.empty())
    invalidValue(ptr, "name at least one limit (velocity, generalized_force, generalized_force_rate, energy)");
  return l;
}

struct Worst {
  double ratio = 0;  // value / limit; feasible when <= 1
  json binding;
};

// The largest value/limit ratio over the move at one duration.
Worst worstRatio(const json& request, const engine::Model& model, const Limits& limits, int samplesLimit) {
  int maxOrder = 0;
  for (const auto& [p, bound] : limits.energy) maxOrder = std::max(maxOrder, p);
  const SampledTrajectory trajectory = readTrajectory(request, model.nq, derivativeOrderFor(maxOrder), {samplesLimit});
  const Series s = evaluateSeries(model, trajectory, maxOrder);
  Worst worst;
  auto consider = [&](double value, double bound, json binding) {
    if (value / bound > worst.ratio) {
      binding["value"] = value;
      binding["limit"] = bound;
      worst = {value / bound, std::move(binding)};
    }
  };
  std::vector<std::string> names(model.nq);
  std::vector<double> speed(model.nq);
  for (int i = 0; i < model.nq; ++i) names[model.userIndex[i]] = model.jointNames[i], speed[model.userIndex[i]] = model.limits[i].velocity;
  for (int u = 0; u < model.nq; ++u) {
    if (limits.velocity && std::isfinite(speed[u]))
      consider(s.motion[1].col(u).cwiseAbs().maxCoeff(), speed[u], {{"kind", "velocity"}, {"joint", names[u]}});
    if (!limits.force.empty() && limits.force[u])
      consider(s.force[0].col(u).cwiseAbs().maxCoeff(), *limits.force[u], {{"kind", "generalized_force"}, {"joint", names[u]}});
    if (!limits.forceRate.empty() && limits.forceRate[u])
      consider(s.force[1].col(u).cwiseAbs().maxCoeff(), *limits.forceRate[u],
               {{"kind", "generalized_force_rate"}, {"joint", names[u]}});
  }
  for (const auto& [p, bound] : limits.energy) consider(s.energy[p].maxCoeff(), bound, {{"kind", "energy"}, {"order", p}});
  return worst;
}

json withDuration(json request, double duration) {
  request["trajectory"]["duration"] = duration;
  return request;
}

}  // namespace

json tuneDuration(const json& request, const engine::Model& model, int samplesLimit, json& tuning) {
  const json* field = member(request, "", "tune_duration");
  if (field == nullptr) return request;
  const Limits limits = readLimits(*field, model.nq);
  const json& t = required(request, "", "trajectory");
  if (!t.is_object() || t.value("type", "") != "polynomial")
    invalidValue("/tune_duration", "duration tuning needs a \"polynomial\" trajectory");
  double duration = t.contains("duration") ? readNumber(t["duration"], "/trajectory/duration") : 1.0;
  if (!(duration > 0)) duration = 1.0;
  auto ratio = [&](double d) { return worstRatio(withDuration(request, d), model, limits, samplesLimit).ratio; };

  // Bracket the shortest feasible duration (feasibility is taken to be monotone: slower
  // moves need less), then bisect in log-duration to 1e-10 relative.
  double fast = duration, slow = duration;
  if (ratio(duration) <= 1) {
    for (int i = 0; i < 60 && ratio(fast) <= 1; ++i) fast /= 2;
  } else {
    for (int i = 0; i < 60 && ratio(slow) > 1; ++i) slow *= 2;
    if (ratio(slow) > 1)
      invalidValue("/tune_duration", "no duration up to " + json(slow).dump() + " s keeps within the limits (gravity alone may exceed them)");
  }
  if (ratio(fast) <= 1) invalidValue("/tune_duration", "the limits hold for any duration down to " + json(fast).dump() + " s");
  while (slow / fast > 1 + 1e-10) {
    const double mid = std::sqrt(fast * slow);
    (ratio(mid) <= 1 ? slow : fast) = mid;
  }
  const Worst at = worstRatio(withDuration(request, slow), model, limits, samplesLimit);
  tuning = {{"duration", slow}, {"binding", at.binding}};
  json tuned = withDuration(request, slow);
  tuned.erase("tune_duration");
  return tuned;
}

}  // namespace appell::api
