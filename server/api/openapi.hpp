// The OpenAPI 3 description of the HTTP API (GET /api/v1/openapi.json): data produced here,
// served by server/http. tests/http checks that its paths and methods are exactly the routes
// the server registers.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace appell::api {

// OpenAPI 3.0.3; `version` is the server's version (info.version). Every operation lists
// its status codes with the {"error": {...}} schema for the 4xx/5xx ones.
nlohmann::json openapiDocument(const std::string& version);

}  // namespace appell::api
