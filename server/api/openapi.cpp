#include "api/openapi.hpp"

namespace appell::api {
namespace {

using nlohmann::json;

json ref(const std::string& schema) { return {{"$ref", "#/components/schemas/" + schema}}; }

json jsonContent(const json& schema) { return {{"application/json", {{"schema", schema}}}}; }

// A 4xx/5xx answer: the error document.
json errorResponse(const std::string& description) {
  return {{"description", description}, {"content", jsonContent(ref("Error"))}};
}

json okJson(const std::string& description, const json& schema) {
  return {{"description", description}, {"content", jsonContent(schema)}};
}

// Answers every route can give (the transport's too: a request head the server does not read).
json withCommonErrors(json responses) {
  if (!responses.contains("400"))
    responses["400"] = errorResponse("The HTTP request is malformed (bad_request: a header line over 8 KiB, a bad Content-Length)");
  responses["414"] = errorResponse("The request line is too long (uri_too_long)");
  responses["416"] = errorResponse("A Range header that cannot be satisfied: more than one range, or a malformed one");
  responses["431"] = errorResponse("More than 100 header lines or 64 KiB of them (headers_too_large)");
  responses["405"] = errorResponse("Method not allowed on this path; the Allow header lists the methods");
  responses["500"] = errorResponse("Internal error (a bug); the body never carries internals");
  return responses;
}

json getOperation(const std::string& id, const std::string& summary, json responses, json parameters = json::array()) {
  json op = {{"operationId", id}, {"summary", summary}, {"responses", withCommonErrors(std::move(responses))}};
  if (!parameters.empty()) op["parameters"] = std::move(parameters);
  return op;
}

json pathParameter(const std::string& name, const std::string& description) {
  return {{"name", name}, {"in", "path"}, {"required", true}, {"description", description}, {"schema", {{"type", "string"}}}};
}

json numberArray(const std::string& description) {
  return {{"type", "array"}, {"items", {{"type", "number"}}}, {"description", description}};
}

json perSamplePerJoint(const std::string& description) {
  return {{"type", "array"}, {"items", {{"type", "array"}, {"items", {{"type", "number"}}}}}, {"description", description}};
}

// {"0": …, "1": …} keyed by order.
json byOrder(const json& value, const std::string& description) {
  return {{"type", "object"}, {"additionalProperties", value}, {"description", description}};
}

json schemas() {
  json s;
  s["Error"] = {
      {"type", "object"},
      {"required", {"error"}},
      {"properties",
       {{"error",
         {{"type", "object"},
          {"required", {"code", "message", "field"}},
          {"properties",
           {{"code", {{"type", "string"}, {"description", "stable code: invalid_json, invalid_utf8, too_deep, invalid_field, missing_field, "
                                                          "unknown_field, invalid_value, non_finite_result, unknown_model, unknown_mesh, "
                                                          "unknown_preset, invalid_urdf, invalid_yaml, mesh_not_allowed, too_many_visuals, "
                                                          "too_many_triangles, simulation_failed, infeasible_limits, design_too_large, "
                                                          "response_too_large, payload_too_large, unsupported_media_type, unreadable_body, "
                                                          "invalid_content_length, headers_too_large, uri_too_long, bad_request, invalid_path, "
                                                          "range_not_satisfiable, not_found, method_not_allowed, too_many_joints, internal"}}},
            {"message", {{"type", "string"}, {"description", "what was expected, naming the field"}}},
            {"field", {{"type", "string"}, {"nullable", true},
                       {"description", "JSON pointer to the field at fault; null when the request as a whole is"}}},
            {"optimization", {{"type", "object"},
                              {"description", "infeasible_limits only: the design's report as in EnergyResponse.optimization "
                                              "(status, worst_violation, …), without the trajectory"}}}}}}}}}};
  s["Health"] = {{"type", "object"},
                 {"required", {"status", "version"}},
                 {"properties", {{"status", {{"type", "string"}, {"enum", {"ok"}}}}, {"version", {{"type", "string"}}}}}};
  s["ModelSummary"] = {{"type", "object"},
                       {"required", {"id", "name", "dof", "source"}},
                       {"properties",
                        {{"id", {{"type", "string"}}},
                         {"name", {{"type", "string"}}},
                         {"dof", {{"type", "integer"}, {"description", "movable joints"}}},
                         {"source", {{"type", "string"}, {"description", "where the numbers come from"}}}}}};
  s["ModelDocument"] = {
      {"type", "object"},
      {"required", {"id", "name", "source", "dof", "gravity", "joints", "links"}},
      {"description", "A robot: joints (the coordinates) in the user's order, mimic joints with their leaders, every URDF link as a frame, mass properties, visuals, warnings"},
      {"properties",
       {{"id", {{"type", "string"}, {"nullable", true}, {"description", "null for a robot given as URDF text (POST /api/v1/describe)"}}},
        {"name", {{"type", "string"}}},
        {"source", {{"type", "string"}}},
        {"dof", {{"type", "integer"}}},
        {"gravity", numberArray("m/s², base frame")},
        {"joints", {{"type", "array"}, {"items", {{"type", "object"}}}}},
        {"mimic", {{"type", "array"},
                   {"items", {{"type", "object"},
                              {"required", {"name", "leader", "multiplier", "offset"}},
                              {"properties", {{"name", {{"type", "string"}}},
                                              {"leader", {{"type", "string"}, {"description", "a joint of joints"}}},
                                              {"multiplier", {{"type", "number"}}},
                                              {"offset", {{"type", "number"}}}}}}},
                   {"description", "each mimic joint as an entry of joints (name, type, link, parent_link, axis, origin, "
                                   "limits) with the rule it follows: q = multiplier · q_leader + offset"}}},
        {"links", {{"type", "array"}, {"items", {{"type", "object"}}}}},
        {"visuals", {{"type", "array"}, {"items", {{"type", "object"}}}}},
        {"visual_errors", {{"type", "array"}, {"items", {{"type", "string"}}}, {"description", "meshes that could not be read"}}},
        {"warnings", {{"type", "array"}, {"items", {{"type", "object"}}},
                      {"description", "{kind, link or joint, message}: inertia_not_physical (with principal_moments), no_mass, "
                                      "joint_moves_no_mass, mimic_held, limit_placeholder, urdf_warning"}}},
        {"conventions", {{"type", "string"}}},
        {"units", {{"type", "object"}}}}}};
  s["Preset"] = {{"type", "object"},
                 {"required", {"id", "title", "description", "request"}},
                 {"properties",
                  {{"id", {{"type", "string"}}},
                   {"title", {{"type", "string"}}},
                   {"description", {{"type", "string"}}},
                   {"request", ref("EnergyRequest")}}}};
  s["StateTrajectory"] = {
      {"type", "object"},
      {"required", {"type", "q"}},
      {"description", "One instant; a missing derivative is zero (orders above 3 read q5, q6, q7 too)"},
      {"properties",
       {{"type", {{"type", "string"}, {"enum", {"state"}}}},
        {"q", numberArray("rad or m, one per joint")},
        {"qd", numberArray("per s")},
        {"qdd", numberArray("per s²")},
        {"qddd", numberArray("per s³")},
        {"qdddd", numberArray("per s⁴")},
        {"q5", numberArray("per s⁵ (orders 4 to 6)")},
        {"q6", numberArray("per s⁶ (orders 5, 6)")},
        {"q7", numberArray("per s⁷ (order 6)")}}}};
  // The derivatives at the ends that polynomial and waypoint moves take (default 0).
  const json endDerivatives = {{"start_qd", numberArray("per s, at the start (default 0)")},
                               {"start_qdd", numberArray("per s², at the start")},
                               {"start_qddd", numberArray("per s³, at the start")},
                               {"start_qdddd", numberArray("per s⁴, at the start")},
                               {"goal_qd", numberArray("per s, at the goal (default 0)")},
                               {"goal_qdd", numberArray("per s², at the goal")},
                               {"goal_qddd", numberArray("per s³, at the goal")},
                               {"goal_qdddd", numberArray("per s⁴, at the goal")}};
  s["PolynomialTrajectory"] = {
      {"type", "object"},
      {"required", {"type", "degree", "start", "goal"}},
      {"description", "Rest-to-rest move q = q0 + (q1 − q0) σ(t/T), or with the end derivatives given; duration required "
                      "unless tune_duration chooses it"},
      {"properties",
       {{"type", {{"type", "string"}, {"enum", {"polynomial"}}}},
        {"degree", {{"type", "integer"}, {"enum", {5, 7, 9}}}},
        {"duration", {{"type", "number"}, {"exclusiveMinimum", true}, {"minimum", 0}, {"description", "s"}}},
        {"start", numberArray("rad or m, one per joint")},
        {"goal", numberArray("rad or m, one per joint")},
        {"samples", {{"type", "integer"}, {"minimum", 2}, {"default", 101},
                     {"description", "points uniformly in [0, T]; at most the server's sample limit (100,000 by default)"}}},
        {"at", numberArray("s, within [0, T], not decreasing: instead of samples")},
        {"optimize", ref("Optimize")}}}};
  s["WaypointsTrajectory"] = {
      {"type", "object"},
      {"required", {"type", "times", "positions"}},
      {"description", "A spline through waypoints (at most 10,000)"},
      {"properties",
       {{"type", {{"type", "string"}, {"enum", {"waypoints"}}}},
        {"times", numberArray("s, increasing")},
        {"positions", perSamplePerJoint("per waypoint, per joint: rad or m")},
        {"samples", {{"type", "integer"}, {"description", "evaluation points"}}},
        {"at", numberArray("s, within the times, not decreasing: instead of samples")},
        {"optimize", ref("Optimize")}}}};
  s["PolynomialTrajectory"]["properties"].update(endDerivatives);
  s["WaypointsTrajectory"]["properties"].update(endDerivatives);
  s["Optimize"] = {
      {"type", "object"},
      {"description",
       "Motion design: the move q0 + Δ that minimizes the objective, Δ a clamped B-spline per joint (degree max(7, the "
       "move's, 2·hold + 1); knots: K even ones and the move's own breakpoints) that vanishes with its first `hold` "
       "derivatives at both ends (and at a waypoint trajectory's inside waypoints). NLopt: L-BFGS, or SLSQP with limits. "
       "The response is the optimized move, plus `optimization`; 422 infeasible_limits when no move tried met the limits"},
      {"properties",
       {{"objective", {{"type", "string"}, {"enum", {"energy_2", "energy_1", "energy_3", "torque_change", "torque"}},
                       {"default", "energy_2"},
                       {"description", "∫E^(p) dt, ∫|dQ/dt|² dt (Uno, Kawato, Suzuki 1989) or ∫|Q|² dt (Gauss–Legendre per knot interval)"}}},
        {"knots", {{"type", "integer"}, {"minimum", 0}, {"maximum", 32}, {"default", 4}}},
        {"hold", {{"type", "integer"}, {"minimum", 1}, {"maximum", 4},
                  {"description", "end derivatives kept; default and most: what the move fixes (polynomial (degree − 1)/2, "
                                  "waypoints 4; bspline default 2, at most min(4, degree − 1))"}}},
        {"limits", {{"type", "object"},
                    {"properties",
                     {{"position", {{"type", "boolean"}, {"description", "the model's joint ranges, mimic joints too"}}},
                      {"velocity", {{"type", "boolean"}, {"description", "the model's speed limits, mimic joints too"}}},
                      {"generalized_force", {{"type", "array"}, {"items", {{"type", "number"}, {"nullable", true}}}, {"description", "per joint: |Q| ≤ limit (N·m or N), null for none"}}},
                      {"generalized_force_rate", {{"type", "array"}, {"items", {{"type", "number"}, {"nullable", true}}}, {"description", "per joint: |dQ/dt| ≤ limit, null for none"}}}}}}},
        {"max_iterations", {{"type", "integer"}, {"minimum", 0}, {"maximum", 10000},
                            {"description", "evaluations of the objective (default: 20 per variable, 500 to 10000); 0: the "
                                            "objective of the given move, unchanged"}}},
        {"tolerance", {{"type", "number"}, {"minimum", 1e-15}, {"maximum", 0.01}, {"default", 1e-8},
                       {"description", "relative change of the objective at which to stop"}}}}}};
  s["BsplineTrajectory"] = {
      {"type", "object"},
      {"required", {"type", "degree", "knots", "control_points"}},
      {"description", "A clamped B-spline per joint, q = Σ N_i,d(t) P_i, exact derivatives to the degree"},
      {"properties",
       {{"type", {{"type", "string"}, {"enum", {"bspline"}}}},
        {"degree", {{"type", "integer"}, {"minimum", 5}, {"maximum", 9}}},
        {"knots", numberArray("s, non-decreasing; the first and last degree + 1 equal (0 and the duration); inside ones at most degree times")},
        {"control_points", perSamplePerJoint("knots − degree − 1 of them, per joint: rad or m")},
        {"samples", {{"type", "integer"}, {"minimum", 2}, {"default", 101}}},
        {"at", numberArray("s, within the knots, not decreasing")},
        {"optimize", ref("Optimize")}}}};
  s["SamplesTrajectory"] = {
      {"type", "object"},
      {"required", {"type"}},
      {"description", "Measured positions fitted by a smoothing spline: times + positions, or csv (time, q_1, …, q_n per line)"},
      {"properties",
       {{"type", {{"type", "string"}, {"enum", {"samples"}}}},
        {"times", numberArray("s")},
        {"positions", perSamplePerJoint("per sample, per joint: rad or m")},
        {"csv", {{"type", "string"}, {"description", "separated by commas, semicolons or spaces; a header line names the columns"}}},
        {"columns", {{"type", "object"},
                     {"description", "csv: {\"time\": column, \"joints\": {joint: column, …}}; without it, columns named like "
                                     "the model's joints are matched by name"}}},
        {"units", {{"type", "object"}, {"description", "csv: {\"time\": s | ms | us | ns, \"angle\": rad | deg (revolute joints)}"}}},
        {"joint_states", {{"type", "array"}, {"items", {{"type", "object"}}},
                          {"description", "sensor_msgs/JointState messages (header.stamp, name, position): times from the stamps"}}},
        {"yaml", {{"type", "string"}, {"description", "the same messages as YAML documents, as `ros2 topic echo` prints them"}}},
        {"degree", {{"type", "integer"}, {"enum", {5, 7, 9}}}},
        {"smoothing", {{"type", "number"}, {"minimum", 0}, {"description", "omit to choose by cross-validation"}}},
        {"samples", {{"type", "integer"}, {"description", "evaluation points"}}},
        {"at", numberArray("s, within the times, not decreasing: instead of samples")}}}};
  s["JointTrajectoryTrajectory"] = {
      {"type", "object"},
      {"required", {"type"}},
      {"description", "A trajectory_msgs/JointTrajectory, moveit_msgs/RobotTrajectory or DisplayTrajectory (its first trajectory; "
                      "trajectory_start holds the joints it does not move), joints matched by name"},
      {"properties",
       {{"type", {{"type", "string"}, {"enum", {"joint_trajectory"}}}},
        {"message", {{"type", "object"}, {"description", "the message as JSON; time_from_start {sec, nanosec} or seconds"}}},
        {"yaml", {{"type", "string"}, {"description", "the message as YAML (`ros2 topic echo`); the first document"}}},
        {"interpolation", {{"type", "string"}, {"enum", {"controller", "smooth", "spline"}}, {"default", "controller"},
                           {"description", "controller: per segment linear (positions), cubic (+velocities) or quintic "
                                           "(+accelerations), as ros2_control's joint_trajectory_controller; smooth: a degree-7 "
                                           "smoothing spline; spline: the C^8 waypoint spline"}}},
        {"samples", {{"type", "integer"}, {"minimum", 2}, {"default", 101}}},
        {"at", numberArray("s, within the trajectory, not decreasing")}}}};
  const json law = {
      {"type", "object"},
      {"description", "exactly one of constant, polynomial, or times with values"},
      {"properties",
       {{"constant", numberArray("one per joint")},
        {"polynomial", {{"type", "array"}, {"items", numberArray("c0, c1, …: c0 + c1 t + c2 t² …, t in s")},
                        {"description", "one coefficient array per joint"}}},
        {"times", numberArray("s, increasing, covering [0, duration]")},
        {"values", perSamplePerJoint("per time, per joint; interpolated by a C^8 spline that reproduces ramps")}}}};
  const auto lawWith = [&law](const char* description) {
    json described = law;
    described["description"] = description;
    return described;
  };
  s["SimulationTrajectory"] = {
      {"type", "object"},
      {"required", {"type", "order", "duration", "initial"}},
      {"description",
       "The equations of motion of order p integrated forward (Boost.Odeint, Dormand–Prince 5(4), dense output): "
       "M(q) q^(p+1) + b_p = d^(p−1)τ/dt^(p−1), driven by a law of τ (order 1), dτ/dt (2) or d²τ/dt² (3)"},
      {"properties",
       {{"type", {{"type", "string"}, {"enum", {"simulation"}}}},
        {"order", {{"type", "integer"}, {"enum", {1, 2, 3}}}},
        {"duration", {{"type", "number"}, {"exclusiveMinimum", true}, {"minimum", 0}, {"description", "s"}}},
        {"samples", {{"type", "integer"}, {"minimum", 2}, {"default", 101}}},
        {"at", numberArray("s, within [0, duration], not decreasing")},
        {"initial", {{"type", "object"},
                     {"required", {"q", "qd"}},
                     {"properties", {{"q", numberArray("rad or m")}, {"qd", numberArray("per s")},
                                     {"qdd", numberArray("per s², required for order >= 2")},
                                     {"qddd", numberArray("per s³, required for order 3")}}}}},
        {"generalized_force", lawWith("order 1: τ(t), N·m or N; omitted: τ = 0")},
        {"generalized_force_rate", lawWith("order 2: dτ/dt, N·m/s or N/s")},
        {"generalized_force_rate2", lawWith("order 3: d²τ/dt², N·m/s² or N/s²")},
        {"tolerance", {{"type", "number"}, {"minimum", 1e-14}, {"maximum", 0.1}, {"default", 1e-9},
                       {"description", "error allowed per step, absolute and relative"}}}}}};
  s["Payload"] = {{"type", "object"},
                  {"required", {"mass"}},
                  {"properties",
                   {{"link", {{"type", "string"}, {"description", "default: the last link of the chain"}}},
                    {"mass", {{"type", "number"}, {"description", "kg, > 0"}}},
                    {"com", numberArray("m, link frame")},
                    {"inertia", numberArray("[ixx, iyy, izz, ixy, ixz, iyz], kg·m² about the payload's centre of mass")}}}};
  s["EnergyRequest"] = {
      {"type", "object"},
      {"description",
       "Exactly one of model (a bundled id; file paths are refused over HTTP) and urdf (URDF text), unless a preset "
       "supplies it; every other key patches the preset's request (RFC 7386)."},
      {"properties",
       {{"preset", {{"type", "string"}, {"description", "a preset id from GET /api/v1/presets"}}},
        {"model", {{"type", "string"}, {"description", "bundled model id"}}},
        {"urdf", {{"type", "string"}, {"description", "URDF text (at most 1 MiB by default)"}}},
        {"chain", {{"type", "object"},
                   {"required", {"root", "tip"}},
                   {"properties", {{"root", {{"type", "string"}}}, {"tip", {{"type", "string"}}}}},
                   {"description", "links: the joints from root to tip move, root is the fixed base (gravity stays in "
                                   "the URDF root's frame), every other joint below root is locked, links not below "
                                   "root are dropped"}}},
        {"locked", {{"type", "object"},
                    {"additionalProperties", {{"type", "number"}}},
                    {"description", "joint name -> value (rad or m) it is fixed at; the joints chain locks default to 0"}}},
        {"strict_inertia", {{"type", "boolean"},
                            {"description", "inertias no rigid body has are a 422 instead of inertia_not_physical warnings"}}},
        {"gravity", numberArray("[gx, gy, gz] m/s², base frame; default [0, 0, -9.81]")},
        {"orders", {{"type", "array"}, {"items", {{"type", "integer"}, {"minimum", 0}, {"maximum", 6}}},
                    {"description", "energy orders p; default [0, 1, 2, 3]"}}},
        {"payload", ref("Payload")},
        {"sensor", {{"type", "object"},
                    {"required", {"link", "point", "axis"}},
                    {"description", "a virtual accelerometer on a link (see the README)"},
                    {"properties",
                     {{"link", {{"type", "string"}}},
                      {"point", numberArray("m, link frame")},
                      {"axis", numberArray("the measuring axis, link frame (normalized)")},
                      {"gravity", {{"type", "boolean"}, {"default", true}, {"description", "the reading includes −g"}}},
                      {"measured", {{"type", "object"}, {"description", "{times, values} or {csv, columns, units}: compared with the reading"}}}}}}},
        {"tune_duration", {{"type", "object"}, {"description", "stretch the duration to meet velocity, force or energy bounds"}}},
        {"outputs", {{"type", "array"},
                     {"uniqueItems", true},
                     {"items", {{"type", "string"},
                                {"enum", {"q", "qd", "qdd", "qddd", "qdddd", "q5", "q6", "q7", "energy", "energy_highest",
                                          "energy_by_link", "energy_gradient", "generalized_force", "mass_matrix",
                                          "equation_terms", "joint_trajectory"}}}},
                     {"description",
                      "the series the response carries; default: all but mass_matrix, equation_terms and joint_trajectory "
                      "(the move as a JointTrajectory message), which are sent only when named. q5, q6, q7 exist when orders reach 4, 5, 6. "
                      "joints, joint_types, links, mimic, time, summary, warnings and units are always sent (the summary and "
                      "warnings from every series), fit, sensor, tuning, simulation and optimization when the request asks for them. An unknown or "
                      "repeated name is a 422 naming /outputs/i"}}},
        {"precision", {{"type", "integer"}, {"minimum", 1}, {"maximum", 17},
                       {"description",
                        "significant digits of the numbers in the series (not of time, summary or warnings); default: the "
                        "shortest text that reads back to the exact double"}}},
        {"trajectory", {{"type", "object"},
                        {"required", {"type"}},
                        {"description", "a trajectory; the types are listed in anyOf"},
                        {"anyOf", {ref("StateTrajectory"), ref("PolynomialTrajectory"), ref("WaypointsTrajectory"),
                                   ref("BsplineTrajectory"), ref("SamplesTrajectory"), ref("JointTrajectoryTrajectory"),
                                   ref("SimulationTrajectory")}}}}}}};
  s["EnergyResponse"] = {
      {"type", "object"},
      {"required", {"joints", "joint_types", "links", "mimic", "time", "summary", "warnings", "units"}},
      {"description", "The series (q … generalized_force) are those the request's outputs name, all by default"},
      {"properties",
       {{"joints", {{"type", "array"}, {"items", {{"type", "string"}}}}},
        {"joint_types", {{"type", "array"}, {"items", {{"type", "string"}, {"enum", {"revolute", "prismatic"}}}}}},
        {"links", {{"type", "array"}, {"items", {{"type", "string"}}}, {"description", "every moving link, in the URDF's order"}}},
        {"mimic", {{"type", "array"},
                   {"items", {{"type", "object"}}},
                   {"description", "each joint that mimics another: joint, leader (a joint of joints), multiplier, offset; "
                                   "q_joint = multiplier q_leader + offset"}}},
        {"time", numberArray("s, one per sample")},
        {"q", perSamplePerJoint("rad or m")},
        {"qd", perSamplePerJoint("per s")},
        {"qdd", perSamplePerJoint("per s²")},
        {"qddd", perSamplePerJoint("per s³")},
        {"qdddd", perSamplePerJoint("per s⁴")},
        {"q5", perSamplePerJoint("per s⁵, for orders 4 and above")},
        {"q6", perSamplePerJoint("per s⁶, for orders 5 and above")},
        {"q7", perSamplePerJoint("per s⁷, for order 6")},
        {"energy", byOrder(numberArray("per sample"), "E^(p): J, J/s², J/s⁴, …")},
        {"energy_highest", byOrder(numberArray("per sample"), "the part of E^(p) that contains q^(p+1)")},
        {"energy_by_link", byOrder(perSamplePerJoint("per sample, per link"), "each link's share of E^(p)")},
        {"energy_gradient", byOrder(perSamplePerJoint("per sample, per joint"), "∂E^(p)/∂q^(p+1)")},
        {"generalized_force", byOrder(perSamplePerJoint("per sample, per joint"), "Q, dQ/dt, d²Q/dt², gravity included")},
        {"summary", {{"type", "object"}}},
        {"warnings", {{"type", "array"}, {"items", {{"type", "object"}}}, {"description", "joint limits exceeded, inertias that no rigid body has (inertia_not_physical)"}}},
        {"fit", {{"type", "object"}, {"description", "samples trajectories: residuals and smoothing per joint (time_offset and "
                                                   "the stamps' intervals for recordings); joint_trajectory: interpolation, "
                                                   "segments, points. A joint_trajectory's summary also has jumps: {count, points: "
                                                   "[{time, order, joint, size}]}, where the controller's interpolation jumps"}}},
        {"mass_matrix", {{"type", "array"}, {"items", {{"type", "array"}, {"items", numberArray("per joint")}}},
                         {"description", "outputs only: M(q) per sample (joints × joints), the paper's M_ij"}}},
        {"equation_terms", byOrder(perSamplePerJoint("per sample, per joint"),
                                   "outputs only: b_p with ∂E^(p)/∂q^(p+1) = M q^(p+1) + b_p (eq. 5, 22, 34 without M)")},
        {"simulation", {{"type", "object"},
                        {"description", "simulation trajectories: order, tolerance, steps, rejected_steps, worst_error (in "
                                        "tolerances), energy_balance_residual and energy_scale (J), initial_generalized_force "
                                        "(order >= 2), initial_generalized_force_rate (order 3), limit_events"}}},
        {"sensor", {{"type", "object"}}},
        {"tuning", {{"type", "object"}}},
        {"joint_trajectory", {{"type", "object"},
                              {"description", "outputs only: the move at the samples as a trajectory_msgs/JointTrajectory "
                                              "(positions, velocities, accelerations; time_from_start from the first sample)"}}},
        {"optimization", {{"type", "object"},
                          {"description", "trajectory.optimize: objective, objective_units, objective_start, objective_end, "
                                          "reduction_percent, iterations (steps that lowered it within the limits), evaluations, "
                                          "variables, seconds, status (converged, iteration_limit, time_limit, stalled, infeasible), active_limits "
                                          "[{kind, joint, time, value, limit}], worst_violation (infeasible), trajectory (the "
                                          "move as a bspline request trajectory)"}}},
        {"units", {{"type", "object"}}}}}};
  return s;
}

json paths() {
  json p;
  p["/api/v1/health"]["get"] = getOperation("health", "Liveness and version", {{"200", okJson("The server is up", ref("Health"))}});
  p["/api/v1/models"]["get"] = getOperation(
      "listModels", "The bundled models",
      {{"200", okJson("One entry per bundled model", {{"type", "array"}, {"items", ref("ModelSummary")}})}});
  p["/api/v1/models/{id}"]["get"] = getOperation(
      "getModel", "A bundled model: joints, links, mass properties",
      {{"200", okJson("The model document", ref("ModelDocument"))}, {"404", errorResponse("No bundled model with this id")}},
      {pathParameter("id", "bundled model id")});
  p["/api/v1/models/{id}/meshes/{name}"]["get"] = getOperation(
      "getMesh", "A visual's mesh as binary glTF",
      {{"200",
        {{"description", "The mesh (GLB, metres, link-visual frame)"},
         {"headers",
          {{"ETag", {{"description", "strong validator (quoted hash of the bytes)"}, {"schema", {{"type", "string"}}}}},
           {"Cache-Control", {{"schema", {{"type", "string"}}}}}}},
         {"content", {{"model/gltf-binary", {{"schema", {{"type", "string"}, {"format", "binary"}}}}}}}}},
       {"304", {{"description", "Not modified: If-None-Match matched the ETag"}}},
       {"404", errorResponse("No such model or mesh")}},
      {pathParameter("id", "bundled model id"),
       pathParameter("name", "visual name as listed by the model's visuals (percent-encode a '/')"),
       {{"name", "If-None-Match"}, {"in", "header"}, {"required", false}, {"schema", {{"type", "string"}}}}});
  p["/api/v1/energy"]["post"] = {
      {"operationId", "energy"},
      {"summary", "Acceleration energies, their gradients and the generalized forces along a trajectory"},
      {"description",
       "The request and response of `appell energy`. Content-Type must be application/json (a missing Content-Type "
       "is read as JSON); curl: -H 'Content-Type: application/json' --data-binary @request.json. Responses up to "
       "1 MiB are gzip-compressed when the client accepts gzip; larger ones are sent as they are, since compressing "
       "them takes longer than sending them on most links (\"precision\" and \"outputs\" make them smaller), and "
       "streamed (chunked) as they are written. With Accept: application/cbor the answer is CBOR (RFC 8949): the "
       "same document, every series one typed array (RFC 8746 tag 86, float64 little endian) of its numbers sample "
       "by sample, its bytes at a multiple of 8 in the answer (so that it can be read in place as a Float64Array); "
       "\"precision\" does not apply (units.encoding says so)."},
      {"requestBody", {{"required", true}, {"content", jsonContent(ref("EnergyRequest"))}}},
      {"responses",
       withCommonErrors({{"200", [] {
                           json ok = okJson("The energies", ref("EnergyResponse"));
                           ok["content"]["application/cbor"] = {
                               {"schema", {{"type", "string"}, {"format", "binary"},
                                           {"description", "EnergyResponse as CBOR, series as typed float64 arrays"}}}};
                           return ok;
                         }()},
                         {"400", errorResponse("Malformed JSON, invalid UTF-8, nesting deeper than 64, wrong types, missing fields, unknown keys (unknown_field, with the nearest known key)")},
                         {"404", errorResponse("Unknown model or preset")},
                         {"413", errorResponse("Body larger than the limit (2 MiB by default) or inline URDF larger than 1 MiB")},
                         {"415", errorResponse("Content-Type other than application/json")},
                         {"422", errorResponse("Well-formed but impossible: values out of range, too many samples or joints, an invalid URDF")}})}};
  p["/api/v1/render"]["post"] = {
      {"operationId", "render"},
      {"summary", "A picture of one pose (OSMesa, off-screen)"},
      {"description",
       "JSON: \"model\" (bundled id) or \"urdf\", \"q\" (rad or m, URDF joint order), optional \"width\", \"height\" "
       "(px, 1..4096, default 800 × 600), \"camera\" {azimuth, elevation (deg), distance (m), target [x, y, z] (m), fov "
       "(deg)}, \"frames_axes\", \"background\" [r, g, b], \"sensor\" {link, point}, \"grid\"."},
      {"requestBody",
       {{"required", true},
        {"content", jsonContent({{"type", "object"},
                                 {"required", {"q"}},
                                 {"properties",
                                  {{"model", {{"type", "string"}}},
                                   {"urdf", {{"type", "string"}}},
                                   {"preset", {{"type", "string"}, {"description", "the preset's robot (and its other keys)"}}},
                                   {"chain", {{"type", "object"}}},
                                   {"locked", {{"type", "object"}}},
                                   {"gravity", numberArray("m/s² (no effect on the picture)")},
                                   {"payload", ref("Payload")},
                                   {"strict_inertia", {{"type", "boolean"}}},
                                   {"q", {{"type", "array"}, {"items", {{"type", "number"}}}}},
                                   {"width", {{"type", "integer"}}},
                                   {"height", {{"type", "integer"}}},
                                   {"camera", {{"type", "object"}}},
                                   {"frames_axes", {{"type", "boolean"}}},
                                   {"background", numberArray("r, g, b in [0, 1]")},
                                   {"grid", {{"type", "boolean"}, {"default", true}}},
                                   {"sensor", {{"type", "object"}, {"description", "the accelerometer's keys {link, point, …}: a marker at its point"}}}}}})}}},
      {"responses",
       withCommonErrors({{"200",
                          {{"description", "The picture"},
                           {"headers",
                            {{"X-Appell-Missing-Meshes",
                              {{"description",
                                "Only when meshes could not be read: a JSON array of messages, one per mesh (link and URI); "
                                "their links are drawn as the boxes of their inertias"},
                               {"schema", {{"type", "string"}}}}}}},
                           {"content", {{"image/png", {{"schema", {{"type", "string"}, {"format", "binary"}}}}}}}}},
                         {"400", errorResponse("Malformed JSON, wrong types or unknown keys")},
                         {"404", errorResponse("Unknown model")},
                         {"413", errorResponse("Body larger than the limit")},
                         {"415", errorResponse("Content-Type other than application/json")},
                         {"422", errorResponse("Wrong q size, image size out of range, unknown link")}})}};
  p["/api/v1/describe"]["post"] = {
      {"operationId", "describe"},
      {"summary", "The model document of a robot sent as URDF text, for a client that holds its mesh files"},
      {"description",
       "JSON: \"urdf\" (text), optional \"chain\", \"locked\", \"strict_inertia\" as in energy requests. The answer "
       "is a ModelDocument with id null; each visual carries its \"geometry\" as the URDF states it ({type: mesh, uri, "
       "scale}, or box size, cylinder radius and length, sphere radius) and \"rgba\" (null where the URDF gives no "
       "colour). No file is read: the page loads dropped meshes itself."},
      {"requestBody",
       {{"required", true},
        {"content", jsonContent({{"type", "object"},
                                 {"required", {"urdf"}},
                                 {"properties",
                                  {{"urdf", {{"type", "string"}}},
                                   {"chain", {{"type", "object"}}},
                                   {"locked", {{"type", "object"}}},
                                   {"strict_inertia", {{"type", "boolean"}}}}}})}}},
      {"responses",
       withCommonErrors({{"200", okJson("The robot", ref("ModelDocument"))},
                         {"400", errorResponse("Malformed JSON, wrong types, unknown keys, no urdf")},
                         {"413", errorResponse("Body or URDF larger than the limit")},
                         {"415", errorResponse("Content-Type other than application/json")},
                         {"422", errorResponse("A URDF that is not a robot we accept (invalid_urdf, naming the option at fault)")}})}};
  p["/api/v1/presets"]["get"] = getOperation(
      "listPresets", "Named requests (the seed paper's experiment and its siblings)",
      {{"200", okJson("The presets", {{"type", "array"}, {"items", ref("Preset")}})}});
  p["/api/v1/openapi.json"]["get"] = getOperation("openapi", "This document",
                                                  {{"200", okJson("OpenAPI 3.0.3", {{"type", "object"}})}});
  return p;
}

}  // namespace

json openapiDocument(const std::string& version) {
  return {{"openapi", "3.0.3"},
          {"info",
           {{"title", "Appell"},
            {"version", version},
            {"description", "Acceleration energies of any order, generalized forces and their derivatives for robot arms."}}},
          {"paths", paths()},
          {"components", {{"schemas", schemas()}}}};
}

}  // namespace appell::api
