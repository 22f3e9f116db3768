#include "api/duration_tuning.hpp"

#include <cmath>
#include <optional>

#include "api/evaluation.hpp"
#include "api/json_fields.hpp"
#include "engine/evaluator.hpp"
#include "trajectory/validation.hpp"

namespace appell::api {
namespace {

std::vector<std::optional<double>> readPerJoint(const json& field, const std::string& ptr, int dof) {
  if (!field.is_array() || static_cast<int>(field.size()) != dof)
    invalidValue(ptr, "expected " + std::to_string(dof) + " limits (one per joint, null for none)");
  std::vector<std::optional<double>> out(dof);
  for (int u = 0; u < dof; ++u) {
    if (field[u].is_null()) continue;
    const double x = readNumber(field[u], ptr + "/" + std::to_string(u));
    if (!(x > 0)) invalidValue(ptr + "/" + std::to_string(u), "expected a limit > 0");
    out[u] = x;
  }
  return out;
}

}  // namespace

trajectory::MotionLimits readMotionLimits(const json& field, const std::string& ptr, int dof) {
  trajectory::MotionLimits l;
  if (const json* v = member(field, ptr, "velocity")) {
    if (!v->is_boolean()) throw ApiError(400, "invalid_field", ptr + "/velocity", "expected true or false");
    l.velocity = v->get<bool>();
  }
  if (const json* f = member(field, ptr, "generalized_force")) l.force = readPerJoint(*f, ptr + "/generalized_force", dof);
  if (const json* f = member(field, ptr, "generalized_force_rate"))
    l.forceRate = readPerJoint(*f, ptr + "/generalized_force_rate", dof);
  return l;
}

DurationLimits readDurationLimits(const json& field, int dof) {
  const std::string ptr = "/tune_duration";
  expectKeys(field, ptr, {"velocity", "generalized_force", "generalized_force_rate", "energy"});
  DurationLimits l;
  l.motion = readMotionLimits(field, ptr, dof);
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
  if (!l.motion.any() && l.energy.empty())
    invalidValue(ptr, "name at least one limit (velocity, generalized_force, generalized_force_rate, energy)");
  return l;
}

namespace {

struct Worst {
  double ratio = 0;  // value / limit; feasible when <= 1
  json binding;
};

// The largest value/limit ratio over the move at one duration.
Worst worstRatio(const SampledTrajectory& trajectory, const engine::Model& model, const DurationLimits& limits,
                 engine::Evaluator& evaluator, int maxOrder) {
  const Series s = evaluateSeries(model, trajectory, evaluator, maxOrder);
  Worst worst;
  auto consider = [&](double value, double bound, json binding) {
    if (value / bound > worst.ratio) {
      binding["value"] = value;
      binding["limit"] = bound;
      worst = {value / bound, std::move(binding)};
    }
  };
  std::vector<std::string> names(model.dof);
  std::vector<engine::JointLimits> jointLimits(model.dof);
  engine::toCoordinateOrder(model, model.jointNames, names);
  engine::toCoordinateOrder(model, model.limits, jointLimits);
  for (int u = 0; u < model.dof; ++u) {
    const double speed = jointLimits[u].velocity;
    if (limits.motion.velocity && std::isfinite(speed))
      consider(s.motion[1].col(u).cwiseAbs().maxCoeff(), speed, {{"kind", "velocity"}, {"joint", names[u]}});
    if (!limits.motion.force.empty() && limits.motion.force[u])
      consider(s.force[0].col(u).cwiseAbs().maxCoeff(), *limits.motion.force[u], {{"kind", "generalized_force"}, {"joint", names[u]}});
    if (!limits.motion.forceRate.empty() && limits.motion.forceRate[u])
      consider(s.force[1].col(u).cwiseAbs().maxCoeff(), *limits.motion.forceRate[u],
               {{"kind", "generalized_force_rate"}, {"joint", names[u]}});
  }
  if (limits.motion.velocity)  // a mimic joint moves |m| times as fast as its leader
    for (const engine::MimicJoint& m : engine::mimicJoints(model))
      if (std::isfinite(m.limits.velocity))
        consider(std::abs(m.multiplier) * s.motion[1].col(m.coordinate).cwiseAbs().maxCoeff(), m.limits.velocity,
                 {{"kind", "velocity"}, {"joint", m.joint}});
  for (const auto& [p, bound] : limits.energy) consider(s.energy[p].maxCoeff(), bound, {{"kind", "energy"}, {"order", p}});
  return worst;
}

}  // namespace

SampledTrajectory tuneDuration(const SampledTrajectory& trajectory, const DurationLimits& limits, const engine::Model& model,
                               json& tuning) {
  if (!trajectory.polynomial) invalidValue("/tune_duration", "duration tuning needs a \"polynomial\" trajectory");
  if (!trajectory.sampling.at.empty())
    invalidValue("/tune_duration", "duration tuning samples the move evenly: give \"samples\", not \"at\"");
  // Speed limits alone, and the robot has none: no duration is the shortest.
  if (limits.motion.velocity && limits.motion.force.empty() && limits.motion.forceRate.empty() && limits.energy.empty()) {
    bool any = false;
    for (const engine::JointLimits& l : model.limits) any = any || std::isfinite(l.velocity);
    if (!any)
      invalidValue("/tune_duration/velocity", "no joint of the robot has a speed limit (a <limit> velocity of 0 is read as none)");
  }
  int maxOrder = 0;
  for (const auto& [p, bound] : limits.energy) maxOrder = std::max(maxOrder, p);
  engine::Evaluator evaluator(model, maxOrder, kForceOrder);  // one for every trial duration
  const auto worstAt = [&](double d) { return worstRatio(withDuration(trajectory, d), model, limits, evaluator, maxOrder); };
  const auto ratio = [&](double d) { return worstAt(d).ratio; };

  // Bracket the shortest feasible duration (feasibility is taken to be monotone: slower
  // moves need less), then bisect in log-duration to 1e-10 relative.
  const double duration = trajectory.motion->endTime();
  double fast = duration, slow = duration;
  if (ratio(duration) <= 1) {
    for (int i = 0; i < 60 && ratio(fast) <= 1; ++i) fast /= 2;
  } else {
    for (int i = 0; i < 60 && ratio(slow) > 1; ++i) slow *= 2;
    if (const auto still = worstAt(slow); still.ratio > 1) {
      const json& b = still.binding;
      const std::string what = b.contains("joint") ? b["joint"].get<std::string>() + "'s " + b["kind"].get<std::string>()
                                                   : "E^(" + std::to_string(b["order"].get<int>()) + ")";
      invalidValue("/tune_duration", "no duration keeps within the limits: at " + trajectory::formatNumber(slow, 3) + " s " + what + " is still " +
                                         trajectory::formatNumber(still.ratio, 4) + " × its limit, which no duration changes (the move's given "
                                         "end derivatives, or gravity alone, beyond it)");
    }
  }
  if (ratio(fast) <= 1) invalidValue("/tune_duration", "the limits hold for any duration down to " + json(fast).dump() + " s");
  while (slow / fast > 1 + 1e-10) {
    const double mid = std::sqrt(fast * slow);
    (ratio(mid) <= 1 ? slow : fast) = mid;
  }
  tuning = {{"duration", slow}, {"binding", worstAt(slow).binding}};
  return withDuration(trajectory, slow);
}

}  // namespace appell::api
