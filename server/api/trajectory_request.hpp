// The `trajectory` of a v1 request — state, polynomial, waypoints, bspline, samples, joint_trajectory
// or simulation — read
// once into a typed motion (trajectory::Trajectory) with its evaluation times.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/model.hpp"
#include "trajectory/optimization.hpp"
#include "trajectory/trajectory.hpp"

namespace appell::api {

struct TrajectoryLimits {
  int maxSamples = 100'000;     // evaluation times, and measured samples
  int maxWaypoints = 10'000;
};

// Where a trajectory is evaluated: the explicit times `at`, or `count` evenly spaced times
// over the whole trajectory (its ends included).
struct Sampling {
  std::vector<double> at;  // s; empty: evenly spaced
  int count = 101;
};

// What a polynomial move is made of besides its duration: what duration tuning varies.
struct PolynomialSpec {
  int degree = 5;
  Eigen::MatrixXd start, goal;  // user joint order, n × (degree + 1)/2: column k = q^(k) at that end
};

// A trajectory's "optimize" key, read: motion design runs when the request is evaluated.
struct OptimizeRequest {
  std::string objective;  // its name: energy_1, energy_2, energy_3, torque_change, torque
  trajectory::OptimizationSpec spec;
  trajectory::PiecewiseShape shape;  // of the given move
};

struct SampledTrajectory {
  std::string type;  // "state", "polynomial", "waypoints", "bspline", "samples", "joint_trajectory", "simulation"
  std::shared_ptr<const trajectory::Trajectory> motion;  // user joint order
  std::vector<double> time;                               // evaluation times, s
  Sampling sampling;                                      // how `time` was chosen
  std::optional<PolynomialSpec> polynomial;               // "polynomial" only
  nlohmann::json fit;                                     // "samples", "joint_trajectory": how the motion was made from the data
  nlohmann::json simulation;                              // "simulation" only: how the integration went
  std::optional<OptimizeRequest> optimize;                // "polynomial", "waypoints", "bspline": the move to design from this one
  nlohmann::json summary;                                 // members the response's summary gains ("joint_trajectory": jumps)
  nlohmann::json warnings;                                // warnings about the data (joints they do not give), or null
};

// JSON keys of q^(k): q, qd, qdd, qddd, qdddd, then q5, q6, …
std::string derivativeKey(int k);

// `times` when they increase strictly and are `minimum`..`maximum` of them; else a 422 at `ptr`
// (at the first time that does not increase, `ptr/i`).
Eigen::VectorXd readTimes(const Eigen::VectorXd& times, const std::string& ptr, int minimum, int maximum);

// Reads request["trajectory"] for `model` (its coordinates). Throws ApiError naming the field
// (unknown keys included). With request["tune_duration"] a polynomial's duration may be
// left out: tuning chooses it. A simulation is run here, keeping `derivatives` derivatives of
// the motion at its samples (422 simulation_failed when it cannot finish).
SampledTrajectory readTrajectory(const nlohmann::json& request, const engine::Model& model, const TrajectoryLimits& limits,
                                 int derivatives);

// The polynomial move of `trajectory` at another duration (s, > 0), sampled by the same rule:
// what duration tuning evaluates. Explicit times must lie within the new duration.
SampledTrajectory withDuration(const SampledTrajectory& trajectory, double duration);

}  // namespace appell::api
