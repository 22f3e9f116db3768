// deploy/nginx.conf as the README tells users to run it: Debian's nginx in front of two
// `appell serve` instances. Requests through it answer as Appell does, both instances share
// the load, and slow clients that never finish their request head are held by nginx, not by
// Appell's workers.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "support/live_server.hpp"
#include "support/serve_process.hpp"
#include "support/scratch.hpp"

namespace appell {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

constexpr const char* kNginx = "/usr/sbin/nginx";  // Debian's package (scripts/setup.sh installs it)

int freePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address);
  socklen_t length = sizeof address;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  ::close(fd);
  return ntohs(address.sin_port);
}

std::string readFile(const fs::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), {}};
}

// Counts the lines of an instance's access log that served `what`.
int served(test::ServeProcess& instance, const std::string& what) {
  instance.drain(200);
  int count = 0;
  for (std::size_t at = instance.err.find(what); at != std::string::npos; at = instance.err.find(what, at + 1)) ++count;
  return count;
}

TEST(Deploy, NginxInFrontOfTwoInstancesSharesTheLoadAndHoldsSlowClients) {
  ASSERT_TRUE(fs::exists(kNginx)) << "nginx is missing: scripts/setup.sh installs Debian's nginx";
  std::vector<std::unique_ptr<test::ServeProcess>> instances;
  std::vector<std::string> ports;
  for (int k = 0; k < 2; ++k) {
    instances.push_back(std::make_unique<test::ServeProcess>(
        std::vector<std::string>{"--port", "0", "--models", APPELL_SOURCE_DIR "/models", "--web", APPELL_SOURCE_DIR "/web",
                                 "--max-client-connections", "0"}));
    ports.push_back(instances.back()->waitFor(std::regex(R"(appell: serving http://127\.0\.0\.1:(\d+)/)"), 60s));
    ASSERT_FALSE(ports.back().empty()) << instances.back()->err;
  }

  // The committed config, its three ports replaced, run in the foreground from a scratch prefix.
  const fs::path prefix = test::scratchDirectory() / "nginx";
  fs::create_directories(prefix / "logs");
  const int front = freePort();
  std::string config = readFile(fs::path(APPELL_SOURCE_DIR) / "deploy/nginx.conf");
  config = std::regex_replace(config, std::regex("127\\.0\\.0\\.1:8081"), "127.0.0.1:" + ports[0]);
  config = std::regex_replace(config, std::regex("127\\.0\\.0\\.1:8082"), "127.0.0.1:" + ports[1]);
  config = std::regex_replace(config, std::regex("listen 8080;"), "listen 127.0.0.1:" + std::to_string(front) + ";");
  ASSERT_NE(config.find(ports[1]), std::string::npos);
  std::ofstream(prefix / "nginx.conf") << config;
  test::ChildProcess nginx({kNginx, "-p", prefix.string() + "/", "-c", (prefix / "nginx.conf").string(), "-g",
                            "daemon off; master_process off; error_log stderr warn; pid " + (prefix / "nginx.pid").string() + ";"});
  ASSERT_GT(nginx.pid, 0);

  httplib::Client client("127.0.0.1", front);
  client.set_read_timeout(60);
  bool up = false;
  for (int k = 0; k < 100 && !up; ++k) {
    const auto r = client.Get("/api/v1/health");
    up = r && r->status == 200;
    if (!up) std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(up) << nginx.err;

  // Load: 200 energy requests from 8 clients answer what Appell answers directly.
  const std::string request = json{{"model", "pendulum"},
                                   {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 1}, {"start", {0}},
                                                   {"goal", {1}}, {"samples", 21}}}}
                                  .dump();
  const auto direct = httplib::Client("127.0.0.1", std::stoi(ports[0])).Post("/api/v1/energy", request, "application/json");
  ASSERT_TRUE(direct);
  std::atomic<int> same{0};
  std::vector<std::thread> clients;
  for (int c = 0; c < 8; ++c)
    clients.emplace_back([&] {
      httplib::Client proxied("127.0.0.1", front);
      proxied.set_read_timeout(60);
      for (int k = 0; k < 25; ++k) {
        const auto r = proxied.Post("/api/v1/energy", request, "application/json");
        if (r && r->status == 200 && r->body == direct->body) ++same;
      }
    });
  for (std::thread& t : clients) t.join();
  EXPECT_EQ(same.load(), 200);
  EXPECT_GT(served(*instances[0], "POST /api/v1/energy 200"), 10) << instances[0]->err.substr(0, 2000);
  EXPECT_GT(served(*instances[1], "POST /api/v1/energy 200"), 10);

  // 200 slow clients, each with a request head it never finishes: nginx keeps them, Appell
  // never sees them, and a normal client is answered meanwhile.
  std::vector<int> slow;
  for (int k = 0; k < 200; ++k) {
    const int fd = test::connectTo(front);
    ASSERT_GE(fd, 0);
    test::sendAll(fd, "GET /api/v1/health HTTP/1.1\r\nHost: x\r\nX-Slow: ");
    slow.push_back(fd);
  }
  std::this_thread::sleep_for(200ms);
  const int healthBefore = served(*instances[0], "GET /api/v1/health") + served(*instances[1], "GET /api/v1/health");
  const auto normal = client.Post("/api/v1/energy", request, "application/json");
  ASSERT_TRUE(normal);
  EXPECT_EQ(normal->status, 200);
  EXPECT_EQ(normal->body, direct->body);
  const auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_EQ(served(*instances[0], "GET /api/v1/health") + served(*instances[1], "GET /api/v1/health"), healthBefore);
  for (int fd : slow) ::close(fd);

  // One range at most: a multi-range request is answered whole (nginx) or refused (Appell), never cut into parts.
  httplib::Headers ranges = {{"Range", "bytes=0-1,4-5,8-9"}};
  const auto ranged = client.Get("/", ranges);
  ASSERT_TRUE(ranged);
  EXPECT_TRUE(ranged->status == 200 || ranged->status == 416) << ranged->status;
  EXPECT_EQ(ranged->get_header_value("Content-Type").find("multipart"), std::string::npos);

  ::kill(nginx.pid, SIGTERM);
  EXPECT_EQ(nginx.wait(20s), 0) << nginx.err;
  fs::remove_all(prefix);
}

}  // namespace
}  // namespace appell
