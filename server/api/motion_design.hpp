// Motion design over the API: a trajectory's "optimize" key, and the move it gives
// (trajectory/optimization.hpp has the method).
#pragma once

#include <nlohmann/json.hpp>
#include <functional>
#include <string>
#include <vector>

#include "api/trajectory_request.hpp"
#include "engine/model.hpp"

namespace appell::api {

// Reads trajectory["optimize"] (at JSON pointer `ptr`) = {"objective", "knots", "hold",
// "limits": {"velocity", "generalized_force", "generalized_force_rate"}, "max_iterations",
// "tolerance"} for a move of shape `shape` that fixes `maxHold` derivatives at its ends
// (`hold` defaults to defaultHold) and keeps its values at `viaTimes`. Throws ApiError naming the field.
OptimizeRequest readOptimize(const nlohmann::json& field, const std::string& ptr, int dof, int defaultHold, int maxHold,
                             trajectory::PiecewiseShape shape, std::vector<double> viaTimes);

// The optimized move of `trajectory` (which has `optimize`) as a "bspline" trajectory sampled at
// the same times; `optimization` receives the response's object. Throws ApiError: 400 when the
// correction has no freedom, 422 infeasible_limits when no move tried met the limits, 499
// client_gone when clientGone says so.
SampledTrajectory optimizedTrajectory(const SampledTrajectory& trajectory, const engine::Model& model,
                                      nlohmann::json& optimization, const std::function<bool()>& clientGone = {});

// A B-spline as a request's trajectory: {"type": "bspline", "degree", "knots", "control_points"}
// and the sampling of `sampling` ("samples" or "at").
nlohmann::json bsplineDocument(const trajectory::BSpline& spline, const Sampling& sampling);

}  // namespace appell::api
