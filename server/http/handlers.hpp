// The HTTP endpoints as plain functions: request parts in, a Reply out. They call server/api
// and hold no httplib type, so tests call them directly; server.cpp only wires them to routes.
#pragma once

#include <cstddef>
#include <exception>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "api/energy_request.hpp"
#include "api/errors.hpp"
#include "api/json_body.hpp"
#include "api/urdf_cache.hpp"
#include "model/catalog.hpp"

namespace appell::http {

// What one request may ask of the server. Defaults are the `appell serve` defaults.
struct Limits {
  std::size_t maxBodyBytes = 2 * 1024 * 1024;  // request body, bytes (413)
  int maxJsonDepth = api::kMaxJsonDepth;        // nested arrays/objects in a body (400)
  std::size_t maxUrdfBytes = 1024 * 1024;       // inline "urdf" text, bytes (413)
  int maxJoints = 64;                           // movable joints of the request's robot (422)
  api::EnergyLimits energy;                     // trajectory.samples <= 100,000; orders 0..6 (422)
  std::size_t urdfCacheEntries = 32;            // parsed inline URDFs kept, least recently used dropped
};

// One answer: status, body and its media type, extra headers.
// Energy responses longer than this (at most, by their bound) are streamed: sent in chunks as
// they are written, and no longer written once the client has gone.
inline constexpr std::size_t kStreamedAbove = std::size_t{1} << 20;

struct Reply {
  int status = 200;
  std::string contentType = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  // Instead of body, for long ones: appends the next piece of it, false once it is complete.
  std::function<bool(std::string&)> stream;
};

// What the handlers share: the catalogue (immutable), the limits and the URDF cache
// (thread-safe). One per server.
class Context {
 public:
  Context(const model::ModelCatalog& catalog, Limits limits)
      : catalog(catalog), limits(limits), urdfCache_(limits.urdfCacheEntries) {}
  const model::ModelCatalog& catalog;
  const Limits limits;
  api::UrdfCache& urdfCache() const { return urdfCache_; }

 private:
  mutable api::UrdfCache urdfCache_;
};

// Appell's version, from CMake's project(VERSION): the health document, the OpenAPI info,
// `appell --version`.
std::string version();

// GET /api/v1/health: {"status": "ok", "version"}.
Reply health();
// GET /api/v1/models: api::modelList.
Reply listModels(const Context& context);
// GET /api/v1/models/{id}: api::modelDocument (404 unknown_model).
Reply getModel(const Context& context, const std::string& id);

// A message about a robot's meshes as a client reads it: without the folders the server looked in
// ("; tried …" and the notes after it) and with only the file name of any other absolute path.
std::string withoutServerPaths(const std::string& message);
// GET /api/v1/models/{id}/meshes/{name}: model/gltf-binary with ETag and Cache-Control;
// 304 (no body) when `ifNoneMatch` (the If-None-Match header, "" if absent) matches.
Reply getMesh(const Context& context, const std::string& id, const std::string& name, const std::string& ifNoneMatch);
// POST /api/v1/energy: `contentType` is the Content-Type header ("" if absent), `body` the
// whole body. Checks the media type (415), the body (413, 400: see parseJsonBody), expands a
// preset, then refuses what only HTTP must refuse — a "model" that is not a bundled id (404;
// the CLI also reads .urdf paths, a server must not), an inline URDF above the limit (413),
// more joints than the limit (422) — and answers api::energyResponseText.
// clientGone: true once the client has closed its connection (the computation then stops).
// accept: the request's Accept header; CBOR (api::energyCbor) when it ranks application/cbor
// above application/json (by quality, then by naming it outright rather than by a wildcard).
Reply postEnergy(const Context& context, const std::string& contentType, const std::string& body,
                 const api::ClientGone& clientGone = {}, const std::string& accept = "");
// POST /api/v1/render: one pose as image/png (api::renderPng); the meshes that could not be
// read (their links drawn as their inertias' boxes) in kMissingMeshesHeader.
inline constexpr const char* kMissingMeshesHeader = "X-Appell-Missing-Meshes";
Reply postRender(const Context& context, const std::string& contentType, const std::string& body);
// GET /api/v1/presets: api::presetList.
// POST /api/v1/describe: the model document of URDF text, its visuals as geometry (api::urdfDocument).
Reply postDescribe(const Context& context, const std::string& contentType, const std::string& body);

Reply listPresets();
// GET /api/v1/openapi.json: api::openapiDocument.
Reply openapi();

// {"error": {...}} with the error's status.
Reply errorReply(const api::ApiError& error);
Reply errorReply(int status, const std::string& code, const std::string& message, const std::string& field = "");
// The answer for an exception that escaped a handler: an ApiError answers as itself;
// anything else is a bug: 500 "internal" with a fixed message, and `what` (if not null)
// receives the exception's text for the server's log, never for the client.
Reply replyForException(std::exception_ptr exception, std::string* what = nullptr);
// 413 payload_too_large for a request body above `limit` bytes.
Reply bodyTooLarge(std::size_t limit);

// True for "application/json" (parameters allowed; a charset must be UTF-8) and for an
// absent Content-Type, which is read as JSON.
bool isJsonContentType(const std::string& contentType);
// If-None-Match against a strong ETag: "*", or a comma-separated list (weak W/ tags compared
// by their opaque part, RFC 9110 §13.1.2).
bool etagMatches(const std::string& ifNoneMatch, const std::string& etag);

}  // namespace appell::http
