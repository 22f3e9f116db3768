#include "api/motion_design.hpp"

#include <cmath>
#include <stdexcept>

#include "api/duration_tuning.hpp"
#include "api/json_fields.hpp"
#include "trajectory/validation.hpp"

namespace appell::api {
namespace {

using trajectory::MotionObjective;

struct ObjectiveName {
  const char* name;
  MotionObjective objective;
  const char* units;  // of J = ∫ f dt
};

const ObjectiveName kObjectives[] = {
    {"energy_1", {MotionObjective::Kind::kEnergy, 1}, "J/s"},
    {"energy_2", {MotionObjective::Kind::kEnergy, 2}, "J/s³"},
    {"energy_3", {MotionObjective::Kind::kEnergy, 3}, "J/s⁵"},
    {"torque_change", {MotionObjective::Kind::kTorqueChange, 0}, "N²·m²/s (N²/s for prismatic joints)"},
    {"torque", {MotionObjective::Kind::kTorque, 0}, "N²·m²·s (N²·s for prismatic joints)"},
};

const ObjectiveName& objectiveNamed(const std::string& name, const std::string& ptr) {
  for (const ObjectiveName& o : kObjectives)
    if (name == o.name) return o;
  invalidValue(ptr, "expected \"energy_1\", \"energy_2\", \"energy_3\", \"torque_change\" or \"torque\", got \"" + name + "\"");
}

json limitJson(const trajectory::LimitValue& l) {
  return {{"kind", l.kind}, {"joint", l.joint}, {"time", l.time}, {"value", l.value}, {"limit", l.limit}};
}

}  // namespace

OptimizeRequest readOptimize(const json& field, const std::string& ptr, int dof, int defaultHold, int maxHold,
                             trajectory::PiecewiseShape shape, std::vector<double> viaTimes) {
  expectKeys(expectObject(field, ptr), ptr, {"objective", "knots", "hold", "limits", "max_iterations", "tolerance"});
  OptimizeRequest r;
  r.objective = "energy_2";
  if (const json* o = member(field, ptr, "objective")) r.objective = readString(*o, ptr + "/objective");
  r.spec.objective = objectiveNamed(r.objective, ptr + "/objective").objective;
  if (const json* k = member(field, ptr, "knots")) {
    r.spec.knots = readInteger(*k, ptr + "/knots");
    if (r.spec.knots < 0 || r.spec.knots > 32)
      invalidValue(ptr + "/knots", "expected 0..32 inside knots of the correction, got " + std::to_string(r.spec.knots));
  }
  r.spec.hold = defaultHold;
  if (const json* h = member(field, ptr, "hold")) {
    r.spec.hold = readInteger(*h, ptr + "/hold");
    if (r.spec.hold < 1 || r.spec.hold > maxHold)
      invalidValue(ptr + "/hold", "expected 1.." + std::to_string(maxHold) + " (this trajectory fixes derivatives up to order " +
                                      std::to_string(maxHold) + " at its ends), got " + std::to_string(r.spec.hold));
  }
  if (const json* l = member(field, ptr, "limits")) {
    const std::string at = ptr + "/limits";
    expectKeys(expectObject(*l, at), at, {"position", "velocity", "generalized_force", "generalized_force_rate"});
    r.spec.limits = readMotionLimits(*l, at, dof);
    if (const json* p = member(*l, at, "position")) {  // the joints' ranges: what tuning a duration cannot change
      if (!p->is_boolean()) throw ApiError(400, "invalid_field", at + "/position", "expected true or false");
      r.spec.limits.position = p->get<bool>();
    }
  }
  if (const json* m = member(field, ptr, "max_iterations")) {
    r.spec.maxEvaluations = readInteger(*m, ptr + "/max_iterations");
    if (r.spec.maxEvaluations < 0 || r.spec.maxEvaluations > 10'000)
      invalidValue(ptr + "/max_iterations", "expected 0..10000 (0: the objective of the given move), got " +
                                                std::to_string(r.spec.maxEvaluations));
  }
  if (const json* t = member(field, ptr, "tolerance")) {
    r.spec.tolerance = readNumber(*t, ptr + "/tolerance");
    if (!(r.spec.tolerance >= 1e-15 && r.spec.tolerance <= 0.01))
      invalidValue(ptr + "/tolerance", "expected 1e-15..0.01 (the relative change of the objective at which to stop), got " +
                                           json(r.spec.tolerance).dump());
  }
  r.spec.viaTimes = std::move(viaTimes);
  r.shape = std::move(shape);
  return r;
}

json bsplineDocument(const trajectory::BSpline& spline, const Sampling& sampling) {
  json points = json::array();
  const Eigen::MatrixXd& p = spline.controlPoints();
  for (Eigen::Index i = 0; i < p.cols(); ++i) points.push_back(std::vector<double>(p.col(i).data(), p.col(i).data() + p.rows()));
  json out = {{"type", "bspline"}, {"degree", spline.degree()}, {"knots", spline.knots()}, {"control_points", std::move(points)}};
  if (sampling.at.empty()) out["samples"] = sampling.count;
  else out["at"] = sampling.at;
  return out;
}

SampledTrajectory optimizedTrajectory(const SampledTrajectory& trajectory, const engine::Model& model, json& optimization,
                                      const std::function<bool()>& clientGone) {
  const OptimizeRequest& request = trajectory.optimize.value();
  const std::string ptr = "/trajectory/optimize";
  if (engine::movesNothing(model))
    invalidValue(ptr + "/objective", "the robot has no mass (its description has no <inertial>): every move's " +
                                         request.objective + " is 0, and there is nothing to minimise; use a description "
                                         "with its dynamics, or give a payload");
  trajectory::OptimizedMotion result;
  try {
    result = trajectory::optimizeMotion(model, *trajectory.motion, request.shape, request.spec, clientGone);
  } catch (const trajectory::OptimizationStopped&) {
    throw ApiError(499, "client_gone", "", "the client closed its connection before the response was ready");
  } catch (const std::invalid_argument& e) {
    // "knots: …", "hold: …", "limits: …", "objective: …": the field, then the message.
    const std::string message = e.what();
    const std::size_t colon = message.find(": ");
    const std::string key = colon == std::string::npos ? "" : message.substr(0, colon), rest = message.substr(colon + 2);
    if (key == "budget") throw ApiError(413, "design_too_large", ptr, rest);
    if (key == "move") invalidValue("/trajectory", rest);
    const bool known = key == "knots" || key == "hold" || key == "limits";
    invalidValue(known ? ptr + "/" + key : ptr, known ? rest : message);
  }
  const trajectory::OptimizationReport& r = result.report;
  optimization = {{"objective", request.objective},
                  {"objective_units", objectiveNamed(request.objective, ptr + "/objective").units},
                  {"objective_start", r.objectiveStart},
                  {"objective_end", r.objectiveEnd},
                  {"reduction_percent", r.objectiveStart > 0 ? 100 * (r.objectiveStart - r.objectiveEnd) / r.objectiveStart : 0.0},
                  {"iterations", r.iterations},
                  {"evaluations", r.evaluations},
                  {"variables", r.variables},
                  {"seconds", r.seconds},
                  {"status", r.status},
                  {"active_limits", json::array()},
                  {"trajectory", bsplineDocument(*result.motion, trajectory.sampling)}};
  for (const trajectory::LimitValue& l : r.activeLimits) optimization["active_limits"].push_back(limitJson(l));
  if (r.worstViolation) {
    optimization["worst_violation"] = limitJson(*r.worstViolation);
    if (!r.limitsMetOnce && request.spec.maxEvaluations != 0) {
      const trajectory::LimitValue& w = *r.worstViolation;
      const int digits = trajectory::digitsApart(std::abs(w.value), std::abs(w.limit), 6);
      const std::string budget = r.status == "iteration_limit"
                                     ? request.spec.maxEvaluations < 0
                                           ? " (stopped at the default budget of " + std::to_string(r.budget) +
                                                 " evaluations: a larger max_iterations, up to 10000, may find one)"
                                           : " (stopped at max_iterations: more may find one)"
                                 : r.status == "time_limit"    ? " (stopped at the time limit)"
                                                               : "";
      ApiError error(422, "infeasible_limits", ptr + "/limits",
                     "no move tried meets the limits" + budget + ": the " + w.kind + " of joint " + w.joint + " reaches " +
                         trajectory::formatNumber(w.value, digits) + " at t = " + trajectory::formatNumber(w.time, 6) +
                         " s against a limit of " + trajectory::formatNumber(w.limit, digits));
      json details = optimization;
      details.erase("trajectory");
      error.details = {{"optimization", std::move(details)}};
      throw error;
    }
  }
  SampledTrajectory out{"bspline", result.motion, trajectory.time, trajectory.sampling, std::nullopt, nullptr, nullptr, std::nullopt, nullptr, nullptr};
  return out;
}

}  // namespace appell::api
