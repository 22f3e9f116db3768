// The v1 energy request -> response (DESIGN.md "Request/response contract"), shared by
// `appell energy` and POST /api/v1/energy.
#pragma once

#include <nlohmann/json.hpp>

#include "model/catalog.hpp"

namespace appell::api {

class UrdfCache;  // api/urdf_cache.hpp

struct EnergyLimits {
  int maxSamples = 100'000;  // trajectory.samples
  int maxOrder = 6;          // highest energy order p a request may ask for
};

// Throws ApiError for bad input; the response holds only finite numbers.
// With `urdfCache`, inline URDF text is parsed once per distinct text (the HTTP server's cache).
nlohmann::json energy(const nlohmann::json& request, const model::ModelCatalog& catalog,
                      const EnergyLimits& limits = {}, UrdfCache* urdfCache = nullptr);

}  // namespace appell::api
