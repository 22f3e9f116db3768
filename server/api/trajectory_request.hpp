// The `trajectory` of a v1 request: state, polynomial, waypoints or samples, read into a
// function of time with its evaluation times.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <nlohmann/json.hpp>
#include <vector>

namespace appell::api {

struct TrajectoryLimits {
  int maxSamples = 100'000;     // evaluation times, and measured samples
  int maxWaypoints = 10'000;
};

struct SampledTrajectory {
  std::vector<double> time;                        // evaluation times, s
  std::function<Eigen::MatrixXd(double)> at;       // user joint order: n × (K+1), column k = q^(k)(t)
  double start = 0, end = 0;                       // where `at` is defined, s
  nlohmann::json fit;                              // samples only: residual RMS and smoothing per joint
};

// JSON keys of q^(k): q, qd, qdd, qddd, qdddd, then q5, q6, …
std::string derivativeKey(int k);

// Reads request["trajectory"] for a robot of nq joints, derivatives up to `order` (K).
// Throws ApiError naming the field.
SampledTrajectory readTrajectory(const nlohmann::json& request, int nq, int order, const TrajectoryLimits& limits);

}  // namespace appell::api
