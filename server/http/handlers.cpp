#include "http/handlers.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "api/mesh_document.hpp"
#include "api/model_document.hpp"
#include "api/model_source.hpp"
#include "api/openapi.hpp"
#include "api/presets.hpp"
#include "api/render_request.hpp"
#include "api/json_body.hpp"


namespace appell::http {
namespace {

using nlohmann::json;


Reply jsonReply(const json& value, int status = 200) { return {status, "application/json", api::jsonText(value), {}, nullptr}; }

std::string trim(std::string s) {
  const auto notSpace = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), notSpace));
  s.erase(std::find_if(s.rbegin(), s.rend(), notSpace).base(), s.end());
  return s;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// How an Accept header ranks `type` (RFC 9110 §12.5.1): the q of the most specific media range
// that matches it (type/subtype, then type/*, then */*), with that specificity (2, 1, 0), so
// that of equal qualities the one named outright wins; q 0 and specificity −1 if none matches.
// A q that does not read as a number in [0, 1] counts as 1.
std::pair<double, int> acceptRank(const std::string& accept, std::string_view type) {
  const auto trimmed = [](std::string_view v) {
    while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) v.remove_prefix(1);
    while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
    return v;
  };
  const std::string_view major = type.substr(0, type.find('/'));
  std::pair<double, int> rank = {0.0, -1};
  const std::string text = lower(accept);
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    std::string_view part = std::string_view(text).substr(start, end - start);
    start = end + 1;
    const std::string_view range = trimmed(part.substr(0, part.find(';')));
    const int level = range == type                                                                              ? 2
                      : range.size() == major.size() + 2 && range.starts_with(major) && range.ends_with("/*") ? 1
                      : range == "*/*"                                                                        ? 0
                                                                                                              : -1;
    if (level <= rank.second) continue;
    double q = 1;
    for (std::size_t semicolon = part.find(';'); semicolon != std::string_view::npos;) {
      part.remove_prefix(semicolon + 1);
      semicolon = part.find(';');
      const std::string_view parameter = trimmed(part.substr(0, semicolon));
      if (!parameter.starts_with("q=")) continue;
      const std::string value(parameter.substr(2));
      char* rest = nullptr;
      const double x = std::strtod(value.c_str(), &rest);
      if (rest != value.c_str() && *rest == '\0' && x >= 0 && x <= 1) q = x;
    }
    rank = {q, level};
  }
  return rank;
}

std::string bundledIds(const model::ModelCatalog& catalog) {
  std::string known;
  for (const auto& entry : catalog.entries()) known += (known.empty() ? "" : ", ") + entry.id;
  return known;
}

[[noreturn]] void tooManyJoints(const std::string& field, int joints, int limit) {
  throw api::ApiError(422, "too_many_joints", field,
                      "the robot has " + std::to_string(joints) + " movable joints; this server accepts at most " +
                          std::to_string(limit));
}

// What HTTP refuses before api::energy runs: robots named by path, URDFs and models above the limits.
void checkRobot(const Context& context, const json& request) {
  const auto model = request.find("model");
  const auto urdf = request.find("urdf");
  if (model != request.end() && urdf == request.end() && model->is_string()) {
    const std::string& id = model->get_ref<const std::string&>();
    const model::CatalogEntry* entry = context.catalog.find(id);
    if (entry == nullptr)
      throw api::ApiError(404, "unknown_model", "/model",
                          "no bundled model \"" + id + "\" (bundled: " + bundledIds(context.catalog) +
                              "); over HTTP \"model\" names a bundled model, send any other robot as URDF text in \"urdf\"");
    if (entry->dof > context.limits.maxJoints) tooManyJoints("/model", entry->dof, context.limits.maxJoints);
  }
  if (urdf != request.end() && model == request.end() && urdf->is_string()) {
    const std::string& text = urdf->get_ref<const std::string&>();
    if (text.size() > context.limits.maxUrdfBytes)
      throw api::ApiError(413, "payload_too_large", "/urdf",
                          "the URDF text has " + std::to_string(text.size()) + " bytes; this server accepts at most " +
                              std::to_string(context.limits.maxUrdfBytes));
    const auto parsed = context.urdfCache().model(text, api::readLoadOptions(request), "/urdf");
    if (parsed->nq > context.limits.maxJoints) tooManyJoints("/urdf", parsed->nq, context.limits.maxJoints);
  }
}

}  // namespace

std::string version() { return APPELL_VERSION; }

Reply errorReply(const api::ApiError& error) { return jsonReply(api::errorBody(error), error.status); }

Reply errorReply(int status, const std::string& code, const std::string& message, const std::string& field) {
  return errorReply(api::ApiError(status, code, field, message));
}

Reply replyForException(std::exception_ptr exception, std::string* what) {
  try {
    std::rethrow_exception(exception);
  } catch (const api::ApiError& e) {
    return errorReply(e);
  } catch (const std::exception& e) {
    if (what != nullptr) *what = e.what();
  } catch (...) {
    if (what != nullptr) *what = "an exception that is not a std::exception";
  }
  return errorReply(500, "internal", "internal server error");
}

Reply bodyTooLarge(std::size_t limit) {
  return errorReply(413, "payload_too_large", "the request body is larger than " + std::to_string(limit) + " bytes, this server's limit");
}

Reply health() { return jsonReply({{"status", "ok"}, {"version", version()}}); }

Reply listModels(const Context& context) { return jsonReply(api::modelList(context.catalog)); }

// (Where the server looked is its own layout: a request's own URDF gets "no such file in the
// packages this server serves".)
std::string withoutServerPaths(const std::string& message) {
  std::string text = message;
  if (const auto tried = text.find("; tried "); tried != std::string::npos && text.compare(tried + 8, 7, "nothing") != 0)
    text = text.substr(0, tried) + " in the folders this server was given";
  std::string out;
  out.reserve(text.size());
  const auto ends = [](char c) { return std::isspace(static_cast<unsigned char>(c)) || std::strchr(",;\"')", c) != nullptr; };
  for (std::size_t i = 0; i < text.size();) {
    const bool starts = i == 0 || std::isspace(static_cast<unsigned char>(text[i - 1])) || std::strchr("(\"'", text[i - 1]) != nullptr;
    const std::size_t path = text.compare(i, 8, "file:///") == 0             ? i + 7
                             : text.compare(i, 17, "file://localhost/") == 0 ? i + 16
                                                                             : i;
    if (!starts || text[path] != '/') {
      out += text[i++];
      continue;
    }
    std::size_t end = path;
    while (end < text.size() && !ends(text[end]) && !(text[end] == ':' && (end + 1 == text.size() || text[end + 1] == ' '))) ++end;
    const std::size_t name = text.rfind('/', end - 1) + 1;
    out += text.substr(i, path - i) + (name > path + 1 ? "…/" : "/") + text.substr(name, end - name);
    i = end;
  }
  return out;
}

Reply getModel(const Context& context, const std::string& id) {
  try {
    json document = api::modelDocument(context.catalog, id);
    for (json& error : document["visual_errors"]) error = withoutServerPaths(error.get<std::string>());
    return jsonReply(document);
  } catch (const api::ApiError& e) {
    return errorReply(e);
  }
}

Reply getMesh(const Context& context, const std::string& id, const std::string& name, const std::string& ifNoneMatch) {
  try {
    const auto& glb = api::meshGlb(context.catalog, id, name);
    Reply reply;
    reply.headers = {{"ETag", glb.etag}, {"Cache-Control", "public, max-age=3600"}};
    if (!ifNoneMatch.empty() && etagMatches(ifNoneMatch, glb.etag)) {
      reply.status = 304;
      reply.contentType.clear();
      return reply;
    }
    reply.contentType = "model/gltf-binary";
    reply.body = glb.bytes;
    return reply;
  } catch (const api::ApiError& e) {
    return errorReply(e);
  }
}

namespace {

// A POST body as a request object: JSON media type, size, nesting depth, `check` on it as sent,
// presets expanded, the robot checked against the server's limits.
json readPostedRequest(const Context& context, const std::string& contentType, const std::string& body,
                       void (*check)(const json&) = nullptr) {
  if (!isJsonContentType(contentType))
    throw api::ApiError(415, "unsupported_media_type", "",
                        "expected Content-Type: application/json (UTF-8), got \"" + contentType +
                            "\"; with curl: -H 'Content-Type: application/json' --data-binary @request.json");
  json request = api::parseJsonBody(body, context.limits.maxJsonDepth);
  if (!request.is_object()) throw api::ApiError(400, "invalid_field", "/", std::string("expected an object, got ") + request.type_name());
  if (check != nullptr) check(request);
  if (request.contains("preset")) request = api::expandPreset(request);  // once: the api reads the result as it is
  checkRobot(context, request);
  return request;
}

}  // namespace

Reply postEnergy(const Context& context, const std::string& contentType, const std::string& body,
                 const api::ClientGone& clientGone, const std::string& accept) {
  try {
    if (body.size() > context.limits.maxBodyBytes) return bodyTooLarge(context.limits.maxBodyBytes);
    const json request = readPostedRequest(context, contentType, body);
    const auto evaluation = std::make_shared<const api::EnergyEvaluation>(
        api::evaluateEnergy(api::readEnergyRequest(request, context.catalog, context.limits.energy, &context.urdfCache()),
                            clientGone));
    const std::vector<std::pair<std::string, std::string>> vary = {{"Vary", "Accept"}};  // JSON or CBOR by Accept
    // CBOR when it is ranked above JSON (JSON on a tie, as for */*); q 0 is never chosen.
    const auto cbor = acceptRank(accept, "application/cbor"), jsonRank = acceptRank(accept, "application/json");
    if (cbor.first > 0 && cbor > jsonRank) {
      return {200, "application/cbor", api::energyCbor(*evaluation, context.limits.energy.maxResponseBytes), vary, nullptr};
    }
    const auto text = std::make_shared<api::EnergyTextStream>(evaluation);
    Reply reply{200, "application/json", "", vary, nullptr};
    if (text->bound() > kStreamedAbove) {  // sent as it is written: the text is never whole in memory
      reply.stream = [text](std::string& out) { return text->next(out); };
      return reply;
    }
    while (text->next(reply.body)) {
    }
    return reply;
  } catch (const api::ApiError& e) {
    return errorReply(e);
  }
}

Reply postRender(const Context& context, const std::string& contentType, const std::string& body) {
  try {
    if (body.size() > context.limits.maxBodyBytes) return bodyTooLarge(context.limits.maxBodyBytes);
    const json request = readPostedRequest(context, contentType, body, api::refuseKeysOfAMove);
    api::RenderedPng rendered = api::renderPng(request, context.catalog);
    Reply reply{200, "image/png", std::move(rendered.png), {}, nullptr};
    // A PNG has no room for warnings: the meshes not drawn go in a header, as a JSON array of
    // messages (ASCII, escaped), only when there are any, and within 2 KiB (proxies refuse
    // long heads: nginx's buffer is 4 KiB): the last entry then counts the rest.
    if (!rendered.missingMeshes.empty()) {
      json messages = json::array();
      std::size_t bytes = 0, shown = 0;
      for (const std::string& missing : rendered.missingMeshes) {
        const std::string m = withoutServerPaths(missing);
        const std::size_t size = json(m).dump(-1, ' ', true).size() + 1;
        if (bytes + size > 1900) break;
        messages.push_back(m);
        bytes += size;
        ++shown;
      }
      if (shown < rendered.missingMeshes.size())
        messages.push_back("... and " + std::to_string(rendered.missingMeshes.size() - shown) + " more");
      reply.headers.emplace_back(kMissingMeshesHeader, messages.dump(-1, ' ', true));
    }
    return reply;
  } catch (const api::ApiError& e) {
    return errorReply(e);
  }
}

Reply postDescribe(const Context& context, const std::string& contentType, const std::string& body) {
  try {
    if (body.size() > context.limits.maxBodyBytes) return bodyTooLarge(context.limits.maxBodyBytes);
    const json request = readPostedRequest(context, contentType, body);
    if (!request.contains("urdf")) throw api::ApiError(400, "missing_field", "/urdf", "expected the robot as URDF text in \"urdf\"");
    return jsonReply(api::urdfDocument(request, &context.urdfCache()));
  } catch (const api::ApiError& e) {
    return errorReply(e);
  }
}

Reply listPresets() { return jsonReply(api::presetList()); }

Reply openapi() {
  static const std::string document = api::jsonText(api::openapiDocument(version()));
  return {200, "application/json", document, {}, nullptr};
}

bool isJsonContentType(const std::string& contentType) {
  const std::string value = lower(contentType);
  if (trim(value).empty()) return true;
  std::size_t start = 0;
  std::vector<std::string> parts;
  for (std::size_t end; (end = value.find(';', start)) != std::string::npos; start = end + 1)
    parts.push_back(trim(value.substr(start, end - start)));
  parts.push_back(trim(value.substr(start)));
  if (parts[0] != "application/json") return false;
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::size_t eq = parts[i].find('=');
    if (eq == std::string::npos || trim(parts[i].substr(0, eq)) != "charset") continue;
    std::string charset = trim(parts[i].substr(eq + 1));
    if (charset.size() >= 2 && charset.front() == '"' && charset.back() == '"') charset = charset.substr(1, charset.size() - 2);
    if (charset != "utf-8" && charset != "utf8") return false;
  }
  return true;
}

bool etagMatches(const std::string& ifNoneMatch, const std::string& etag) {
  const auto opaque = [](std::string tag) {
    tag = trim(tag);
    if (tag.rfind("W/", 0) == 0) tag = tag.substr(2);
    return tag;
  };
  if (trim(ifNoneMatch) == "*") return true;
  std::size_t start = 0;
  while (start <= ifNoneMatch.size()) {
    std::size_t end = ifNoneMatch.find(',', start);
    if (end == std::string::npos) end = ifNoneMatch.size();
    if (opaque(ifNoneMatch.substr(start, end - start)) == opaque(etag)) return true;
    start = end + 1;
  }
  return false;
}

}  // namespace appell::http
