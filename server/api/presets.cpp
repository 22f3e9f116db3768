#include "api/presets.hpp"

#include <numbers>

#include "api/errors.hpp"
#include "api/json_fields.hpp"

namespace appell::api {
namespace {

using nlohmann::json;

// The payload at the FANUC flange that makes the moment of inertia about axis 3 of all
// that moves with joint 3 equal 0.701 kg·m², the value the seed's reported peaks imply
// together with T = 0.811 s (MATH.md §10). Checked by tests/api/presets_test.cpp.
constexpr double kNegreanPayloadMass = 2.6525;  // kg, at the flange origin
constexpr double kNegreanDuration = 0.811;   // s

json negreanRequest(int degree) {
  return {{"model", "fanuc_lrmate200ic5h"},
          {"payload", {{"link", "flange"}, {"mass", kNegreanPayloadMass}, {"com", {0, 0, 0}}}},
          {"orders", {0, 1, 2, 3}},
          {"trajectory",
           {{"type", "polynomial"},
            {"degree", degree},
            {"duration", kNegreanDuration},
            {"start", {0, 0, 0, 0, 0}},
            {"goal", {0, 0, std::numbers::pi, 0, 0}},
            {"samples", 201}}}};
}

json presets() {
  json list = json::array();
  list.push_back({{"id", "negrean2015"},
                  {"title", "Negrean, Kacso, Cristea (2015): FANUC joint 3 from 0 to π, degree 5"},
                  {"description",
                   "The seed paper's experiment: joint 3 of the FANUC LR Mate 200iC/5H from 0 to π in 0.811 s on a "
                   "5th-order polynomial, with a flange payload that brings the moment of inertia about axis 3 to "
                   "0.701 kg·m² — the duration and inertia the paper's peaks (1.1e5 J/s⁴, 2.2e7 J/s⁶) imply. The "
                   "move is faster than joint 3's 6.98 rad/s allows."},
                  {"request", negreanRequest(5)}});
  for (int degree : {7, 9}) {
    list.push_back({{"id", "negrean2015_degree" + std::to_string(degree)},
                    {"title", "The same move at degree " + std::to_string(degree)},
                    {"description", degree == 7 ? "Degree 7 also starts and ends with zero jerk, so E^(2) starts from zero."
                                                : "Degree 9 also starts and ends with zero snap, so E^(3) starts from zero too."},
                    {"request", negreanRequest(degree)}});
  }
  json gentlest = negreanRequest(5);
  gentlest["trajectory"]["duration"] = 1.0;
  gentlest["trajectory"]["optimize"] = {{"objective", "energy_2"}};
  list.push_back({{"id", "negrean2015_gentlest"},
                  {"title", "The seed's move at 1.0 s with the least jerk energy"},
                  {"description",
                   "The seed's move (joint 3 from 0 to π, the same payload) at 1.0 s, optimized for ∫E^(2) dt: the "
                   "degree-5 polynomial plus a degree-7 B-spline correction with 4 knots that keeps position, velocity "
                   "and acceleration at both ends. All five joints may take part; the response's optimization object "
                   "gives the reduction and the move as a replayable bspline."},
                  {"request", gentlest}});
  return list;
}

}  // namespace

json presetList() {
  static const json list = presets();
  return list;
}

json expandPreset(const json& request) {
  if (!request.is_object() || !request.contains("preset")) return request;
  const json& id = request["preset"];
  if (!id.is_string()) wrongType("/preset", "a string", id);
  for (const json& preset : presetList()) {
    if (preset["id"] != id) continue;
    // The request's other keys patch the preset's request (RFC 7386 merge patch).
    json expanded = preset["request"];
    json patch = request;
    patch.erase("preset");
    expanded.merge_patch(patch);
    return expanded;
  }
  std::string known;
  for (const json& preset : presetList()) known += (known.empty() ? "" : ", ") + preset["id"].get<std::string>();
  throw ApiError(404, "unknown_preset", "/preset", "no preset \"" + id.get<std::string>() + "\" (presets: " + known + ")");
}

}  // namespace appell::api
