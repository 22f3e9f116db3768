// Named requests: the seed's experiment and its siblings. A request with "preset": ID
// starts from the preset's request; every other key of the request overrides it.
#pragma once

#include <nlohmann/json.hpp>

namespace appell::api {

// [{"id", "title", "description", "request"}]
nlohmann::json presetList();

// The request with its "preset" expanded (unchanged if it has none); ApiError 404
// (field /preset) for an unknown preset.
nlohmann::json expandPreset(const nlohmann::json& request);

}  // namespace appell::api
