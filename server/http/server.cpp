#include "http/server.hpp"

#include <httplib.h>
#include <malloc.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <iostream>
#include <mutex>
#include <regex>
#include <semaphore>
#include <set>
#include <string_view>
#include <thread>

#include "http/connections.hpp"
#include "model/paths.hpp"

namespace appell::http {
namespace {

using httplib::Request;
using httplib::Response;
using Handled = httplib::Server::HandlerResponse;

// httplib 0.11.4 keeps the listening socket protected and listens with a backlog of 5;
// this subclass only exposes the socket so that bind() can raise the backlog.
class HttplibServer : public httplib::Server {
 public:
  int listeningSocket() const { return svr_sock_; }
  // A socket bound but never listened on is not closed by httplib.
  void closeUnusedSocket() {
    const socket_t sock = svr_sock_.exchange(INVALID_SOCKET);
    if (sock != INVALID_SOCKET) ::close(sock);
  }
};

// The start of the request this worker thread is serving, for the access log's milliseconds
// (set when the headers have been read: the pre-routing handler; httplib has no earlier hook).
thread_local std::chrono::steady_clock::time_point tRequestStart;
thread_local bool tRequestStartSet = false;
thread_local std::size_t tStreamedBytes = 0;  // of the streamed body being sent, for the access log

// The body is moved, not copied: an energy response can be tens of megabytes. A streamed one is
// written in pieces as httplib sends them, and stops when the client can no longer be written to.
void apply(Reply reply, Response& res) {
  res.status = reply.status;
  for (const auto& [key, value] : reply.headers) res.set_header(key.c_str(), value);
  if (reply.stream) {
    tStreamedBytes = 0;
    res.set_chunked_content_provider(
        reply.contentType, [stream = std::move(reply.stream), piece = std::string()](std::size_t, httplib::DataSink& sink) mutable {
          if (!sink.is_writable()) return false;  // the client has gone: write no more
          piece.clear();
          if (!stream(piece)) {
            sink.done();
            return true;
          }
          tStreamedBytes += piece.size();
          return sink.write(piece.data(), piece.size());
        });
    return;
  }
  if (!reply.body.empty() || !reply.contentType.empty()) {
    // What Response::set_content does, without its copy.
    res.body = std::move(reply.body);
    const auto types = res.headers.equal_range("Content-Type");
    res.headers.erase(types.first, types.second);
    res.set_header("Content-Type", reply.contentType.empty() ? "application/octet-stream" : reply.contentType);
  } else {
    res.body.clear();
  }
}

// A body httplib has not read stays on the connection; ask the client to close it rather
// than have the next request parsed from the middle of this one's body.
void closeIfBodyUnread(const Request& req, Response& res) {
  const std::string length = req.get_header_value("Content-Length");
  if ((!length.empty() && length != "0") || req.has_header("Transfer-Encoding")) res.set_header("Connection", "close");
}

std::string join(const std::vector<std::string>& items, const char* separator) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

// Paths from requests are percent-decoded and may hold anything: keep the log one line.
std::string printable(const std::string& text) {
  std::string out;
  for (const unsigned char c : text) {
    if (c >= 0x21 && c < 0x7F && c != '%') {
      out += static_cast<char>(c);
    } else {
      char hex[4];
      std::snprintf(hex, sizeof hex, "%%%02X", c);
      out += hex;
    }
  }
  return out;
}

// httplib 0.11.4 answers with brotli whenever Accept-Encoding mentions "br" (every browser),
// at brotli's default quality 11: 9 minutes for a 135 MB energy response on this machine, and
// seconds for a large ES module. Leaving only the other codings makes it use gzip. The
// Request httplib hands its handlers is its own non-const local, so changing it is defined.
// What keeps a request for a static file from being served, as a reply; nullopt if nothing.
// Only the page's own files are served: index.html, favicon.svg, css/, js/, and the modules it
// imports under /vendor/ (three's build and examples/jsm, uPlot's dist, cbor-x's decode.js; for
// recordings @mcap/core's ESM build with @foxglove/crc's and heap-js's, fzstd's ESM build, and the
// CommonJS dist files of @foxglove/rosmsg, @foxglove/rosmsg2-serialization, @foxglove/cdr and
// lz4js that js/commonjs.js loads) — not node_modules/,
// package files or dot files. A NUL in the path (%00) and more than one byte range are refused.
// What is wrong with a request's head, as a reply: more than 100 header lines or 64 KiB of
// them (431), a Content-Length that is not a decimal count of bytes, two of them, or one beside
// Transfer-Encoding (400).
std::optional<Reply> headerProblem(const Request& req) {
  constexpr std::size_t kMaxHeaders = 100, kMaxHeaderBytes = 64 * 1024;
  std::size_t bytes = 0, lines = 0;
  std::set<std::string_view> own;  // httplib adds one entry of each of these names, not the client
  for (const auto& [name, value] : req.headers) {
    if ((name == "REMOTE_ADDR" || name == "REMOTE_PORT" || name == "LOCAL_ADDR" || name == "LOCAL_PORT") && own.insert(name).second)
      continue;
    bytes += name.size() + value.size() + 4;
    ++lines;
  }
  if (lines > kMaxHeaders || bytes > kMaxHeaderBytes)
    return errorReply(431, "headers_too_large",
                      "the request has " + std::to_string(lines) + " header lines (" + std::to_string(bytes) +
                          " bytes); this server reads at most " + std::to_string(kMaxHeaders) + " lines and " +
                          std::to_string(kMaxHeaderBytes) + " bytes");
  // Two lengths, or a length beside chunks, are read differently by different servers (the
  // way requests are smuggled past a proxy): refused (RFC 9112 §6.3).
  if (req.get_header_value_count("Content-Length") > 1)
    return errorReply(400, "invalid_content_length", "the request has more than one Content-Length");
  if (req.has_header("Content-Length") && req.has_header("Transfer-Encoding"))
    return errorReply(400, "invalid_content_length", "the request has both Content-Length and Transfer-Encoding");
  if (req.has_header("Content-Length")) {
    const std::string value = req.get_header_value("Content-Length");
    if (value.empty() || value.size() > 18 || value.find_first_not_of("0123456789") != std::string::npos)
      return errorReply(400, "invalid_content_length", "Content-Length must be a decimal number of bytes, got \"" + value + "\"");
  }
  return std::nullopt;
}

// The page's modules from npm, their URL folder and theirs under node_modules/
// (staticRequestProblem says which of their files are served); the recording importer's
// (js/recording.js) load when a .mcap file is opened.
constexpr std::pair<const char*, const char*> kVendor[] = {
    {"/vendor/three/", "three/"},
    {"/vendor/uplot/", "uplot/dist/"},
    {"/vendor/cbor-x/", "cbor-x/"},
    {"/vendor/@mcap/core/", "@mcap/core/dist/esm/"},
    {"/vendor/@foxglove/crc/", "@foxglove/crc/dist/esm/src/"},
    {"/vendor/heap-js/", "heap-js/dist/"},
    {"/vendor/fzstd/", "fzstd/esm/"},
    {"/vendor/@foxglove/rosmsg/", "@foxglove/rosmsg/dist/"},
    {"/vendor/@foxglove/rosmsg2-serialization/", "@foxglove/rosmsg2-serialization/dist/"},
    {"/vendor/@foxglove/cdr/", "@foxglove/cdr/dist/"},
    {"/vendor/lz4js/", "lz4js/"}};

// Whether the file httplib would serve for a page path lies outside the web folder once
// symbolic links are resolved (a link in it to a file elsewhere): such a file is not served.
// httplib tries its mounts in the order they were made ("/" first, then the vendor folders),
// appends index.html to a path ending in '/', and serves the first regular file.
bool linksOutOfWebFolder(const std::string& webDirectory, const std::string& path) {
  namespace fs = std::filesystem;
  const std::string index = path.ends_with('/') ? "index.html" : "";
  std::vector<std::string> candidates = {webDirectory + path + index};
  for (const auto& [mount, folder] : kVendor)
    if (path.rfind(mount, 0) == 0)
      candidates.push_back(webDirectory + "/node_modules/" + folder + path.substr(std::string_view(mount).size()) + index);
  std::error_code ec;
  const fs::path root = fs::canonical(webDirectory, ec);
  if (root.empty()) return false;
  for (const std::string& candidate : candidates) {
    const fs::path real = fs::canonical(candidate, ec);
    if (real.empty() || !fs::is_regular_file(real, ec)) continue;
    return !model::isInsideFolder(real, root);
  }
  return false;  // no such file: httplib's 404
}

std::optional<Reply> staticRequestProblem(const Request& req) {
  const std::string& path = req.path;
  if (path.find('\0') != std::string::npos) return errorReply(400, "invalid_path", "the path holds a NUL byte");
  if (path.find("/.") != std::string::npos) return errorReply(404, "not_found", "no file " + path);
  static const char* const kServed[] = {"/css/", "/js/", "/vendor/three/build/", "/vendor/three/examples/jsm/", "/vendor/uplot/",
                                        "/vendor/@mcap/core/", "/vendor/@foxglove/crc/", "/vendor/heap-js/", "/vendor/fzstd/",
                                        "/vendor/@foxglove/rosmsg/", "/vendor/@foxglove/rosmsg2-serialization/",
                                        "/vendor/@foxglove/cdr/"};
  static const char* const kServedFiles[] = {"/", "/index.html", "/favicon.svg", "/vendor/cbor-x/decode.js",
                                             "/vendor/lz4js/lz4.js", "/vendor/lz4js/util.js", "/vendor/lz4js/xxh32.js"};
  bool served = false;
  for (const char* file : kServedFiles) served = served || path == file;
  for (const char* prefix : kServed) served = served || path.rfind(prefix, 0) == 0;
  if (!served) return errorReply(404, "not_found", "no file " + path);
  if (req.get_header_value("Range").find(',') != std::string::npos)
    return errorReply(416, "range_not_satisfiable", "at most one byte range is served");
  return std::nullopt;
}

void dropBrotli(const Request& constRequest) {
  auto& headers = const_cast<Request&>(constRequest).headers;
  const auto found = headers.find("Accept-Encoding");
  if (found == headers.end() || found->second.find("br") == std::string::npos) return;
  std::string kept;
  std::size_t start = 0;
  const std::string& value = found->second;
  while (start <= value.size()) {
    std::size_t end = value.find(',', start);
    if (end == std::string::npos) end = value.size();
    const std::string token = value.substr(start, end - start);
    if (token.find("br") == std::string::npos && token.find_first_not_of(" \t") != std::string::npos)
      kept += (kept.empty() ? "" : ",") + token;
    start = end + 1;
  }
  headers.erase("Accept-Encoding");
  if (!kept.empty()) headers.emplace("Accept-Encoding", kept);
}

// httplib gzips at zlib's default level, about 17 MB/s on series text: 0.8 s for the seed's
// 13 MB energy response, which takes 40 ms to compute. Bodies above 1 MiB go uncompressed:
// over any link faster than about 100 Mbit/s they arrive sooner so ("precision" and
// "outputs" make a response smaller). Like dropBrotli, this edits httplib's own Request.
constexpr std::size_t kLargestCompressedBody = std::size_t{1} << 20;
void sendUncompressedIfLarge(const Request& req, const Response& res) {
  if (res.body.size() > kLargestCompressedBody || res.is_chunked_content_provider_)
    const_cast<Request&>(req).headers.erase("Accept-Encoding");
}

// The error document for a status httplib chose itself (no route, malformed request, …).
Reply statusReply(int status, const Request& req, const Limits& limits) {
  switch (status) {
    case 400: return errorReply(400, "bad_request", "the HTTP request is malformed");
    case 404: return errorReply(404, "not_found", "nothing at " + req.path);
    case 413: return bodyTooLarge(limits.maxBodyBytes);
    case 414: return errorReply(414, "uri_too_long", "the request line is too long");
    case 416: return errorReply(416, "range_not_satisfiable", "the Range header cannot be satisfied");
    case 500: return errorReply(500, "internal", "internal server error");
    default: return errorReply(status, "http_" + std::to_string(status), "HTTP status " + std::to_string(status));
  }
}

}  // namespace

int defaultThreadCount() { return std::max(16, 4 * static_cast<int>(std::thread::hardware_concurrency())); }

struct Server::Impl {
  Impl(const model::ModelCatalog& catalog, ServerOptions opts) : options(std::move(opts)), context(catalog, options.limits) {}

  ServerOptions options;
  Context context;
  HttplibServer server;
  std::vector<RouteSpec> routes;
  std::vector<std::regex> patterns;  // one per route
  bool web = false;

  std::unique_ptr<ConnectionWatchdog> watchdog;  // made when the port is bound
  std::unique_ptr<std::counting_semaphore<4096>> computing;  // ServerOptions::threads slots

  std::mutex lifecycle;
  bool stopRequested = false, listenCalled = false;
  std::atomic<bool> listenReturned{false};

  // Memory back to the system once the server is idle: requests keep their freed memory while
  // they come (api::retainFreedMemory), and 2 s after the last one is answered it is trimmed (malloc_trim).
  std::atomic<std::int64_t> lastActivity{0};  // steady clock, ms
  std::mutex trimMutex;
  std::condition_variable trimWake;
  bool trimStop = false;
  std::thread trimmer;

  static std::int64_t nowMs() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
  void touch() { lastActivity.store(nowMs(), std::memory_order_relaxed); }
  void startTrimmer() {
    trimmer = std::thread([this] {
      constexpr std::int64_t kIdleMs = 2000;
      std::int64_t trimmedAfter = -1;  // the activity the last trim followed
      std::unique_lock lock(trimMutex);
      while (!trimWake.wait_for(lock, std::chrono::milliseconds(500), [this] { return trimStop; })) {
        const std::int64_t last = lastActivity.load(std::memory_order_relaxed);
        if (last != trimmedAfter && nowMs() - last > kIdleMs) {
          malloc_trim(0);
          trimmedAfter = last;
        }
      }
    });
  }
  void stopTrimmer() {
    {
      std::lock_guard lock(trimMutex);
      trimStop = true;
    }
    trimWake.notify_all();
    if (trimmer.joinable()) trimmer.join();
  }

  void logError(const std::string& line) const {
    if (options.errorLog) options.errorLog(line);
    else std::cerr << line + "\n" << std::flush;
  }

  // Methods the API routes matching `path` accept: empty when no route matches.
  std::vector<std::string> allowedMethods(const std::string& path) const {
    std::vector<std::string> methods;
    for (std::size_t i = 0; i < routes.size(); ++i) {
      if (!std::regex_match(path, patterns[i])) continue;
      if (std::find(methods.begin(), methods.end(), routes[i].method) == methods.end()) methods.push_back(routes[i].method);
      if (routes[i].method == "GET" && std::find(methods.begin(), methods.end(), "HEAD") == methods.end()) methods.push_back("HEAD");
    }
    if (!methods.empty()) methods.push_back("OPTIONS");
    return methods;
  }

  void add(const std::string& method, const std::string& path, const std::string& pattern) {
    routes.push_back({method, path, pattern});
    patterns.emplace_back(pattern);
  }

  void get(const std::string& path, const std::string& pattern, std::function<Reply(const Request&)> handler) {
    add("GET", path, pattern);
    server.Get(pattern, [handler = std::move(handler)](const Request& req, Response& res) {
      apply(handler(req), res);
      sendUncompressedIfLarge(req, res);
    });
  }

  // A body above the limit is read and dropped up to this many times the limit (see below).
  static constexpr std::uint64_t kDrainFactor = 16;

  // The POST routes (energy, render) read their own body: the limit then holds for chunked bodies too (httplib
  // 0.11.4 checks its payload limit against Content-Length only), a wrong media type is refused
  // before the body is read, and httplib's 8 KiB cap on form-encoded bodies never applies.
  // (context, Content-Type, body, whether the client has gone, Accept)
  using PostHandler = std::function<Reply(const Context&, const std::string&, const std::string&, const api::ClientGone&,
                                          const std::string&)>;
  void postJsonRoute(const std::string& pattern, const PostHandler& handle) {
    add("POST", pattern, pattern);
    server.Post(pattern, [this, handle](const Request& req, Response& res, const httplib::ContentReader& reader) {
      const std::string contentType = req.get_header_value("Content-Type");
      const std::size_t limit = context.limits.maxBodyBytes;
      if (!isJsonContentType(contentType)) {
        apply(handle(context, contentType, "", {}, ""), res);
        return closeIfBodyUnread(req, res);
      }
      // A body above the limit is still read and dropped up to kDrainFactor × the limit: a
      // client that sends its whole body before reading (most do) then gets the 413 instead of
      // a connection reset. Beyond that the server answers at once and lets the client go.
      const std::uint64_t drainLimit = std::uint64_t(limit) * kDrainFactor;
      if (req.has_header("Content-Length") && req.get_header_value<std::uint64_t>("Content-Length") > drainLimit) {
        apply(bodyTooLarge(limit), res);
        return closeIfBodyUnread(req, res);
      }
      std::string body;
      std::uint64_t received = 0;
      // Without Content-Length or Transfer-Encoding a request has no body (RFC 9112 §6.3); httplib
      // would read one until the client closes.
      const bool bodyless = !req.has_header("Content-Length") && !req.has_header("Transfer-Encoding");
      const bool read = bodyless || reader([&](const char* data, std::size_t length) {
        received += length;
        if (received <= limit) body.append(data, length);
        return received <= drainLimit;
      });
      // (httplib sets 413 itself, after draining, when Content-Length is above its payload limit.)
      if (received > limit || res.status == 413) {
        apply(bodyTooLarge(limit), res);
        return res.set_header("Connection", "close");
      }
      if (!read) {
        apply(errorReply(400, "unreadable_body",
                         "the request body could not be read (it stalled past the read timeout, or its chunked or "
                         "compressed encoding is broken)"),
              res);
        return res.set_header("Connection", "close");
      }
      if (watchdog) watchdog->answering(req.remote_addr, req.remote_port);
      // A compute slot, held until the reply is written: a streamed one keeps its series meanwhile.
      // Its end is activity too: the trim waits for 2 s after the last reply, not the last request.
      computing->acquire();
      const std::shared_ptr<void> slot(nullptr, [this](void*) {
        computing->release();
        touch();
      });
      const api::ClientGone clientGone = [this, address = req.remote_addr, port = req.remote_port] {
        return watchdog && watchdog->hasLeft(address, port);
      };
      Reply reply = handle(context, contentType, body, clientGone, req.get_header_value("Accept"));
      if (reply.stream && req.version == "HTTP/1.0") {  // no chunks for HTTP/1.0: the body whole
        while (reply.stream(reply.body)) {
        }
        reply.stream = nullptr;
      }
      if (reply.stream) reply.stream = [slot, piece = std::move(reply.stream)](std::string& out) { return piece(out); };
      apply(std::move(reply), res);
      sendUncompressedIfLarge(req, res);
    });
  }

  void registerRoutes() {
    get("/api/v1/health", "/api/v1/health", [](const Request&) { return health(); });
    get("/api/v1/models", "/api/v1/models", [this](const Request&) { return listModels(context); });
    get("/api/v1/models/{id}", "/api/v1/models/([^/]+)",
        [this](const Request& req) { return getModel(context, req.matches[1]); });
    get("/api/v1/models/{id}/meshes/{name}", "/api/v1/models/([^/]+)/meshes/(.+)", [this](const Request& req) {
      return getMesh(context, req.matches[1], req.matches[2], req.get_header_value("If-None-Match"));
    });
    postJsonRoute("/api/v1/energy", postEnergy);
    postJsonRoute("/api/v1/render", [](const Context& c, const std::string& type, const std::string& body,
                                       const api::ClientGone&, const std::string&) { return postRender(c, type, body); });
    postJsonRoute("/api/v1/describe", [](const Context& c, const std::string& type, const std::string& body,
                                         const api::ClientGone&, const std::string&) { return postDescribe(c, type, body); });
    get("/api/v1/presets", "/api/v1/presets", [](const Request&) { return listPresets(); });
    get("/api/v1/openapi.json", "/api/v1/openapi\\.json", [](const Request&) { return openapi(); });
  }

  // Before httplib routes (and before it reads a body): 404 for unknown API paths, 405 with
  // Allow for a known path with another method, OPTIONS (and the CORS preflight) for all.
  Handled preRoute(const Request& req, Response& res) {
    tRequestStart = std::chrono::steady_clock::now();
    touch();
    tRequestStartSet = true;
    if (watchdog && req.method != "POST") watchdog->answering(req.remote_addr, req.remote_port);  // POST: once its body is read
    dropBrotli(req);
    const bool api = req.path == "/api" || req.path.rfind("/api/", 0) == 0;
    // Byte ranges are for the page's files: an API reply is whole (httplib would otherwise cut
    // a 200 into the range).
    if (api) const_cast<Request&>(req).ranges.clear();
    if (const std::optional<Reply> problem = headerProblem(req)) {
      const_cast<Request&>(req).ranges.clear();  // an error document is whole
      apply(*problem, res);
      res.set_header("Connection", "close");
      return Handled::Handled;
    }
    if (api && req.path.find('\0') != std::string::npos) {  // %00: an id or a mesh name cannot hold one
      apply(errorReply(400, "invalid_path", "the path holds a NUL byte"), res);
      closeIfBodyUnread(req, res);
      return Handled::Handled;
    }
    if (api) res.set_header("Accept-Ranges", "none");  // an API reply is sent whole (httplib's HEAD would say "bytes")
    if (!api && (req.method == "GET" || req.method == "HEAD")) {
      std::optional<Reply> problem = staticRequestProblem(req);
      if (!problem && linksOutOfWebFolder(options.webDirectory, req.path))
        problem = errorReply(404, "not_found", "no file " + req.path);
      if (problem) {
        const_cast<Request&>(req).ranges.clear();  // else httplib would cut the error document into the ranges
        apply(*problem, res);
        return Handled::Handled;
      }
    }
    const std::vector<std::string> allowed = api ? allowedMethods(req.path) : std::vector<std::string>{"GET", "HEAD", "OPTIONS"};
    if (allowed.empty()) {
      apply(errorReply(404, "not_found", "no API route " + req.path + " (see /api/v1/openapi.json)"), res);
      closeIfBodyUnread(req, res);
      return Handled::Handled;
    }
    if (req.method == "OPTIONS") {
      res.status = 204;
      res.set_header("Allow", join(allowed, ", "));
      if (!options.corsOrigin.empty()) {
        res.set_header("Access-Control-Allow-Methods", join(allowed, ", "));
        res.set_header("Access-Control-Allow-Headers", "Content-Type, If-None-Match");
        res.set_header("Access-Control-Max-Age", "600");
      }
      closeIfBodyUnread(req, res);
      return Handled::Handled;
    }
    if (std::find(allowed.begin(), allowed.end(), req.method) == allowed.end()) {
      apply(errorReply(405, "method_not_allowed", req.method + " is not allowed on " + req.path + "; allowed: " + join(allowed, ", ")), res);
      res.set_header("Allow", join(allowed, ", "));
      closeIfBodyUnread(req, res);
      return Handled::Handled;
    }
    return Handled::Unhandled;
  }

  void configure() {
    computing = std::make_unique<std::counting_semaphore<4096>>(std::clamp(options.threads, 1, 4096));
    const int connections = std::max(1, options.maxConnections);
    server.new_task_queue = [connections] { return new ConnectionThreads(connections); };
    // httplib's default sets SO_REUSEPORT, which lets a second server bind a port in use.
    server.set_socket_options([](socket_t sock) {
      int yes = 1;
      setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    server.set_tcp_nodelay(true);
    const auto usec = [](std::chrono::milliseconds t) { return std::pair<time_t, time_t>(t.count() / 1000, (t.count() % 1000) * 1000); };
    server.set_read_timeout(usec(options.readTimeout).first, usec(options.readTimeout).second);
    server.set_write_timeout(usec(options.writeTimeout).first, usec(options.writeTimeout).second);
    server.set_keep_alive_timeout(options.keepAliveSeconds);
    server.set_keep_alive_max_count(std::max<std::size_t>(1, options.keepAliveMaxRequests));
    server.set_payload_max_length(options.limits.maxBodyBytes);

    httplib::Headers defaults = {{"X-Content-Type-Options", "nosniff"}, {"Vary", "Accept-Encoding"}};
    if (!options.corsOrigin.empty()) {
      defaults.emplace("Access-Control-Allow-Origin", options.corsOrigin);
      defaults.emplace("Access-Control-Expose-Headers", std::string("ETag, ") + kMissingMeshesHeader);
      if (options.corsOrigin != "*") defaults.emplace("Vary", "Origin");  // a second Vary line: lists combine
    }
    server.set_default_headers(defaults);

    for (const char* ext : {"js", "mjs"}) server.set_file_extension_and_mimetype_mapping(ext, "text/javascript");
    server.set_file_extension_and_mimetype_mapping("json", "application/json");
    server.set_file_extension_and_mimetype_mapping("map", "application/json");
    server.set_file_extension_and_mimetype_mapping("glb", "model/gltf-binary");
    server.set_file_extension_and_mimetype_mapping("wasm", "application/wasm");
    std::error_code ec;
    if (!options.webDirectory.empty() && std::filesystem::is_directory(options.webDirectory, ec))
    {
      web = server.set_mount_point("/", options.webDirectory, {{"Cache-Control", "no-cache"}});
      for (const auto& [mount, folder] : kVendor)
        server.set_mount_point(mount, options.webDirectory + "/node_modules/" + folder, {{"Cache-Control", "no-cache"}});
    }

    server.set_pre_routing_handler([this](const Request& req, Response& res) { return preRoute(req, res); });
    // "Expect: 100-continue" (curl sends it for large bodies): refuse a wrong media type or a
    // body above the limit before the client sends it.
    server.set_expect_100_continue_handler([this](const Request& req, Response& res) {
      if (req.method != "POST" || (req.path != "/api/v1/energy" && req.path != "/api/v1/render")) return 100;
      const std::string contentType = req.get_header_value("Content-Type");
      const std::size_t limit = context.limits.maxBodyBytes;
      if (!isJsonContentType(contentType)) apply(postEnergy(context, contentType, ""), res);
      else if (req.get_header_value<std::uint64_t>("Content-Length") > limit) apply(bodyTooLarge(limit), res);
      else return 100;
      res.set_header("Connection", "close");
      return res.status;
    });
    registerRoutes();
    // Called for every status >= 400 before it is written: fill in the error document when
    // httplib set the status itself (no route, malformed request, payload limit).
    server.set_error_handler(httplib::Server::HandlerWithResponse([this](const Request& req, Response& res) {
      if (res.body.empty()) apply(statusReply(res.status, req, context.limits), res);
      return Handled::Handled;
    }));
    server.set_exception_handler([this](const Request& req, Response& res, std::exception_ptr exception) {
      std::string what;
      const Reply reply = replyForException(exception, &what);
      if (!what.empty()) logError("appell: internal error on " + req.method + " " + printable(req.path) + ": " + what);
      apply(reply, res);
    });
    server.set_logger([this](const Request& req, const Response& res) {
      touch();
      if (watchdog) watchdog->answered(req.remote_addr, req.remote_port);
      double ms = 0;
      if (tRequestStartSet)
        ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tRequestStart).count();
      tRequestStartSet = false;
      if (!options.accessLog) return;
      char line[160];
      const std::size_t bytes = res.body.empty() ? std::exchange(tStreamedBytes, 0) : res.body.size();
      std::snprintf(line, sizeof line, " %d %zu B %.1f ms", res.status, bytes, ms);
      options.accessLog("appell: " + (req.remote_addr.empty() ? "-" : req.remote_addr) + " " +
                        (req.method.empty() ? "-" : req.method) + " " + (req.path.empty() ? "-" : printable(req.path)) + line);
    });
  }
};

Server::Server(const model::ModelCatalog& catalog, ServerOptions options)
    : impl_(std::make_unique<Impl>(catalog, std::move(options))) {
  impl_->configure();
}

Server::~Server() {
  stop();
  if (!impl_->listenCalled) impl_->server.closeUnusedSocket();
}

int Server::bind(const std::string& host, int port) {
  errno = 0;
  const int bound = port == 0 ? impl_->server.bind_to_any_port(host) : (impl_->server.bind_to_port(host, port) ? port : -1);
  if (bound < 0) {
    const int error = errno;
    bindError_ = error != 0 ? std::strerror(error) : "the address cannot be bound";
    return -1;
  }
  ::listen(impl_->server.listeningSocket(), SOMAXCONN);  // raise httplib's backlog of 5
  impl_->watchdog = std::make_unique<ConnectionWatchdog>(bound, impl_->options.requestDeadline,
                                                         impl_->options.maxConnectionsPerClient);
  return bound;
}

bool Server::listen() {
  {
    std::lock_guard lock(impl_->lifecycle);
    if (impl_->stopRequested) return true;
    impl_->listenCalled = true;
  }
  impl_->touch();
  impl_->startTrimmer();
  const bool ok = impl_->server.listen_after_bind();
  impl_->listenReturned = true;
  impl_->stopTrimmer();
  return ok;
}

void Server::stop() {
  {
    std::lock_guard lock(impl_->lifecycle);
    if (impl_->stopRequested) return;
    impl_->stopRequested = true;
    if (!impl_->listenCalled) return;
  }
  // httplib's stop() does nothing before the accept loop runs: wait for it.
  while (!impl_->server.is_running() && !impl_->listenReturned) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  // Slow clients must not hold the stop up: close every connection that waits for a request.
  // The answers in flight are finished first (httplib would cut a streamed one), for up to
  // the request deadline.
  if (impl_->watchdog) {
    impl_->watchdog->closeIdle();
    const auto until = std::chrono::steady_clock::now() + impl_->options.requestDeadline;
    while (impl_->watchdog->answeringNow() > 0 && std::chrono::steady_clock::now() < until && !impl_->listenReturned)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!impl_->listenReturned) impl_->server.stop();
}

bool Server::isRunning() const { return impl_->server.is_running(); }
bool Server::servesWeb() const { return impl_->web; }
const std::vector<RouteSpec>& Server::routes() const { return impl_->routes; }
const Context& Server::context() const { return impl_->context; }

}  // namespace appell::http
