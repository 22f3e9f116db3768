// The engine run over a sampled trajectory: every series of the v1 response, as numbers.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "api/trajectory_request.hpp"
#include "engine/evaluator.hpp"
#include "engine/model.hpp"

namespace appell::api {

inline constexpr int kForceOrder = 2;  // Q, dQ/dt, d²Q/dt²

// Matrices are samples × coordinates (the URDF's joints that mimic none, in its order; byLink:
// samples × moving links in the URDF's order); vectors are per sample.
struct Series {
  std::vector<Eigen::MatrixXd> motion;    // [k]: q^(k), k = 0..max(4, maxOrder + 1)
  std::vector<Eigen::VectorXd> energy;    // [p]: E^(p), p = 0..maxOrder
  std::vector<Eigen::VectorXd> highest;   // [p]: the part of E^(p) that contains q^(p+1)
  std::vector<Eigen::MatrixXd> byLink;    // [p]: each moving link's share of E^(p)
  std::vector<Eigen::MatrixXd> gradient;  // [p]: ∂E^(p)/∂q^(p+1)
  std::vector<Eigen::MatrixXd> force;     // [k]: d^kQ/dt^k, k = 0..kForceOrder
  // With an evaluator that computes M (EvaluatorOptions::massMatrix), else empty:
  Eigen::MatrixXd massMatrix;                 // (dof · dof) × samples: column j = M of sample j (symmetric)
  std::vector<Eigen::MatrixXd> equationTerms; // [p]: ∂E^(p)/∂q^(p+1) − M q^(p+1), the paper's other terms
};

// The highest time derivative of the motion a request up to energy order maxOrder needs.
int derivativeOrderFor(int maxOrder);

// True once whoever asked has gone (an HTTP client that closed its connection): work stops.
using ClientGone = std::function<bool()>;

// Every series of `trajectory` at its evaluation times, by `evaluator` (built for `model` with
// energy orders up to maxOrder and forces up to kForceOrder; reused across calls). Throws
// ApiError 422 (non_finite_result, naming /gravity or /trajectory) if a result is not finite,
// and ApiError 499 (client_gone) when clientGone says so between blocks of samples. From 2,048
// samples on, the second half is computed on a thread of its own (clientGone is then called from
// both threads).
Series evaluateSeries(const engine::Model& model, const SampledTrajectory& trajectory, engine::Evaluator& evaluator,
                      int maxOrder, const ClientGone& clientGone = {});

}  // namespace appell::api
