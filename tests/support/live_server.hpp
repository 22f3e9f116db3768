// A real server on a free port of 127.0.0.1 for the HTTP tests, with clients, error checks
// and raw sockets (slow and malformed clients).
#pragma once

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>

#include "http/server.hpp"
#include "model/catalog.hpp"

// After Eigen (through the api headers): httplib.h includes <resolv.h>, whose `_res` macro
// breaks Eigen's headers.
#include <httplib.h>

namespace appell::test {

using nlohmann::json;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

inline const model::ModelCatalog& catalog() {
  static const model::ModelCatalog instance(APPELL_SOURCE_DIR "/models");
  return instance;
}

// A polynomial move of the 6R test arm, inline URDF.

inline http::ServerOptions testOptions() {
  http::ServerOptions options;
  options.threads = 16;
  options.readTimeout = 1s;
  options.writeTimeout = 2s;
  options.keepAliveSeconds = 1;
  return options;
}

// Collects the access log.

class LiveServer {
 public:
  explicit LiveServer(http::ServerOptions options = testOptions()) : server_(catalog(), std::move(options)) {
    port_ = server_.bind("127.0.0.1", 0);
    if (port_ <= 0) throw std::runtime_error("cannot bind: " + server_.bindError());
    thread_ = std::thread([this] { server_.listen(); });
    const auto deadline = Clock::now() + 10s;
    while (!server_.isRunning() && Clock::now() < deadline) std::this_thread::sleep_for(1ms);
  }
  ~LiveServer() {
    server_.stop();
    thread_.join();
  }
  int port() const { return port_; }
  http::Server& server() { return server_; }
  std::unique_ptr<httplib::Client> client() const {
    auto c = std::make_unique<httplib::Client>("127.0.0.1", port_);
    c->set_connection_timeout(5);
    c->set_read_timeout(60);
    c->set_write_timeout(10);
    return c;
  }

 private:
  http::Server server_;
  int port_ = -1;
  std::thread thread_;
};

inline LiveServer& shared() {
  static LiveServer instance;
  return instance;
}

inline httplib::Result post(httplib::Client& c, const std::string& path, const std::string& body,
                     const std::string& contentType = "application/json") {
  return c.Post(path.c_str(), body, contentType.c_str());
}

// The error document of a reply, checked for shape; returns its "error" object.
inline json errorOf(const std::string& body) {
  const json doc = json::parse(body);
  EXPECT_TRUE(doc.contains("error")) << body;
  const json& e = doc["error"];
  EXPECT_TRUE(e["code"].is_string()) << body;
  EXPECT_TRUE(e["message"].is_string()) << body;
  EXPECT_TRUE(e["field"].is_string() || e["field"].is_null()) << body;
  return e;
}

inline void expectError(const httplib::Result& r, int status, const std::string& code, const std::string& field = "*") {
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, status) << r->body.substr(0, 400);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  const json e = errorOf(r->body);
  EXPECT_EQ(e["code"], code) << r->body.substr(0, 400);
  if (field != "*") {
    EXPECT_EQ(e["field"], field.empty() ? json(nullptr) : json(field)) << r->body.substr(0, 400);
  }
}

inline void expectHealthy(LiveServer& server) {
  auto c = server.client();
  const auto r = c->Get("/api/v1/health");
  ASSERT_TRUE(r) << "the server stopped answering";
  EXPECT_EQ(r->status, 200);
}

// --- raw sockets --------------------------------------------------------------------------

// --- raw sockets --------------------------------------------------------------------------

inline int connectTo(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

inline void sendAll(int fd, const std::string& data) {
  for (std::size_t sent = 0; sent < data.size();) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return;
    sent += static_cast<std::size_t>(n);
  }
}

// Reads until the peer closes or `limit` passes; `closed` tells which.
inline std::string readUntilClosed(int fd, std::chrono::milliseconds limit, bool& closed) {
  std::string out;
  closed = false;
  const auto deadline = Clock::now() + limit;
  while (Clock::now() < deadline) {
    pollfd p{fd, POLLIN, 0};
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (::poll(&p, 1, static_cast<int>(std::max<long long>(1, left))) <= 0) continue;
    char buffer[65536];
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) {
      closed = true;
      break;
    }
    out.append(buffer, static_cast<std::size_t>(n));
  }
  return out;
}

}  // namespace appell::test
