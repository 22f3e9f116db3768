// The v1 energy request -> response (DESIGN.md "Request/response contract"), shared by
// `appell energy` and POST /api/v1/energy.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "api/evaluation.hpp"
#include "model/catalog.hpp"

namespace appell::api {

class UrdfCache;  // api/urdf_cache.hpp

struct EnergyLimits {
  int maxSamples = 100'000;  // trajectory.samples
  int maxOrder = 6;          // highest energy order p a request may ask for
};

// A request read and evaluated: everything its response holds, before encoding.
struct EnergyEvaluation {
  std::vector<int> orders;           // energy orders p, increasing
  std::vector<std::string> outputs;  // the series keys the response carries, in seriesKeys order
  int precision = 0;                 // significant digits of the series numbers; 0: shortest exact text
  std::vector<double> time;          // s, one per sample
  Series series;
  // The keys that are always present (joints, joint_types, links, summary, warnings, units)
  // and those the request asked for (fit, sensor, tuning); not time and not the series.
  nlohmann::json fixed;
};

// The series keys of a response up to energy order maxOrder: q, qd, … (derivativeKey), energy,
// energy_highest, energy_by_link, energy_gradient, generalized_force.
std::vector<std::string> seriesKeys(int maxOrder);

// Reads and evaluates a request. Throws ApiError for bad input; the results are finite.
// With `urdfCache`, inline URDF text is parsed once per distinct text (the HTTP server's cache).
EnergyEvaluation evaluateEnergy(const nlohmann::json& request, const model::ModelCatalog& catalog,
                                const EnergyLimits& limits = {}, UrdfCache* urdfCache = nullptr);

// The response as a JSON tree; with a precision, its series numbers are the rounded ones the text holds.
nlohmann::json energyDocument(const EnergyEvaluation& evaluation);
// The response as compact JSON text, written directly: it parses to exactly energyDocument().
// Invalid UTF-8 in names from the request is replaced (U+FFFD), never thrown.
std::string energyText(const EnergyEvaluation& evaluation);

// evaluateEnergy then energyDocument.
nlohmann::json energy(const nlohmann::json& request, const model::ModelCatalog& catalog,
                      const EnergyLimits& limits = {}, UrdfCache* urdfCache = nullptr);
// evaluateEnergy then energyText: the response text `appell energy` and POST /api/v1/energy send.
std::string energyResponseText(const nlohmann::json& request, const model::ModelCatalog& catalog,
                               const EnergyLimits& limits = {}, UrdfCache* urdfCache = nullptr);

}  // namespace appell::api
