// The HTTP server: cpp-httplib wiring only. Routes call the plain functions of handlers.hpp;
// this file adds what HTTP itself needs — 404/405 with Allow, body limits, timeouts, the
// thread pool, static web/, CORS, the access log — and keeps httplib out of every header.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "http/handlers.hpp"
#include "model/catalog.hpp"

namespace appell::http {

// max(16, 4 × hardware threads): requests computed at once.
int defaultThreadCount();

struct ServerOptions {
  Limits limits;                                // per-request limits (handlers.hpp)
  int threads = defaultThreadCount();           // requests computed (or rendered) at once
  int maxConnections = 1024;                    // open connections, each with a thread of its own; later ones wait
  int maxConnectionsPerClient = 64;             // open per client address, beyond which the newest idle ones close; 0: no cap
  std::chrono::milliseconds requestDeadline{10000};  // for a request's head and body to arrive
  std::string webDirectory;                     // static files served at /; "" = API only
  std::string corsOrigin;                       // "" = no CORS headers; else the allowed origin ("*" allowed)
  std::chrono::milliseconds readTimeout{5000};  // per read of a request (line, headers, body chunk)
  std::chrono::milliseconds writeTimeout{5000}; // per write of a response
  int keepAliveSeconds = 2;                     // an idle keep-alive connection is closed after this (s)
  std::size_t keepAliveMaxRequests = 100;       // requests per connection before it is closed
  std::function<void(const std::string&)> accessLog;  // one line per request; empty = none
  std::function<void(const std::string&)> errorLog;   // internal errors (500s); empty = stderr
};

// A registered route: method, OpenAPI path template, the regex httplib matches.
struct RouteSpec {
  std::string method;   // "GET" or "POST"
  std::string path;     // e.g. "/api/v1/models/{id}"
  std::string pattern;  // e.g. "/api/v1/models/([^/]+)"
};

class Server {
 public:
  Server(const model::ModelCatalog& catalog, ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Binds host:port (port 0: any free port) and returns the port, or -1 when the address
  // cannot be bound (in use, unknown host…; bindError() says why). Does not share a port
  // with another listener (no SO_REUSEPORT).
  int bind(const std::string& host, int port);
  const std::string& bindError() const { return bindError_; }

  // Serves until stop(); the workers finish the requests in flight before it returns.
  // Returns false if the accept loop failed.
  bool listen();
  // Ends listen() from any thread (not from a signal handler: use a watcher thread). Safe to
  // call before listen() (which then returns at once) and more than once.
  void stop();
  bool isRunning() const;

  bool servesWeb() const;                   // the web directory exists and is mounted at /
  const std::vector<RouteSpec>& routes() const;  // the API routes, as registered
  const Context& context() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string bindError_;
};

}  // namespace appell::http
