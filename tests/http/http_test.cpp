// The HTTP server as clients see it: a real server on a free port of 127.0.0.1 (bound with
// bind_to_any_port, served on a thread), httplib clients and raw sockets; the handlers and
// body parsing called directly; and `appell serve` run as a process.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <set>
#include <thread>

#include "api/energy_request.hpp"
#include "api/model_document.hpp"
#include "api/openapi.hpp"
#include "api/presets.hpp"
#include "http/handlers.hpp"
#include "api/json_body.hpp"
#include "app/serve_command.hpp"
#include "http/connections.hpp"
#include "http/server.hpp"
#include "support/live_server.hpp"
#include "support/robots.hpp"
#include "support/serve_process.hpp"
#include "support/scratch.hpp"

// After Eigen (through the api headers): httplib.h includes <resolv.h>, whose `_res` macro
// breaks Eigen's headers.
#include <httplib.h>

extern char** environ;

namespace appell {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using test::catalog;
using test::connectTo;
using test::errorOf;
using test::expectError;
using test::expectHealthy;
using test::LiveServer;
using test::post;
using test::readUntilClosed;
using test::sendAll;
using test::ServeProcess;
using test::shared;
using test::testOptions;

json armRequest(int samples = 11) {
  return {{"urdf", test::sixAxisArmUrdf()},
          {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 0.8}, {"start", {0, 0, 0, 0, 0, 0}},
                          {"goal", {0.5, -0.3, 3.14159, 0.2, 0.1, -0.4}}, {"samples", samples}}}};
}

// A move of the bundled pendulum.
json pendulumRequest(int samples = 5) {
  return {{"model", "pendulum"},
          {"orders", {0, 1, 2, 3}},
          {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 0.811}, {"start", {0.0}},
                          {"goal", {3.141592653589793}}, {"samples", samples}}}};
}

struct LogLines {
  std::mutex mutex;
  std::vector<std::string> lines;
  std::function<void(const std::string&)> sink() {
    return [this](const std::string& line) {
      std::lock_guard lock(mutex);
      lines.push_back(line);
    };
  }
  bool contains(const std::string& text) {
    std::lock_guard lock(mutex);
    for (const auto& line : lines)
      if (line.find(text) != std::string::npos) return true;
    return false;
  }
};

// A server on a free port of 127.0.0.1, serving on its own thread until destroyed.

// A visual of a bundled model that has a GLB: {model id, visual name}.
std::pair<std::string, std::string> someMesh() {
  for (const auto& entry : catalog().entries())
    if (const model::VisualSet* set = catalog().visuals(entry.id))
      for (const auto& visual : set->visuals)
        if (catalog().meshGlb(entry.id, visual.name) != nullptr) return {entry.id, visual.name};
  return {};
}

// --- body parsing -------------------------------------------------------------------------

TEST(HttpJsonBody, Utf8IsCheckedByteByByte) {
  EXPECT_EQ(api::invalidUtf8Offset("plain ascii"), std::string_view::npos);
  EXPECT_EQ(api::invalidUtf8Offset("N·m, π, ∂E, \xF0\x9F\xA4\x96"), std::string_view::npos);
  EXPECT_EQ(api::invalidUtf8Offset("ab\xFF"), 2u);            // never valid
  EXPECT_EQ(api::invalidUtf8Offset("\xC0\xAF"), 0u);          // overlong '/'
  EXPECT_EQ(api::invalidUtf8Offset("x\xED\xA0\x80"), 1u);     // surrogate U+D800
  EXPECT_EQ(api::invalidUtf8Offset("\xF4\x90\x80\x80"), 0u);  // above U+10FFFF
  EXPECT_EQ(api::invalidUtf8Offset("\xE2\x82"), 0u);          // truncated
  EXPECT_EQ(api::invalidUtf8Offset("\xE2\x28\xA1"), 0u);      // bad continuation
}

TEST(HttpJsonBody, DepthIgnoresBracketsInStringsAndStopsAtTheLimit) {
  EXPECT_EQ(api::jsonNestingDepth(R"({"a": [1, [2, {"b": []}]]})", 64), 5);
  EXPECT_EQ(api::jsonNestingDepth(R"({"a": "[[[[{{{{\"[[["})", 64), 1);
  EXPECT_EQ(api::jsonNestingDepth(std::string(100000, '['), 64), 65);
  EXPECT_EQ(api::jsonNestingDepth("", 64), 0);
}

TEST(HttpJsonBody, EveryBadBodyIsA400WithItsCode) {
  const auto codeOf = [](const std::string& text) {
    try {
      api::parseJsonBody(text, 64);
    } catch (const api::ApiError& e) {
      EXPECT_EQ(e.status, 400) << text;
      return e.code;
    }
    return std::string("accepted");
  };
  EXPECT_EQ(codeOf(R"({"a": [1, 2]})"), "accepted");
  EXPECT_EQ(codeOf(std::string(64, '[') + std::string(64, ']')), "accepted");
  EXPECT_EQ(codeOf(std::string(65, '[') + std::string(65, ']')), "too_deep");
  EXPECT_EQ(codeOf(""), "invalid_json");
  EXPECT_EQ(codeOf(R"({"urdf": )"), "invalid_json");
  EXPECT_EQ(codeOf(R"({"x": NaN})"), "invalid_json");
  EXPECT_EQ(codeOf(R"({"x": -Infinity})"), "invalid_json");
  EXPECT_EQ(codeOf(R"({"x": 1e400})"), "invalid_json");
  EXPECT_EQ(codeOf(R"({"x": "\ud800"})"), "invalid_json");
  EXPECT_EQ(codeOf("{\"x\": \"\xC3\"}"), "invalid_utf8");
}

TEST(HttpJsonBody, ASyntaxErrorNamesTheFieldWhereItIsAndANaNIsSaidToBeNoJson) {
  const auto errorOf = [](const std::string& text) {
    try {
      api::parseJsonBody(text, 64);
    } catch (const api::ApiError& e) {
      return std::pair{e.field, std::string(e.what())};
    }
    return std::pair{std::string("accepted"), std::string()};
  };
  // rosbridge's NaN in a JointState's effort, 400 bytes into the request
  const std::string states = R"({"trajectory": {"type": "samples", "joint_states": [{"name": ["a"], "position": [0]}, )"
                             R"({"name": ["a"], "position": [1], "effort": [0, NaN]}]}})";
  auto [field, message] = errorOf(states);
  EXPECT_EQ(field, "/trajectory/joint_states/1/effort");
  EXPECT_NE(message.find("NaN and Infinity are not JSON"), std::string::npos) << message;
  std::tie(field, message) = errorOf(R"({"gravity": [0, 0, -Infinity]})");
  EXPECT_EQ(field, "/gravity");
  EXPECT_NE(message.find("NaN and Infinity are not JSON"), std::string::npos) << message;
  std::tie(field, message) = errorOf(R"({"a": {"b": nan}})");
  EXPECT_EQ(field, "/a/b");
  EXPECT_NE(message.find("NaN and Infinity are not JSON"), std::string::npos) << message;
  // other errors name their field without the hint: between two members, the object
  std::tie(field, message) = errorOf(R"({"model": "arm", "trajectory": {"type": "state" "q": [1]}})");
  EXPECT_EQ(field, "/trajectory");
  EXPECT_EQ(message.find("NaN"), std::string::npos) << message;
  std::tie(field, message) = errorOf(R"({"t": {"time_from_start": {"sec": 1, nanosec: 0}}})");  // YAML pasted as JSON
  EXPECT_EQ(field, "/t/time_from_start");
  EXPECT_EQ(message.find("NaN"), std::string::npos) << message;
  std::tie(field, message) = errorOf(R"({"infinity_key": 1, infos: 2})");
  EXPECT_EQ(field, "");
  EXPECT_EQ(message.find("NaN"), std::string::npos) << message;
  std::tie(field, message) = errorOf(R"({"a": [1, infinite]})");
  EXPECT_EQ(message.find("NaN"), std::string::npos) << message;
  std::tie(field, message) = errorOf(R"({"x": [1e400]})");
  EXPECT_EQ(field, "/x");
  std::tie(field, message) = errorOf(R"({"a~b/c": tru})");
  EXPECT_EQ(field, "/a~0b~1c");
  EXPECT_EQ(errorOf("").first, "");
  EXPECT_EQ(errorOf("[1, 2").first, "");
}

// --- handlers, called directly ------------------------------------------------------------

TEST(HttpHandlers, ContentTypesReadAsJson) {
  EXPECT_TRUE(http::isJsonContentType(""));
  EXPECT_TRUE(http::isJsonContentType("application/json"));
  EXPECT_TRUE(http::isJsonContentType("Application/JSON; charset=UTF-8"));
  EXPECT_TRUE(http::isJsonContentType("application/json;charset=\"utf-8\""));
  EXPECT_FALSE(http::isJsonContentType("application/json; charset=iso-8859-1"));
  EXPECT_FALSE(http::isJsonContentType("application/x-www-form-urlencoded"));
  EXPECT_FALSE(http::isJsonContentType("text/plain"));
  EXPECT_FALSE(http::isJsonContentType("application/jsonx"));
}

TEST(HttpHandlers, EtagsMatchLikeIfNoneMatchSays) {
  EXPECT_TRUE(http::etagMatches("\"abc\"", "\"abc\""));
  EXPECT_TRUE(http::etagMatches("W/\"abc\"", "\"abc\""));
  EXPECT_TRUE(http::etagMatches("\"x\", \"abc\"", "\"abc\""));
  EXPECT_TRUE(http::etagMatches("*", "\"abc\""));
  EXPECT_FALSE(http::etagMatches("\"abd\"", "\"abc\""));
  EXPECT_FALSE(http::etagMatches("abc", "\"abc\""));
}

TEST(HttpHandlers, AnExceptionThatIsNotAnApiErrorIsA500WithoutItsText) {
  std::string what;
  const http::Reply reply = http::replyForException(std::make_exception_ptr(std::runtime_error("secret /etc/x at 0x7f")), &what);
  EXPECT_EQ(reply.status, 500);
  EXPECT_EQ(what, "secret /etc/x at 0x7f");
  EXPECT_EQ(reply.body.find("secret"), std::string::npos);
  EXPECT_EQ(errorOf(reply.body)["code"], "internal");
  EXPECT_EQ(http::replyForException(std::make_exception_ptr(42)).status, 500);
  EXPECT_EQ(http::replyForException(std::make_exception_ptr(api::ApiError(422, "invalid_value", "/x", "no"))).status, 422);
}

TEST(HttpHandlers, EnergyIsTheApiAnswer) {
  const http::Context context(catalog(), {});
  const http::Reply reply = http::postEnergy(context, "application/json", armRequest().dump());
  ASSERT_EQ(reply.status, 200) << reply.body.substr(0, 300);
  EXPECT_EQ(json::parse(reply.body), api::energy(armRequest(), catalog()));
  EXPECT_EQ(http::postEnergy(context, "text/plain", armRequest().dump()).status, 415);
}

TEST(UrdfCache, ParsesEachTextOnceAndKeepsTheMostRecent) {
  api::UrdfCache cache(2);
  const std::string a = test::pendulumUrdf(2.0, 0.3, 0.7), b = test::sixAxisArmUrdf(), c = test::treeWithPrismaticUrdf();
  const auto first = cache.model(a);
  EXPECT_EQ(cache.model(a), first);  // the same shared model
  EXPECT_EQ(cache.hits(), 1u);
  EXPECT_EQ(cache.model(b)->nq, 6);
  EXPECT_EQ(cache.model(a), first);  // a is now the most recent, b the least
  EXPECT_EQ(cache.model(c)->nq, 5);  // evicts b
  EXPECT_EQ(cache.size(), 2u);
  const std::size_t misses = cache.misses();
  cache.model(a);
  EXPECT_EQ(cache.misses(), misses);
  cache.model(b);
  EXPECT_EQ(cache.misses(), misses + 1);
  try {
    cache.model("<robot name='x'><link name='a'/><link name='b'/></robot>", {}, "/urdf");
    FAIL() << "a robot with two roots was accepted";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 422);
    EXPECT_EQ(e.code, "invalid_urdf");
    EXPECT_EQ(e.field, "/urdf");
  }
  EXPECT_EQ(cache.size(), 2u);
}

TEST(ServeFlags, DefaultsAndEveryFlag) {
  app::ServeFlags flags;
  ASSERT_EQ(app::parseServeFlags({}, flags), "");
  EXPECT_EQ(flags.host, "127.0.0.1");
  EXPECT_EQ(flags.port, 8080);
  EXPECT_GE(flags.server.threads, 16);
  EXPECT_EQ(flags.server.limits.maxBodyBytes, 2u * 1024 * 1024);
  EXPECT_EQ(flags.server.limits.energy.maxSamples, 100'000);
  EXPECT_EQ(flags.server.limits.maxJoints, 64);
  EXPECT_EQ(flags.server.limits.maxJsonDepth, 64);
  EXPECT_EQ(flags.server.limits.maxUrdfBytes, 1024u * 1024);
  EXPECT_EQ(flags.server.readTimeout, 5s);
  EXPECT_EQ(flags.server.keepAliveSeconds, 2);
  EXPECT_EQ(flags.server.maxConnections, 1024);
  EXPECT_EQ(flags.server.maxConnectionsPerClient, 64);
  EXPECT_EQ(flags.server.requestDeadline, 10s);

  app::ServeFlags set;
  ASSERT_EQ(app::parseServeFlags({"--host", "0.0.0.0", "--port=0", "--models", "/m", "--web", "/w", "--threads", "3",
                                   "--cors", "*", "--max-body", "1000", "--max-urdf=500", "--max-samples", "50", "--max-response", "2048",
                                   "--max-joints", "7", "--max-depth", "9", "--urdf-cache", "4", "--read-timeout",
                                   "0.25", "--write-timeout", "3", "--keep-alive", "1", "--quiet", "--max-connections", "50",
                                   "--max-client-connections", "0", "--request-deadline", "2.5"},
                                  set),
            "");
  EXPECT_EQ(set.host, "0.0.0.0");
  EXPECT_EQ(set.port, 0);
  EXPECT_EQ(set.modelsDirectory, "/m");
  EXPECT_EQ(set.webDirectory, "/w");
  EXPECT_EQ(set.server.threads, 3);
  EXPECT_EQ(set.server.corsOrigin, "*");
  EXPECT_EQ(set.server.limits.maxBodyBytes, 1000u);
  EXPECT_EQ(set.server.limits.maxUrdfBytes, 500u);
  EXPECT_EQ(set.server.limits.energy.maxSamples, 50);
  EXPECT_EQ(set.server.limits.energy.maxResponseBytes, 2048u);
  EXPECT_EQ(set.server.limits.maxJoints, 7);
  EXPECT_EQ(set.server.limits.maxJsonDepth, 9);
  EXPECT_EQ(set.server.limits.urdfCacheEntries, 4u);
  EXPECT_EQ(set.server.readTimeout, 250ms);
  EXPECT_EQ(set.server.writeTimeout, 3s);
  EXPECT_EQ(set.server.keepAliveSeconds, 1);
  EXPECT_EQ(set.server.maxConnections, 50);
  EXPECT_EQ(set.server.maxConnectionsPerClient, 0);
  EXPECT_EQ(set.server.requestDeadline, 2500ms);
  EXPECT_TRUE(set.quiet);

  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{"--port", "http"}, {"--port", "70000"}, {"--port"}, {"--threads", "0"},
        {"--bogus", "1"}, {"stray"}, {"--read-timeout", "-1"}, {"--max-body", "1k"}, {"--quiet=yes"},
        {"--max-connections", "0"}, {"--request-deadline", "0"}}) {
    app::ServeFlags f;
    EXPECT_NE(app::parseServeFlags(bad, f), "") << bad[0];
  }
}

// --- endpoints ----------------------------------------------------------------------------

TEST(HttpEndpoints, Health) {
  auto c = shared().client();
  const auto r = c->Get("/api/v1/health");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(json::parse(r->body), json({{"status", "ok"}, {"version", http::version()}}));
  const auto head = c->Head("/api/v1/health");
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 200);
  EXPECT_TRUE(head->body.empty());
  EXPECT_EQ(head->get_header_value("Accept-Ranges"), "none");  // as GET serves it: whole (httplib's HEAD said "bytes")
}

TEST(HttpEndpoints, ModelsAndOneModel) {
  auto c = shared().client();
  const auto list = c->Get("/api/v1/models");
  ASSERT_TRUE(list);
  EXPECT_EQ(list->status, 200);
  EXPECT_EQ(json::parse(list->body), api::modelList(catalog()));
  for (const auto& entry : catalog().entries()) {
    const auto one = c->Get(("/api/v1/models/" + entry.id).c_str());
    ASSERT_TRUE(one);
    EXPECT_EQ(one->status, 200) << entry.id;
    EXPECT_EQ(json::parse(one->body), api::modelDocument(catalog(), entry.id));
  }
  expectError(c->Get("/api/v1/models/no_such_robot"), 404, "unknown_model");
}

TEST(HttpEndpoints, MeshesAsGlbWithEtagAnd304) {
  const auto [id, name] = someMesh();
  if (id.empty()) GTEST_SKIP() << "no bundled model has a mesh";
  auto c = shared().client();
  const std::string path = "/api/v1/models/" + id + "/meshes/" + name;
  const auto r = c->Get(path.c_str());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "model/gltf-binary");
  const model::GlbFile* glb = catalog().meshGlb(id, name);
  EXPECT_EQ(r->body, glb->bytes);
  EXPECT_EQ(r->body.substr(0, 4), "glTF");
  EXPECT_EQ(r->get_header_value("ETag"), glb->etag);
  EXPECT_NE(r->get_header_value("Cache-Control").find("max-age"), std::string::npos);

  const auto again = c->Get(path.c_str(), {{"If-None-Match", glb->etag}});
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 304);
  EXPECT_TRUE(again->body.empty());
  EXPECT_EQ(again->get_header_value("ETag"), glb->etag);
  const auto stale = c->Get(path.c_str(), {{"If-None-Match", "\"something-else\""}});
  ASSERT_TRUE(stale);
  EXPECT_EQ(stale->status, 200);

  expectError(c->Get(("/api/v1/models/" + id + "/meshes/no_such_mesh").c_str()), 404, "unknown_mesh");
  expectError(c->Get("/api/v1/models/no_such_robot/meshes/x"), 404, "unknown_model");
}

TEST(HttpEndpoints, Presets) {
  auto c = shared().client();
  const auto r = c->Get("/api/v1/presets");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(json::parse(r->body), api::presetList());
}

TEST(HttpEndpoints, EnergyIsExactlyTheApiAnswer) {
  auto c = shared().client();
  for (const json& request : {armRequest(), pendulumRequest()}) {
    const auto r = post(*c, "/api/v1/energy", request.dump());
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
    EXPECT_EQ(json::parse(r->body), api::energy(request, catalog()));
  }
  // A missing Content-Type is read as JSON (httplib's client always sends one: a raw socket).
  const std::string body = pendulumRequest().dump();
  const int fd = connectTo(shared().port());
  ASSERT_GE(fd, 0);
  sendAll(fd, "POST /api/v1/energy HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Length: " +
                  std::to_string(body.size()) + "\r\n\r\n" + body);
  bool closed = false;
  const std::string answer = readUntilClosed(fd, 10s, closed);
  ::close(fd);
  EXPECT_EQ(answer.rfind("HTTP/1.1 200", 0), 0u) << answer.substr(0, 300);
  const std::size_t start = answer.find("\r\n\r\n");
  ASSERT_NE(start, std::string::npos);
  EXPECT_EQ(json::parse(answer.substr(start + 4)), api::energy(pendulumRequest(), catalog()));
}

TEST(HttpEndpoints, EnergyOfAPresetWithOverrides) {
  const json presets = api::presetList();
  ASSERT_FALSE(presets.empty());
  const json request = {{"preset", presets[0]["id"]}, {"trajectory", {{"samples", 7}}}};
  auto c = shared().client();
  const auto r = post(*c, "/api/v1/energy", request.dump());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
  const json response = json::parse(r->body);
  EXPECT_EQ(response, api::energy(request, catalog()));
  EXPECT_EQ(response["time"].size(), 7u);
  expectError(post(*c, "/api/v1/energy", R"({"preset": "no_such_preset"})"), 404, "unknown_preset", "/preset");
}

// "outputs" chooses the series, "precision" their significant digits; the rest stays whole.
TEST(HttpEndpoints, EnergyOutputsAndPrecision) {
  auto c = shared().client();
  const json full = api::energy({{"preset", "negrean2015"}, {"trajectory", {{"samples", 51}}}}, catalog());
  const json request = {{"preset", "negrean2015"}, {"trajectory", {{"samples", 51}}}, {"outputs", {"energy", "generalized_force"}},
                        {"precision", 4}};
  const auto r = post(*c, "/api/v1/energy", request.dump());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
  const json response = json::parse(r->body);
  EXPECT_EQ(response, api::energy(request, catalog()));
  std::set<std::string> keys;
  for (const auto& [key, value] : response.items()) keys.insert(key);
  EXPECT_EQ(keys, (std::set<std::string>{"energy", "generalized_force", "joints", "joint_types", "links", "mimic", "summary", "time",
                                         "units", "warnings"}));
  // E^(2) at mid-move, 1.0988…e5 J/s⁴, to 4 digits; Q of joint 3 at a quarter of the move.
  const auto fourDigits = [](double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%.4g", x);
    return std::stod(text);
  };
  const double peak = full["energy"]["2"][25].get<double>();
  EXPECT_NEAR(peak, 1.1e5, 0.03 * 1.1e5);
  EXPECT_NE(response["energy"]["2"][25].get<double>(), peak);
  EXPECT_EQ(response["energy"]["2"][25].get<double>(), fourDigits(peak));
  EXPECT_EQ(response["generalized_force"]["0"][12][2].get<double>(), fourDigits(full["generalized_force"]["0"][12][2].get<double>()));
  EXPECT_EQ(response["time"], full["time"]);
  EXPECT_EQ(response["summary"], full["summary"]);
  EXPECT_EQ(response["warnings"], full["warnings"]);
}

// The seed's move at 10,001 samples with every series: the text the server writes parses to
// the document, number for number.
TEST(HttpEndpoints, EnergyAsCborWhenAccepted) {
  auto c = shared().client();
  const json request = {{"preset", "negrean2015"}, {"trajectory", {{"samples", 10'001}}}};
  const auto r = c->Post("/api/v1/energy", {{"Accept", "application/cbor"}}, request.dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/cbor");
  const json document = json::from_cbor(r->body, true, true, json::cbor_tag_handler_t::store);
  ASSERT_TRUE(document["time"].is_binary());
  EXPECT_EQ(document["time"].get_binary().subtype(), 86);
  EXPECT_EQ(document["time"].get_binary().size(), 10'001u * 8);
  EXPECT_EQ(document["qd"].get_binary().size(), 10'001u * 5 * 8);
  EXPECT_LT(r->body.size(), 10'001u * 8 * 120);  // 8 bytes a number, against about 17 in JSON
}

// Accept is read with its qualities: CBOR when it is wanted more than JSON, JSON on a tie.
TEST(HttpEndpoints, AcceptChoosesByQuality) {
  auto c = shared().client();
  const std::string request = R"({"model": "planar_2r", "trajectory": {"type": "state", "q": [0.3, -0.5]}})";
  const auto typeFor = [&](const std::string& accept) {
    const auto r = c->Post("/api/v1/energy", {{"Accept", accept}}, request, "application/json");
    return r ? r->get_header_value("Content-Type") : std::string("no reply");
  };
  EXPECT_EQ(typeFor("application/cbor"), "application/cbor");
  EXPECT_EQ(typeFor("Application/CBOR"), "application/cbor");
  EXPECT_EQ(typeFor("application/cbor, */*;q=0.1"), "application/cbor");
  EXPECT_EQ(typeFor("application/json;q=0.5, application/cbor"), "application/cbor");
  EXPECT_EQ(typeFor("application/cbor;q=0"), "application/json");
  EXPECT_EQ(typeFor("application/json, application/cbor;q=0.5"), "application/json");
  EXPECT_EQ(typeFor("*/*"), "application/json");
  EXPECT_EQ(typeFor("application/*"), "application/json");
  EXPECT_EQ(typeFor("text/html"), "application/json");
  // of equal qualities, the type named outright; parameters are read by name
  EXPECT_EQ(typeFor("application/cbor, */*"), "application/cbor");
  EXPECT_EQ(typeFor("application/cbor, application/json"), "application/json");
  EXPECT_EQ(typeFor("application/cbor;seq=0"), "application/cbor");
  EXPECT_EQ(typeFor("application/cbor; Q=0.9, application/json;q=0.5"), "application/cbor");
  EXPECT_EQ(typeFor("application/json;q=-1, application/cbor;q=0"), "application/json");
}

TEST(HttpEndpoints, TheSeedAtTenThousandAndOneSamples) {
  auto c = shared().client();
  const json request = {{"preset", "negrean2015"}, {"trajectory", {{"samples", 10'001}}}};
  const auto r = post(*c, "/api/v1/energy", request.dump());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
  const json response = json::parse(r->body);
  ASSERT_EQ(response["time"].size(), 10'001u);
  ASSERT_EQ(response["energy_by_link"]["3"].size(), 10'001u);
  EXPECT_EQ(response, api::energy(request, catalog()));
  EXPECT_NEAR(response["energy"]["3"][5000].get<double>(), 2.2e7, 0.03 * 2.2e7);
}

TEST(HttpEndpoints, InlineUrdfsAreParsedOnce) {
  LiveServer server;
  auto c = server.client();
  for (int i = 0; i < 3; ++i) {
    const auto r = post(*c, "/api/v1/energy", armRequest().dump());
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
  }
  const api::UrdfCache& cache = server.server().context().urdfCache();
  EXPECT_EQ(cache.misses(), 1u);
  EXPECT_GE(cache.hits(), 2u);
}

TEST(HttpEndpoints, EnergyEqualsTheCli) {
  const json request = pendulumRequest(9);
  const std::string path = (test::scratchDirectory() / "http-cli-request.json").string();
  std::ofstream(path) << request.dump();
  const std::string command = std::string(APPELL_BINARY) + " energy " + path + " 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  std::array<char, 65536> buffer;
  for (std::size_t n; (n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) out.append(buffer.data(), n);
  ASSERT_EQ(pclose(pipe), 0) << out.substr(0, 300);

  auto c = shared().client();
  const auto r = post(*c, "/api/v1/energy", request.dump());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(json::parse(r->body), json::parse(out));
  EXPECT_EQ(json::parse(r->body), api::energy(request, catalog()));
}

TEST(HttpEndpoints, OpenApiDescribesExactlyTheRegisteredRoutes) {
  auto c = shared().client();
  const auto r = c->Get("/api/v1/openapi.json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  const json doc = json::parse(r->body);
  EXPECT_EQ(doc, api::openapiDocument(http::version()));
  EXPECT_EQ(doc["openapi"], "3.0.3");

  const auto& routes = shared().server().routes();
  ASSERT_FALSE(routes.empty());
  std::set<std::pair<std::string, std::string>> registered, described;
  for (const auto& route : routes) {
    std::string method = route.method;
    std::transform(method.begin(), method.end(), method.begin(), ::tolower);
    registered.insert({route.path, method});
  }
  for (const auto& [path, operations] : doc["paths"].items())
    for (const auto& [method, operation] : operations.items()) {
      if (method == "parameters") continue;
      described.insert({path, method});
      EXPECT_TRUE(operation.contains("responses")) << path;
      for (const char* status : {"405", "500"}) EXPECT_TRUE(operation["responses"].contains(status)) << path << " " << status;
      for (const auto& [status, response] : operation["responses"].items())
        if (status[0] == '4' || status[0] == '5') {
          EXPECT_EQ(response["content"]["application/json"]["schema"]["$ref"], "#/components/schemas/Error") << path << " " << status;
        }
    }
  EXPECT_EQ(registered, described);

  // Every reference resolves.
  std::function<void(const json&)> visit = [&](const json& node) {
    if (node.is_object()) {
      if (node.contains("$ref")) {
        const std::string ref = node["$ref"];
        ASSERT_EQ(ref.rfind("#/components/schemas/", 0), 0u) << ref;
        EXPECT_TRUE(doc["components"]["schemas"].contains(ref.substr(21))) << ref;
      }
      for (const auto& [key, value] : node.items()) visit(value);
    } else if (node.is_array()) {
      for (const auto& value : node) visit(value);
    }
  };
  visit(doc);

  // Every registered route answers (its template filled with real values), not "no route".
  const auto [meshModel, meshName] = someMesh();
  for (const auto& route : routes) {
    std::string path = std::regex_replace(route.path, std::regex("\\{id\\}"), meshModel.empty() ? "pendulum" : meshModel);
    path = std::regex_replace(path, std::regex("\\{name\\}"), meshName.empty() ? "x" : meshName);
    const json body = path == "/api/v1/render"     ? json{{"model", "pendulum"}, {"q", {0.3}}, {"width", 64}, {"height", 48}}
                      : path == "/api/v1/describe" ? json{{"urdf", test::pendulumUrdf(1, 0.3, 0.1)}}
                                                   : pendulumRequest();
    const auto answer = route.method == "POST" ? post(*c, path, body.dump()) : c->Get(path.c_str());
    ASSERT_TRUE(answer) << path;
    EXPECT_TRUE(answer->status == 200 || (meshName.empty() && answer->status == 404)) << route.method << " " << path << " " << answer->status;
  }
}

// The request's outputs and precision as the API reads them; the response's required keys
// present even when no series is asked for.
// A dropped robot's document: its joints and mimics, its visuals as the URDF states them;
// the server reads none of the files they name.
TEST(HttpEndpoints, DescribeGivesTheDocumentOfUrdfTextWithoutReadingItsMeshes) {
  auto c = shared().client();
  const test::RosPackageTree tree = test::writeRosPackageTree("describe");
  std::ifstream in(tree.urdfPath);
  std::string urdf((std::istreambuf_iterator<char>(in)), {});
  urdf.insert(urdf.find("</robot>"), R"(<link name="tool"><visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></visual></link>
  <joint name="tool_joint" type="fixed"><parent link="arm"/><child link="tool"/></joint>
  <link name="probe"><visual><geometry><mesh filename="file:///etc/passwd"/></geometry></visual></link>
  <joint name="probe_joint" type="fixed"><parent link="arm"/><child link="probe"/></joint>)");
  const auto r = post(*c, "/api/v1/describe", json{{"urdf", urdf}}.dump());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json document = json::parse(r->body);
  EXPECT_EQ(document["name"], "demo");
  EXPECT_EQ(document["dof"], 1);
  EXPECT_EQ(document["joints"][0]["name"], "shoulder");
  std::map<std::string, json> visuals;
  for (const json& v : document["visuals"]) visuals[v["link"].get<std::string>()] = v;
  ASSERT_EQ(visuals.size(), 4u) << r->body;
  EXPECT_EQ(visuals["arm"]["geometry"], json::parse(R"({"type": "mesh", "uri": "package://demo_description/meshes/arm.dae", "scale": [4.0, 1.0, 1.0]})"));
  EXPECT_TRUE(visuals["arm"]["rgba"].is_null());
  ASSERT_EQ(visuals["base_link"]["rgba"].size(), 4u);
  const double steel[] = {0.2, 0.3, 0.8, 1.0};
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(visuals["base_link"]["rgba"][k].get<double>(), steel[k], 1e-7);  // urdfdom reads floats
  EXPECT_EQ(visuals["tool"]["geometry"], json::parse(R"({"type": "cylinder", "radius": 0.02, "length": 0.1})"));
  EXPECT_EQ(visuals["probe"]["geometry"]["uri"], "file:///etc/passwd");  // named, not read
  EXPECT_EQ(r->body.find("root:"), std::string::npos);

  const auto mimic = post(*c, "/api/v1/describe", json{{"urdf", test::gripperUrdf(true)}}.dump());
  ASSERT_EQ(mimic->status, 200);
  EXPECT_EQ(json::parse(mimic->body)["mimic"].size(), 2u);
  expectError(post(*c, "/api/v1/describe", R"({"model": "pendulum"})"), 400, "missing_field", "/urdf");
  expectError(post(*c, "/api/v1/describe", json{{"urdf", urdf}, {"orders", {1}}}.dump()), 400, "unknown_field", "/orders");
  expectError(post(*c, "/api/v1/describe", json{{"urdf", urdf}, {"locked", {{"elbow", 1}}}}.dump()), 422, "invalid_urdf",
              "/locked/elbow");
  std::filesystem::remove_all(tree.root);
}

// What a client generated from the OpenAPI document may send: the keys the readers take.
TEST(HttpEndpoints, OpenApiListsTheTrajectoriesKeys) {
  const json schemas = api::openapiDocument(http::version())["components"]["schemas"];
  for (const char* type : {"PolynomialTrajectory", "WaypointsTrajectory"})
    for (const char* key : {"at", "samples", "start_qd", "start_qdddd", "goal_qd", "goal_qdddd", "optimize"})
      EXPECT_TRUE(schemas[type]["properties"].contains(key)) << type << " " << key;
  for (const char* type : {"SamplesTrajectory", "BsplineTrajectory", "JointTrajectoryTrajectory", "SimulationTrajectory"})
    EXPECT_TRUE(schemas[type]["properties"].contains("at")) << type;
  for (const char* key : {"q5", "q6", "q7"}) EXPECT_TRUE(schemas["StateTrajectory"]["properties"].contains(key)) << key;
  EXPECT_EQ(schemas["PolynomialTrajectory"]["required"], json({"type", "degree", "start", "goal"}));  // duration: tune_duration may choose it
  EXPECT_TRUE(schemas["ModelDocument"]["properties"]["id"]["nullable"].get<bool>());
}

// OpenAPI 3.0 wants every array schema's items; what the server sends is listed: a mimic
// joint's keys in the model document, an infeasible design's report in the error, the
// transport's statuses on every operation.
TEST(HttpEndpoints, OpenApiIsWellFormedAndListsWhatTheServerSends) {
  const json doc = api::openapiDocument(http::version());
  std::vector<std::string> itemless;
  std::function<void(const json&, const std::string&)> walk = [&](const json& node, const std::string& at) {
    if (node.is_object()) {
      if (node.value("type", json()) == "array" && !node.contains("items")) itemless.push_back(at);
      for (const auto& [key, value] : node.items()) walk(value, at + "/" + key);
    } else if (node.is_array()) {
      for (std::size_t i = 0; i < node.size(); ++i) walk(node[i], at + "/" + std::to_string(i));
    }
  };
  walk(doc, "");
  EXPECT_EQ(itemless, std::vector<std::string>{});
  const json& schemas = doc["components"]["schemas"];
  const json described = api::urdfDocument({{"urdf", test::gripperUrdf(true)}});
  ASSERT_FALSE(described["mimic"].empty());
  for (const json& key : schemas["ModelDocument"]["properties"]["mimic"]["items"]["required"])
    EXPECT_TRUE(described["mimic"][0].contains(key.get<std::string>())) << key;
  EXPECT_TRUE(schemas["Error"]["properties"]["error"]["properties"].contains("optimization"));
  for (const auto& [path, item] : doc["paths"].items())
    for (const auto& [method, operation] : item.items())
      for (const char* status : {"400", "414", "416", "431"}) EXPECT_TRUE(operation["responses"].contains(status)) << path << " " << method << " " << status;
}

TEST(HttpEndpoints, OpenApiDescribesOutputsAndPrecision) {
  const json schemas = api::openapiDocument(http::version())["components"]["schemas"];
  const json& properties = schemas["EnergyRequest"]["properties"];
  std::vector<std::string> outputs = api::seriesKeys(6);
  for (const std::string& key : api::requestedOnlyOutputs()) outputs.push_back(key);
  EXPECT_EQ(properties["outputs"]["items"]["enum"], json(outputs));
  EXPECT_EQ(properties["precision"]["minimum"], 1);
  EXPECT_EQ(properties["precision"]["maximum"], 17);
  json request = pendulumRequest();
  request["outputs"] = json::array();
  const json bare = api::energy(request, catalog());
  for (const json& key : schemas["EnergyResponse"]["required"]) EXPECT_TRUE(bare.contains(key.get<std::string>())) << key;
  EXPECT_EQ(bare.size(), schemas["EnergyResponse"]["required"].size()) << bare.dump().substr(0, 300);
  for (const json& key : properties["outputs"]["items"]["enum"])
    EXPECT_TRUE(schemas["EnergyResponse"]["properties"].contains(key.get<std::string>())) << key;
}

// POST /api/v1/render answers a PNG of the requested size, and names a bad field.
TEST(HttpEndpoints, RenderAnswersAPngOfThePose) {
  auto c = shared().client();
  const auto ok = post(*c, "/api/v1/render", json{{"model", "fanuc_lrmate200ic5h"}, {"q", {0, 0, 1.0, 0, 0}}, {"width", 120}, {"height", 90}}.dump());
  ASSERT_TRUE(ok);
  ASSERT_EQ(ok->status, 200);
  EXPECT_EQ(ok->get_header_value("Content-Type"), "image/png");
  ASSERT_GT(ok->body.size(), 24u);
  EXPECT_EQ(ok->body.substr(1, 3), "PNG");
  const auto be32 = [&](std::size_t at) {
    return (unsigned(static_cast<unsigned char>(ok->body[at])) << 24) | (unsigned(static_cast<unsigned char>(ok->body[at + 1])) << 16) |
           (unsigned(static_cast<unsigned char>(ok->body[at + 2])) << 8) | unsigned(static_cast<unsigned char>(ok->body[at + 3]));
  };
  EXPECT_EQ(be32(16), 120u);  // IHDR width
  EXPECT_EQ(be32(20), 90u);   // IHDR height
  const auto bad = post(*c, "/api/v1/render", json{{"model", "fanuc_lrmate200ic5h"}, {"q", {0, 0}}}.dump());
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 422);
  EXPECT_EQ(json::parse(bad->body)["error"]["field"], "/q");
  const auto path = post(*c, "/api/v1/render", json{{"model", "/etc/passwd.urdf"}, {"q", {0}}}.dump());
  ASSERT_TRUE(path);
  EXPECT_EQ(path->status, 404);
  // An energy request's keys of a move are not read by one pose: refused, not ignored. A pose or
  // a camera beyond any robot's reach (a blank picture) is a 422 at its field.
  const json pendulum = {{"model", "pendulum"}, {"q", {0.3}}, {"width", 32}, {"height", 24}};
  for (const char* key : {"orders", "trajectory", "tune_duration", "outputs", "precision"}) {
    json withKey = pendulum;
    withKey[key] = "x";
    expectError(post(*c, "/api/v1/render", withKey.dump()), 400, "unknown_field", std::string("/") + key);
  }
  json far = pendulum;
  far["q"] = {1e300};
  expectError(post(*c, "/api/v1/render", far.dump()), 422, "invalid_value", "/q/0");
  far = pendulum;
  far["camera"] = {{"target", {1e300, 0, 0}}};
  expectError(post(*c, "/api/v1/render", far.dump()), 422, "invalid_value", "/camera/target/0");
  far["camera"] = {{"distance", 1e7}};
  const auto distant = post(*c, "/api/v1/render", far.dump());
  ASSERT_TRUE(distant);
  EXPECT_NE(distant->body.find("expected a distance in (0, 1000000.0] m"), std::string::npos) << distant->body;
  // a preset's robot with a pose: its move's keys came from the preset, not the client
  const auto seed = post(*c, "/api/v1/render", json{{"preset", "negrean2015"}, {"q", {0, 0, 0.5, 0, 0}}, {"width", 32}, {"height", 24}}.dump());
  ASSERT_TRUE(seed);
  EXPECT_EQ(seed->status, 200) << seed->body;
}

// A one-joint robot whose link is drawn with the mesh `uri`.
std::string urdfWithMesh(const std::string& uri) {
  return R"(<robot name="probe"><link name="base"/>
<link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
<visual><geometry><mesh filename=")" + uri + R"("/></geometry></visual></link>
<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>)";
}

// What the server's mesh messages say over HTTP: the URI, not where the server looked (its
// folders as given, relative or not, and the notes about them), nor other absolute paths.
TEST(HttpEndpoints, MeshMessagesLeaveOutTheServersFolders) {
  EXPECT_EQ(http::withoutServerPaths("link 'arm': mesh URI package://nopkg/m.stl: no such file; tried ws/src/nopkg/m.stl, /opt/ws/nopkg/m.stl; "
                                     "no folder above /home/me/robot holds package nopkg"),
            "link 'arm': mesh URI package://nopkg/m.stl: no such file in the folders this server was given");
  EXPECT_EQ(http::withoutServerPaths("mesh URI m.stl: no such file; tried nothing (relative URI and no URDF directory)"),
            "mesh URI m.stl: no such file; tried nothing (relative URI and no URDF directory)");
  EXPECT_EQ(http::withoutServerPaths("cannot read file:///srv/robots/arm.dae: bad header"), "cannot read file://…/arm.dae: bad header");
  EXPECT_EQ(http::withoutServerPaths("cannot read file://localhost/srv/arm.dae"), "cannot read file://localhost…/arm.dae");
  EXPECT_EQ(http::withoutServerPaths("\"/srv/a/b.stl\" (binary STL) is empty"), "\"…/b.stl\" (binary STL) is empty");
  EXPECT_EQ(http::withoutServerPaths("speed 2 m/s at /"), "speed 2 m/s at /");
}

// A mesh URI of 40 kB (its message is the client's own text): the picture, its header within
// its budget, and the server still answering.
TEST(HttpEndpoints, ALongMeshUriIsNamedWithinTheHeadersBudget) {
  auto c = shared().client();
  std::string uri = "package://demo/x /";
  for (int i = 0; i < 20000; ++i) uri += "a/";
  uri += "b.stl";
  const auto r = post(*c, "/api/v1/render", json{{"urdf", urdfWithMesh(uri)}, {"q", {0}}, {"width", 32}, {"height", 24}}.dump());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body.substr(0, 300);
  EXPECT_LT(r->get_header_value("X-Appell-Missing-Meshes").size(), 2100u);
  expectHealthy(shared());
}

// An inline URDF may not make the server open a file of its choosing: every way to name a
// mesh outside the bundled models is a 422 naming the mesh, whether the file exists or not.
TEST(HttpEndpoints, RenderOpensNoMeshOutsideTheModels) {
  // A real mesh outside the models directory, which the server process can read.
  const std::filesystem::path outside = test::scratchDirectory() / "appell_http_outside.stl";
  std::filesystem::copy_file(APPELL_SOURCE_DIR "/models/fanuc_lrmate200ic5h/meshes/link_1.stl", outside,
                             std::filesystem::copy_options::overwrite_existing);
  std::string escaped = "file://" + outside.string();
  escaped.replace(escaped.find("appell_http"), 1, "%61");
  std::string traversal = "package://fanuc_lrmate200ic5h";
  const std::filesystem::path models = std::filesystem::path(APPELL_SOURCE_DIR "/models").lexically_normal();
  for (auto part = models.begin(); part != models.end(); ++part) traversal += "/..";  // up to the root
  traversal += outside.string();
  auto c = shared().client();
  for (const std::string& uri : {"file://" + outside.string(), "file://localhost" + outside.string(), escaped,
                                 outside.string(), traversal, std::string("file:///etc/passwd.stl")}) {
    const auto r = post(*c, "/api/v1/render", json{{"urdf", urdfWithMesh(uri)}, {"q", {0}}, {"width", 64}, {"height", 48}}.dump());
    expectError(r, 422, "mesh_not_allowed", "/urdf");
    ASSERT_TRUE(r);
    EXPECT_NE(json::parse(r->body)["error"]["message"].get<std::string>().find("link 'arm'"), std::string::npos) << uri;
  }
  // A bundled package's mesh is drawn.
  const auto ok = post(*c, "/api/v1/render",
                       json{{"urdf", urdfWithMesh("package://fanuc_lrmate200ic5h/meshes/link_1.stl")}, {"q", {0}},
                            {"width", 64}, {"height", 48}}.dump());
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200) << ok->body.substr(0, 300);
  EXPECT_FALSE(ok->has_header("X-Appell-Missing-Meshes"));
  std::filesystem::remove(outside);
}

// A mesh the models directory lacks is drawn as its link's inertia box, and the PNG's header
// names it (a JSON array of messages), as the CLI's warnings do.
TEST(HttpEndpoints, RenderNamesTheMeshesItLacks) {
  auto c = shared().client();
  const auto r = post(*c, "/api/v1/render",
                      json{{"urdf", urdfWithMesh("package://fanuc_lrmate200ic5h/meshes/no_such_link.stl")}, {"q", {0}},
                           {"width", 64}, {"height", 48}}.dump());
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
  EXPECT_EQ(r->body.substr(1, 3), "PNG");
  const json missing = json::parse(r->get_header_value("X-Appell-Missing-Meshes"));
  ASSERT_EQ(missing.size(), 1u) << missing;
  EXPECT_NE(missing[0].get<std::string>().find("link 'arm'"), std::string::npos) << missing;
  EXPECT_NE(missing[0].get<std::string>().find("no_such_link.stl"), std::string::npos) << missing;
  // Thousands missing: the header stays within 2 KiB (proxies refuse longer heads) and counts the rest.
  std::string many = R"(<robot name="many"><link name="base"/><link name="arm"><inertial><mass value="1"/>)"
                     R"(<inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>)";
  for (int k = 0; k < 500; ++k)
    many += R"(<visual><geometry><mesh filename="package://fanuc_lrmate200ic5h/meshes/none_)" + std::to_string(k) + R"(.stl"/></geometry></visual>)";
  many += R"(</link><joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>)";
  const auto lots = post(*c, "/api/v1/render", json{{"urdf", many}, {"q", {0}}, {"width", 32}, {"height", 32}}.dump());
  ASSERT_TRUE(lots);
  ASSERT_EQ(lots->status, 200) << lots->body.substr(0, 300);
  const std::string header = lots->get_header_value("X-Appell-Missing-Meshes");
  EXPECT_LE(header.size(), 2048u);
  const json listed = json::parse(header);
  ASSERT_GE(listed.size(), 2u);
  EXPECT_EQ(listed.back(), "... and " + std::to_string(500 - (listed.size() - 1)) + " more");
}

// 2,000 sphere visuals once took 14 s and 2 GB to draw: a render has a visual and a triangle budget.
TEST(HttpEndpoints, RenderRefusesRobotsAboveTheVisualBudget) {
  const auto robotOf = [](const std::string& geometry) {
    std::string visuals;
    for (int k = 0; k < 2000; ++k) visuals += "<visual><geometry>" + geometry + "</geometry></visual>";
    return R"(<robot name="many"><link name="base"/><link name="arm">)" + visuals + R"(</link>
<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>)";
  };
  auto c = shared().client();
  // 2,000 boxes (12 triangles each): too many visuals; 2,000 spheres (2,208 each): too many
  // triangles, said once the 2,000,000 are passed (about 900 spheres in).
  expectError(post(*c, "/api/v1/render", json{{"urdf", robotOf(R"(<box size="0.01 0.01 0.01"/>)")}, {"q", {0}}, {"width", 64}, {"height", 48}}.dump()),
              422, "too_many_visuals", "/urdf");
  expectError(post(*c, "/api/v1/render", json{{"urdf", robotOf(R"(<sphere radius="0.01"/>)")}, {"q", {0}}, {"width", 64}, {"height", 48}}.dump()),
              422, "too_many_triangles", "/urdf");
}

// --- errors -------------------------------------------------------------------------------

TEST(HttpErrors, UnknownRoutesAre404AndWrongMethods405WithAllow) {
  auto c = shared().client();
  expectError(c->Get("/api/v1/nothing"), 404, "not_found", "");
  expectError(c->Get("/api/v2/health"), 404, "not_found");
  expectError(c->Get("/no/such/file.js"), 404, "not_found");

  const auto put = c->Put("/api/v1/health", "{}", "application/json");
  expectError(put, 405, "method_not_allowed");
  EXPECT_EQ(put->get_header_value("Allow"), "GET, HEAD, OPTIONS");
  const auto get = c->Get("/api/v1/energy");
  expectError(get, 405, "method_not_allowed");
  EXPECT_EQ(get->get_header_value("Allow"), "POST, OPTIONS");
  expectError(c->Delete("/api/v1/models/pendulum"), 405, "method_not_allowed");
  expectError(c->Post("/api/v1/models", "{}", "application/json"), 405, "method_not_allowed");
  expectError(c->Patch("/api/v1/presets", "{}", "application/json"), 405, "method_not_allowed");

  const auto options = c->Options("/api/v1/energy");
  ASSERT_TRUE(options);
  EXPECT_EQ(options->status, 204);
  EXPECT_EQ(options->get_header_value("Allow"), "POST, OPTIONS");
  EXPECT_FALSE(options->has_header("Access-Control-Allow-Origin"));
}

TEST(HttpErrors, BodiesAboveTheLimitAre413) {
  http::ServerOptions options = testOptions();
  options.limits.maxBodyBytes = 64 * 1024;
  LiveServer server(options);
  auto c = server.client();
  json big = armRequest();
  big["comment"] = std::string(100 * 1024, 'x');
  expectError(post(*c, "/api/v1/energy", big.dump()), 413, "payload_too_large");
  expectHealthy(server);

  // Chunked: no Content-Length, the server counts.
  const int fd = connectTo(server.port());
  ASSERT_GE(fd, 0);
  std::string request = "POST /api/v1/energy HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n";
  const std::string chunk(8 * 1024, ' ');
  for (int i = 0; i < 12; ++i) request += "2000\r\n" + chunk + "\r\n";
  request += "0\r\n\r\n";
  sendAll(fd, request);
  bool closed = false;
  const std::string answer = readUntilClosed(fd, 5s, closed);
  ::close(fd);
  EXPECT_EQ(answer.rfind("HTTP/1.1 413", 0), 0u) << answer.substr(0, 200);
  EXPECT_NE(answer.find("payload_too_large"), std::string::npos);
  expectHealthy(server);

  // Expect: 100-continue: refused before the body is sent; a good request gets its 100 first.
  const auto expect = [&](const std::string& headers) {
    const int e = connectTo(server.port());
    sendAll(e, "POST /api/v1/energy HTTP/1.1\r\nHost: x\r\nExpect: 100-continue\r\n" + headers + "\r\n");
    bool closedE = false;
    std::string first = readUntilClosed(e, 300ms, closedE);
    return std::pair<int, std::string>(e, first);
  };
  auto [bigFd, bigAnswer] = expect("Content-Type: application/json\r\nContent-Length: 10000000\r\n");
  ::close(bigFd);
  EXPECT_EQ(bigAnswer.rfind("HTTP/1.1 413", 0), 0u) << bigAnswer.substr(0, 200);
  EXPECT_NE(bigAnswer.find("payload_too_large"), std::string::npos);
  auto [textFd, textAnswer] = expect("Content-Type: text/plain\r\nContent-Length: 10\r\n");
  ::close(textFd);
  EXPECT_EQ(textAnswer.rfind("HTTP/1.1 415", 0), 0u) << textAnswer.substr(0, 200);
  const std::string body = pendulumRequest().dump();
  auto [good, goodAnswer] = expect("Content-Type: application/json\r\nConnection: close\r\nContent-Length: " + std::to_string(body.size()) + "\r\n");
  EXPECT_EQ(goodAnswer.rfind("HTTP/1.1 100 Continue", 0), 0u) << goodAnswer.substr(0, 200);
  sendAll(good, body);
  bool goodClosed = false;
  const std::string rest = readUntilClosed(good, 10s, goodClosed);
  ::close(good);
  EXPECT_EQ(rest.rfind("HTTP/1.1 200", 0), 0u) << rest.substr(0, 200);

  // No Content-Length and no Transfer-Encoding: no body (RFC 9112 §6.3), a 400 at once, not
  // after the read timeout.
  const int bare = connectTo(server.port());
  sendAll(bare, "POST /api/v1/energy HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Type: application/json\r\n\r\n");
  bool bareClosed = false;
  const auto sent = std::chrono::steady_clock::now();
  const std::string bareAnswer = readUntilClosed(bare, 2s, bareClosed);
  EXPECT_LT(std::chrono::steady_clock::now() - sent, 2s) << "waited for a body";
  ::close(bare);
  EXPECT_EQ(bareAnswer.rfind("HTTP/1.1 400", 0), 0u) << bareAnswer.substr(0, 200);
  EXPECT_NE(bareAnswer.find("the request is empty"), std::string::npos) << bareAnswer.substr(0, 400);
}

TEST(HttpErrors, EveryStatusWithItsBody) {
  auto c = shared().client();
  json negative = armRequest();
  negative["trajectory"]["duration"] = -1;
  expectError(post(*c, "/api/v1/energy", negative.dump()), 422, "invalid_value", "/trajectory/duration");
  json text = armRequest();
  text["trajectory"]["duration"] = "0.8";
  expectError(post(*c, "/api/v1/energy", text.dump()), 400, "invalid_field", "/trajectory/duration");
  expectError(post(*c, "/api/v1/energy", R"({"urdf": )"), 400, "invalid_json", "/urdf");
  expectError(post(*c, "/api/v1/energy", "[1, 2]"), 400, "invalid_field", "/");
  expectError(post(*c, "/api/v1/energy", "{\"model\": \"pend\xFFulum\"}"), 400, "invalid_utf8", "");
  expectError(post(*c, "/api/v1/energy", armRequest().dump(), "text/plain"), 415, "unsupported_media_type");
  expectError(post(*c, "/api/v1/energy", armRequest().dump(), "application/x-www-form-urlencoded"), 415, "unsupported_media_type");

  // Robots: a file path is not a bundled id over HTTP; limits on URDF size and joints.
  json path = pendulumRequest();
  path["model"] = "models/pendulum/pendulum.urdf";
  expectError(post(*c, "/api/v1/energy", path.dump()), 404, "unknown_model", "/model");
  json unknown = pendulumRequest();
  unknown["model"] = "no_such_robot";
  expectError(post(*c, "/api/v1/energy", unknown.dump()), 404, "unknown_model", "/model");
  json huge = armRequest();
  huge["urdf"] = test::sixAxisArmUrdf() + "<!--" + std::string(1024 * 1024, 'x') + "-->";
  expectError(post(*c, "/api/v1/energy", huge.dump()), 413, "payload_too_large", "/urdf");
  json chain = armRequest();
  chain["urdf"] = test::randomChainUrdf(65, 3);
  chain["trajectory"] = {{"type", "state"}, {"q", std::vector<double>(65, 0.0)}};
  expectError(post(*c, "/api/v1/energy", chain.dump()), 422, "too_many_joints", "/urdf");
  json broken = armRequest();
  broken["urdf"] = "<robot name='r'><link name='a'/><joint name='j' type='revolute'></robot>";
  expectError(post(*c, "/api/v1/energy", broken.dump()), 422, "invalid_urdf", "/urdf");
  json samples = armRequest(100'001);
  expectError(post(*c, "/api/v1/energy", samples.dump()), 422, "invalid_value", "/trajectory/samples");
}

TEST(HttpErrors, BadOutputsAndPrecisionNameTheField) {
  auto c = shared().client();
  const auto with = [](const char* key, const json& value) {
    json request = pendulumRequest();
    request[key] = value;
    return request.dump();
  };
  expectError(post(*c, "/api/v1/energy", with("outputs", "energy")), 400, "invalid_field", "/outputs");
  expectError(post(*c, "/api/v1/energy", with("outputs", {"energy", nullptr})), 400, "invalid_field", "/outputs/1");
  expectError(post(*c, "/api/v1/energy", with("outputs", {"q", "torque"})), 422, "invalid_value", "/outputs/1");
  expectError(post(*c, "/api/v1/energy", with("outputs", {"qd", "energy", "qd"})), 422, "invalid_value", "/outputs/2");
  expectError(post(*c, "/api/v1/energy", with("precision", 0)), 422, "invalid_value", "/precision");
  expectError(post(*c, "/api/v1/energy", with("precision", 18)), 422, "invalid_value", "/precision");
  expectError(post(*c, "/api/v1/energy", with("precision", 6.5)), 400, "invalid_field", "/precision");
  expectError(post(*c, "/api/v1/energy", with("precision", "6")), 400, "invalid_field", "/precision");
  const auto unknown = post(*c, "/api/v1/energy", with("outputs", {"torque"}));
  ASSERT_TRUE(unknown);
  const std::string message = errorOf(unknown->body)["message"];
  for (const char* name : {"qdddd", "energy_highest", "energy_gradient", "generalized_force"})
    EXPECT_NE(message.find(name), std::string::npos) << message;
}

TEST(HttpErrors, ASmallerJointLimitHoldsForBundledModelsToo) {
  http::ServerOptions options = testOptions();
  options.limits.maxJoints = 2;
  LiveServer server(options);
  auto c = server.client();
  expectError(post(*c, "/api/v1/energy", armRequest().dump()), 422, "too_many_joints", "/urdf");
  const auto pendulum = post(*c, "/api/v1/energy", pendulumRequest().dump());
  ASSERT_TRUE(pendulum);
  EXPECT_EQ(pendulum->status, 200);
  json fanuc = {{"preset", api::presetList()[0]["id"]}};
  expectError(post(*c, "/api/v1/energy", fanuc.dump()), 422, "too_many_joints", "/model");
}

// Each bad input gets its 4xx, and the server keeps serving.
TEST(HttpErrors, ACorpusOfBadInputs) {
  LiveServer& server = shared();
  auto c = server.client();
  const std::string arm = armRequest().dump();
  std::string longArray = R"({"model": "pendulum", "trajectory": {"type": "state", "q": [)";
  for (int i = 0; i < 200'000; ++i) longArray += i ? ",0" : "0";
  longArray += "]}}";
  std::string tooLong = R"({"model": "pendulum", "gravity": [)";
  for (int i = 0; i < 1'100'000; ++i) tooLong += i ? ",0" : "0";
  tooLong += "]}";
  json manySamples = pendulumRequest();
  manySamples["trajectory"]["samples"] = 10'000'000;
  json stringOrders = pendulumRequest();
  stringOrders["orders"] = {"0", "1"};
  json stringGravity = pendulumRequest();
  stringGravity["gravity"] = "down";
  json noTrajectory = pendulumRequest();
  noTrajectory.erase("trajectory");
  json both = armRequest();
  both["model"] = "pendulum";

  struct Case {
    std::string name, body;
    int status;
    std::string code;
    std::string contentType = "application/json";
  };
  const std::vector<Case> cases = {
      {"empty", "", 400, "invalid_json"},
      {"whitespace", "  \n", 400, "invalid_json"},
      {"truncated", arm.substr(0, arm.size() / 2), 400, "invalid_json"},
      {"truncated string", R"({"model": "pend)", 400, "invalid_json"},
      {"trailing garbage", arm + "}", 400, "invalid_json"},
      {"10,000 deep arrays", std::string(10'000, '[') + std::string(10'000, ']'), 400, "too_deep"},
      {"10,000 deep objects", [] {
         std::string s;
         for (int i = 0; i < 10'000; ++i) s += "{\"a\":";
         return s + "1" + std::string(10'000, '}');
       }(), 400, "too_deep"},
      {"unclosed deep", std::string(100'000, '['), 400, "too_deep"},
      {"NaN", R"({"model": "pendulum", "gravity": [NaN, 0, 0]})", 400, "invalid_json"},
      {"Infinity", R"({"model": "pendulum", "gravity": [Infinity, 0, 0]})", 400, "invalid_json"},
      {"overflow", R"({"model": "pendulum", "gravity": [1e999, 0, 0]})", 400, "invalid_json"},
      {"invalid UTF-8", "{\"model\": \"\xC0\xAF\"}", 400, "invalid_utf8"},
      {"surrogate bytes", "{\"model\": \"\xED\xA0\x80\"}", 400, "invalid_utf8"},
      {"lone surrogate escape", R"({"model": "\udc00"})", 400, "invalid_json"},
      {"a number", "42", 400, "invalid_field"},
      {"a string", "\"energy\"", 400, "invalid_field"},
      {"null", "null", 400, "invalid_field"},
      {"strings for numbers", stringOrders.dump(), 400, "invalid_field"},
      {"string for a vector", stringGravity.dump(), 400, "invalid_field"},
      {"missing trajectory", noTrajectory.dump(), 400, "missing_field"},
      {"model and urdf", both.dump(), 400, "missing_field"},
      {"200,000 joint values", longArray, 422, "invalid_value"},
      {"10 million samples", manySamples.dump(), 422, "invalid_value"},
      {"body above 2 MiB", tooLong, 413, "payload_too_large"},
      {"form encoded", arm, 415, "unsupported_media_type", "application/x-www-form-urlencoded"},
      {"text", arm, 415, "unsupported_media_type", "text/plain"},
      {"latin-1 JSON", arm, 415, "unsupported_media_type", "application/json; charset=iso-8859-1"},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    expectError(post(*c, "/api/v1/energy", k.body, k.contentType), k.status, k.code);
    expectHealthy(server);
  }

  // Malformed HTTP itself, on raw sockets.
  for (const std::string& raw : {std::string("FOO /api/v1/health HTTP/1.1\r\nHost: x\r\n\r\n"),
                                 std::string("GET /api/v1/health HTTP/9.9\r\nHost: x\r\n\r\n"),
                                 std::string("garbage\r\n\r\n"),
                                 "GET /" + std::string(20'000, 'a') + " HTTP/1.1\r\nHost: x\r\n\r\n"}) {
    const int fd = connectTo(server.port());
    ASSERT_GE(fd, 0);
    sendAll(fd, raw);  // no half-close: httplib 0.11.4 then drops the answer
    bool closed = false;
    const std::string answer = readUntilClosed(fd, 5s, closed);
    ::close(fd);
    EXPECT_TRUE(answer.rfind("HTTP/1.1 400", 0) == 0 || answer.rfind("HTTP/1.1 414", 0) == 0) << answer.substr(0, 100);
    EXPECT_NE(answer.find("{\"error\":"), std::string::npos) << answer.substr(0, 300);
    expectHealthy(server);
  }
}

// --- load, timeouts, shutdown -------------------------------------------------------------

TEST(HttpLoad, SixteenClientsTimesAHundredMixedRequests) {
  LiveServer server;
  const std::string healthBody = json({{"status", "ok"}, {"version", http::version()}}).dump();
  const json models = api::modelList(catalog());
  const json pendulum = api::modelDocument(catalog(), "pendulum");
  const json presets = api::presetList();
  const json armEnergy = api::energy(armRequest(5), catalog());
  const json pendulumEnergy = api::energy(pendulumRequest(), catalog());
  const auto [meshModel, meshName] = someMesh();

  std::atomic<int> failures{0}, done{0};
  std::mutex messagesMutex;
  std::vector<std::string> messages;
  const auto fail = [&](const std::string& what) {
    ++failures;
    std::lock_guard lock(messagesMutex);
    if (messages.size() < 10) messages.push_back(what);
  };
  std::vector<std::thread> clients;
  for (int t = 0; t < 16; ++t) {
    clients.emplace_back([&, t] {
      auto c = server.client();
      c->set_keep_alive(t % 2 == 0);
      for (int i = 0; i < 100; ++i) {
        const int kind = (t + i) % 8;
        std::optional<httplib::Result> result;
        int status = 200;
        std::function<bool(const std::string&)> check;
        switch (kind) {
          case 0: result.emplace(c->Get("/api/v1/health")), check = [&](const std::string& b) { return b == healthBody; }; break;
          case 1: result.emplace(c->Get("/api/v1/models")), check = [&](const std::string& b) { return json::parse(b) == models; }; break;
          case 2: result.emplace(c->Get("/api/v1/models/pendulum")), check = [&](const std::string& b) { return json::parse(b) == pendulum; }; break;
          case 3: result.emplace(post(*c, "/api/v1/energy", armRequest(5).dump())), check = [&](const std::string& b) { return json::parse(b) == armEnergy; }; break;
          case 4: result.emplace(post(*c, "/api/v1/energy", pendulumRequest().dump())), check = [&](const std::string& b) { return json::parse(b) == pendulumEnergy; }; break;
          case 5: result.emplace(c->Get("/api/v1/presets")), check = [&](const std::string& b) { return json::parse(b) == presets; }; break;
          case 6:
            result.emplace(post(*c, "/api/v1/energy", "{\"model\": ")), status = 400;
            check = [](const std::string& b) { return json::parse(b)["error"]["code"] == "invalid_json"; };
            break;
          default:
            if (meshModel.empty()) {
              result.emplace(c->Get("/api/v1/nowhere")), status = 404;
              check = [](const std::string& b) { return json::parse(b)["error"]["code"] == "not_found"; };
            } else {
              result.emplace(c->Get(("/api/v1/models/" + meshModel + "/meshes/" + meshName).c_str()));
              check = [&](const std::string& b) { return b == catalog().meshGlb(meshModel, meshName)->bytes; };
            }
        }
        const httplib::Result& r = *result;
        if (!r) {
          fail("client " + std::to_string(t) + " request " + std::to_string(i) + ": " + httplib::to_string(r.error()));
        } else if (r->status != status || !check(r->body)) {
          fail("client " + std::to_string(t) + " kind " + std::to_string(kind) + ": status " + std::to_string(r->status));
        }
        ++done;
      }
    });
  }
  for (auto& client : clients) client.join();
  EXPECT_EQ(done, 1600);
  EXPECT_EQ(failures, 0) << (messages.empty() ? "" : messages[0]);
}

TEST(HttpTimeouts, AStalledClientBlocksNoOneAndIsDropped) {
  http::ServerOptions options = testOptions();
  options.threads = 4;
  LiveServer server(options);  // read timeout 1 s, keep-alive 1 s
  // One stalls inside the body, one inside the headers.
  const int body = connectTo(server.port()), headers = connectTo(server.port());
  ASSERT_GE(body, 0);
  ASSERT_GE(headers, 0);
  sendAll(body, "POST /api/v1/energy HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n{\"mod");
  sendAll(headers, "GET /api/v1/health HTTP/1.1\r\nHost: x\r\n");
  const auto start = Clock::now();

  auto c = server.client();
  for (int i = 0; i < 20; ++i) {
    const auto t0 = Clock::now();
    const auto r = c->Get("/api/v1/health");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_LT(Clock::now() - t0, 500ms) << "request " << i << " waited for the stalled clients";
  }
  for (const int fd : {body, headers}) {
    bool closed = false;
    const std::string answer = readUntilClosed(fd, 10s, closed);
    const auto elapsed = Clock::now() - start;
    ::close(fd);
    EXPECT_TRUE(closed) << "the stalled client was not dropped";
    EXPECT_GE(elapsed, 900ms);
    EXPECT_LT(elapsed, 5s);
    EXPECT_EQ(answer.rfind("HTTP/1.1 400", 0), 0u) << answer.substr(0, 100);
  }
  expectHealthy(server);
}

TEST(HttpTimeouts, AnIdleKeepAliveConnectionIsClosed) {
  LiveServer server;  // keep-alive 1 s
  const int fd = connectTo(server.port());
  ASSERT_GE(fd, 0);
  sendAll(fd, "GET /api/v1/health HTTP/1.1\r\nHost: x\r\n\r\n");
  const auto start = Clock::now();
  bool closed = false;
  const std::string answer = readUntilClosed(fd, 10s, closed);
  const auto elapsed = Clock::now() - start;
  ::close(fd);
  EXPECT_EQ(answer.rfind("HTTP/1.1 200", 0), 0u);
  EXPECT_NE(answer.find("Keep-Alive: timeout=1"), std::string::npos);
  EXPECT_TRUE(closed);
  EXPECT_GE(elapsed, 900ms);
  EXPECT_LT(elapsed, 4s);
}

// Clients that send their request head one byte at a time, each byte within the read timeout
// (what a per-read timeout alone never ends), from one thread until stopped or closed.
class TricklingClients {
 public:
  TricklingClients(int port, int count) {
    for (int i = 0; i < count; ++i) {
      const int fd = connectTo(port);
      if (fd < 0) continue;
      sendAll(fd, "GET /api/v1/health HTTP/1.1\r\nHost: x\r\nX-Slow: ");
      fds_.push_back(fd);
    }
    thread_ = std::thread([this] {
      while (!stop_) {
        for (const int fd : fds_) ::send(fd, "a", 1, MSG_NOSIGNAL | MSG_DONTWAIT);
        std::this_thread::sleep_for(200ms);
      }
    });
  }
  ~TricklingClients() {
    stop_ = true;
    thread_.join();
    for (const int fd : fds_) ::close(fd);
  }
  int opened() const { return static_cast<int>(fds_.size()); }
  // How many the server has closed (a read gives end of file or an error), waiting up to `limit`.
  int closedWithin(std::chrono::milliseconds limit) const {
    const auto deadline = Clock::now() + limit;
    int closed = 0;
    std::vector<bool> done(fds_.size(), false);
    while (Clock::now() < deadline && closed < opened()) {
      for (std::size_t i = 0; i < fds_.size(); ++i) {
        if (done[i]) continue;
        pollfd p{fds_[i], POLLIN, 0};
        char buffer[4096];
        if (::poll(&p, 1, 0) > 0 && ::recv(fds_[i], buffer, sizeof buffer, MSG_DONTWAIT) <= 0) done[i] = true, ++closed;
      }
      std::this_thread::sleep_for(20ms);
    }
    return closed;
  }

 private:
  std::vector<int> fds_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// 200 connections trickling their heads hold 200 sleeping threads, not the workers: a normal
// client is answered at once, and the deadline for a request's head closes them all.
TEST(HttpTimeouts, TwoHundredTricklingClientsDelayNoOneAndMeetTheDeadline) {
  http::ServerOptions options = testOptions();
  options.threads = 4;
  options.maxConnectionsPerClient = 0;  // all of them come from 127.0.0.1
  options.requestDeadline = 3s;
  LiveServer server(options);
  TricklingClients slow(server.port(), 200);
  ASSERT_EQ(slow.opened(), 200);
  const auto start = Clock::now();
  std::this_thread::sleep_for(300ms);
  auto c = server.client();
  for (int i = 0; i < 10; ++i) {
    const auto t0 = Clock::now();
    const auto r = i % 2 == 0 ? c->Get("/api/v1/health") : post(*c, "/api/v1/energy", armRequest().dump());
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_LT(Clock::now() - t0, 1s) << "request " << i << " waited for the trickling clients";
  }
  EXPECT_EQ(slow.closedWithin(6s), 200);
  EXPECT_GE(Clock::now() - start, 2900ms);  // not before their deadline
  expectHealthy(server);
}

// Beyond the cap per client address the newest connections that wait for their request close;
// the oldest keep their place.
TEST(HttpTimeouts, ConnectionsPerClientAddressAreCapped) {
  http::ServerOptions options = testOptions();
  options.maxConnectionsPerClient = 8;
  LiveServer server(options);
  TricklingClients slow(server.port(), 20);
  ASSERT_EQ(slow.opened(), 20);
  EXPECT_EQ(slow.closedWithin(2s), 12);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(slow.closedWithin(100ms), 12);  // the other 8 stay
}

// The deadline is for a request to arrive, not for its answer: a long computation is not cut.
TEST(HttpTimeouts, TheDeadlineDoesNotCutAnAnswer) {
  http::ServerOptions options = testOptions();
  options.requestDeadline = 50ms;  // the watchdog looks every 100 ms
  LiveServer server(options);
  auto c = server.client();
  const json request = {{"preset", api::presetList()[0]["id"]}, {"trajectory", {{"samples", 80'000}}}};
  const auto t0 = Clock::now();
  const auto r = post(*c, "/api/v1/energy", request.dump());
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200);
  EXPECT_GT(Clock::now() - t0, 250ms) << "the request was too quick to test the deadline";
  EXPECT_EQ(json::parse(r->body)["time"].size(), 80'000u);
}

// A streamed response stops being written when its client goes: the access log counts the
// bytes that were sent, a small part of the 135 MB.
TEST(HttpTimeouts, AStreamedResponseStopsWhenItsClientLeaves) {
  LogLines log;
  http::ServerOptions options = testOptions();
  options.accessLog = log.sink();
  LiveServer server(options);
  const int fd = connectTo(server.port());
  ASSERT_GE(fd, 0);
  const std::string body = json{{"preset", "negrean2015"}, {"trajectory", {{"samples", 100'000}}}}.dump();
  sendAll(fd, "POST /api/v1/energy HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: " +
                  std::to_string(body.size()) + "\r\n\r\n" + body);
  std::string head;
  char buffer[65536];
  while (head.size() < 100'000) {  // the first pieces arrive
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    ASSERT_GT(n, 0);
    head.append(buffer, static_cast<std::size_t>(n));
  }
  EXPECT_EQ(head.rfind("HTTP/1.1 200", 0), 0u);
  EXPECT_NE(head.find("Transfer-Encoding: chunked"), std::string::npos);
  ::close(fd);
  const auto deadline = Clock::now() + 30s;
  while (!log.contains("POST /api/v1/energy 200") && Clock::now() < deadline) std::this_thread::sleep_for(10ms);
  std::lock_guard lock(log.mutex);
  ASSERT_FALSE(log.lines.empty());
  const std::smatch bytes = [&] {
    std::smatch m;
    std::regex_search(log.lines.back(), m, std::regex(R"(POST /api/v1/energy 200 (\d+) B)"));
    return m;
  }();
  ASSERT_EQ(bytes.size(), 2u) << log.lines.back();
  EXPECT_LT(std::stoull(bytes[1].str()), 50'000'000ull) << log.lines.back();
}

// The watchdog sees a client close its connection while its request is answered (what stops
// the computation: evaluateSeries asks between blocks of samples).
TEST(HttpTimeouts, TheWatchdogSeesAClientThatLeftWhileAnswered) {
  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(listener, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  ASSERT_EQ(::listen(listener, 4), 0);
  socklen_t length = sizeof address;
  ::getsockname(listener, reinterpret_cast<sockaddr*>(&address), &length);
  const int port = ntohs(address.sin_port);
  http::ConnectionWatchdog watchdog(port, 10s, 0);
  const int leaving = connectTo(port), staying = connectTo(port);
  const int accepted[2] = {::accept(listener, nullptr, nullptr), ::accept(listener, nullptr, nullptr)};
  int ports[2];
  for (int i = 0; i < 2; ++i) {
    sockaddr_in local{};
    socklen_t size = sizeof local;
    ::getsockname(i == 0 ? leaving : staying, reinterpret_cast<sockaddr*>(&local), &size);
    ports[i] = ntohs(local.sin_port);
    watchdog.answering("127.0.0.1", ports[i]);
  }
  std::this_thread::sleep_for(250ms);
  EXPECT_FALSE(watchdog.hasLeft("127.0.0.1", ports[0]));
  ::close(leaving);
  const auto deadline = Clock::now() + 3s;
  while (!watchdog.hasLeft("127.0.0.1", ports[0]) && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
  EXPECT_TRUE(watchdog.hasLeft("127.0.0.1", ports[0]));
  EXPECT_FALSE(watchdog.hasLeft("127.0.0.1", ports[1]));
  for (const int fd : {staying, accepted[0], accepted[1], listener}) ::close(fd);
}

// Stop ends at once whatever the clients do: the trickling heads are closed, not waited for.
TEST(HttpTimeouts, StopEndsWithinTheDeadlineWhateverTheClientsDo) {
  http::ServerOptions options = testOptions();
  options.maxConnectionsPerClient = 0;
  options.requestDeadline = 5s;
  auto server = std::make_unique<LiveServer>(options);
  TricklingClients slow(server->port(), 50);
  std::this_thread::sleep_for(300ms);
  const auto t0 = Clock::now();
  server.reset();  // stop() and join
  EXPECT_LT(Clock::now() - t0, 2s);
  EXPECT_EQ(slow.closedWithin(1s), 50);
}

TEST(HttpTimeouts, StopFinishesTheRequestsInFlight) {
  auto server = std::make_unique<LiveServer>();
  auto c = server->client();
  std::optional<httplib::Result> slow;
  const json request = {{"preset", api::presetList()[0]["id"]}, {"trajectory", {{"samples", 20'000}}}};
  std::thread client([&] { slow.emplace(post(*c, "/api/v1/energy", request.dump())); });
  std::this_thread::sleep_for(200ms);
  server.reset();  // stop() and join
  client.join();
  ASSERT_TRUE(slow && *slow) << httplib::to_string(slow->error());
  EXPECT_EQ((*slow)->status, 200);
  EXPECT_EQ(json::parse((*slow)->body)["time"].size(), 20'000u);
}

// --- compression, CORS, static files, log -------------------------------------------------

TEST(HttpTransport, GzipWhenAcceptedAndNeverBrotli) {
  auto c = shared().client();
  c->set_decompress(false);
  const auto plain = c->Get("/api/v1/openapi.json", {{"Accept-Encoding", "identity"}});
  const auto gzip = c->Get("/api/v1/openapi.json", {{"Accept-Encoding", "gzip, deflate, br"}});
  ASSERT_TRUE(plain);
  ASSERT_TRUE(gzip);
  EXPECT_FALSE(plain->has_header("Content-Encoding"));
  EXPECT_EQ(gzip->get_header_value("Content-Encoding"), "gzip");
  EXPECT_LT(gzip->body.size(), plain->body.size() / 2);
  EXPECT_EQ(gzip->body.substr(0, 2), "\x1f\x8b");
  const auto brOnly = c->Get("/api/v1/openapi.json", {{"Accept-Encoding", "br"}});
  ASSERT_TRUE(brOnly);
  EXPECT_FALSE(brOnly->has_header("Content-Encoding"));
  EXPECT_EQ(brOnly->body, plain->body);

  auto d = shared().client();
  d->set_decompress(true);
  const auto decoded = d->Get("/api/v1/openapi.json", {{"Accept-Encoding", "gzip"}});
  ASSERT_TRUE(decoded);
  EXPECT_EQ(decoded->body, plain->body);
}

// zlib's default level would spend 20 times the evaluation on a large series response.
TEST(HttpTransport, BodiesAboveOneMebibyteAreSentUncompressed) {
  auto c = shared().client();
  c->set_decompress(false);
  const auto energy = [&](int samples) {
    const json request = {{"preset", "negrean2015"}, {"trajectory", {{"samples", samples}}}};
    return c->Post("/api/v1/energy", {{"Accept-Encoding", "gzip"}}, request.dump(), "application/json");
  };
  const auto small = energy(101), large = energy(2001);
  ASSERT_TRUE(small);
  ASSERT_TRUE(large);
  EXPECT_EQ(small->get_header_value("Content-Encoding"), "gzip");
  EXPECT_FALSE(large->has_header("Content-Encoding"));
  EXPECT_GT(large->body.size(), std::size_t{1} << 20);
  EXPECT_EQ(json::parse(large->body)["time"].size(), 2001u);
}

TEST(HttpTransport, CorsOnlyWhenAsked) {
  http::ServerOptions options = testOptions();
  options.corsOrigin = "http://localhost:5173";
  LiveServer server(options);
  auto c = server.client();
  const auto r = c->Get("/api/v1/health", {{"Origin", "http://localhost:5173"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->get_header_value("Access-Control-Allow-Origin"), "http://localhost:5173");
  const auto preflight = c->Options("/api/v1/energy", {{"Origin", "http://localhost:5173"}, {"Access-Control-Request-Method", "POST"},
                                                       {"Access-Control-Request-Headers", "content-type"}});
  ASSERT_TRUE(preflight);
  EXPECT_EQ(preflight->status, 204);
  EXPECT_EQ(preflight->get_header_value("Access-Control-Allow-Origin"), "http://localhost:5173");
  EXPECT_NE(preflight->get_header_value("Access-Control-Allow-Methods").find("POST"), std::string::npos);
  EXPECT_NE(preflight->get_header_value("Access-Control-Allow-Headers").find("Content-Type"), std::string::npos);
  const auto error = c->Get("/api/v1/models/nothing");
  ASSERT_TRUE(error);
  EXPECT_EQ(error->get_header_value("Access-Control-Allow-Origin"), "http://localhost:5173");

  auto plain = shared().client();
  const auto none = plain->Get("/api/v1/health", {{"Origin", "http://localhost:5173"}});
  ASSERT_TRUE(none);
  EXPECT_FALSE(none->has_header("Access-Control-Allow-Origin"));
}

TEST(HttpTransport, StaticFilesWithModuleTypesAndNoWayOut) {
  namespace fs = std::filesystem;
  const fs::path root = test::scratchDirectory() / "static-files";
  const fs::path web = root / "web";
  fs::create_directories(web / "js");
  fs::create_directories(web / "css");
  fs::create_directories(web / "node_modules" / "three" / "build");
  std::ofstream(web / "index.html") << "<!doctype html><title>Appell</title>";
  std::ofstream(web / "js" / "app.mjs") << "export const x = 1;";
  std::ofstream(web / "js" / "lib.js") << "export const y = 2;";
  std::ofstream(web / "css" / "style.css") << "body {}";
  std::ofstream(web / "node_modules" / "three" / "build" / "three.module.js") << "export const z = 3;";
  for (const char* name : {"package.json", "package-lock.json", ".env", "js/.hidden.js", "notes.txt", "node_modules/three/package.json"})
    std::ofstream(web / name) << "NOT-FOR-CLIENTS";
  std::ofstream(root / "secret.txt") << "TOP-SECRET-CONTENT";
  // links in web/ to a file and a folder elsewhere; one to a file inside is served
  fs::create_directories(root / "elsewhere");
  std::ofstream(root / "elsewhere" / "x.js") << "TOP-SECRET-CONTENT";
  fs::create_symlink(root / "secret.txt", web / "js" / "linked.js");
  fs::create_directory_symlink(root / "elsewhere", web / "js" / "linked");
  fs::create_directory_symlink(root / "elsewhere", web / "node_modules" / "three" / "build" / "linked");
  fs::create_symlink(web / "js" / "lib.js", web / "js" / "alias.js");

  http::ServerOptions options = testOptions();
  options.webDirectory = web.string();
  LiveServer server(options);
  EXPECT_TRUE(server.server().servesWeb());
  auto c = server.client();
  const auto check = [&](const std::string& path, const std::string& type, const std::string& body) {
    const auto r = c->Get(path.c_str());
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 200) << path;
    EXPECT_EQ(r->get_header_value("Content-Type"), type) << path;
    EXPECT_EQ(r->body, body) << path;
  };
  check("/", "text/html", "<!doctype html><title>Appell</title>");
  check("/index.html", "text/html", "<!doctype html><title>Appell</title>");
  check("/js/app.mjs", "text/javascript", "export const x = 1;");
  check("/js/lib.js", "text/javascript", "export const y = 2;");
  check("/css/style.css", "text/css", "body {}");
  check("/vendor/three/build/three.module.js", "text/javascript", "export const z = 3;");
  // Only the page's files: no package files, dot files, node_modules/ or other files of web/.
  for (const char* hidden : {"/package.json", "/package-lock.json", "/.env", "/js/.hidden.js", "/notes.txt",
                             "/node_modules/three/build/three.module.js", "/vendor/three/package.json", "/vendor/three/../package.json"}) {
    const auto r = c->Get(hidden);
    ASSERT_TRUE(r) << hidden;
    EXPECT_EQ(r->status, 404) << hidden;
    EXPECT_EQ(r->body.find("NOT-FOR-CLIENTS"), std::string::npos) << hidden;
  }
  expectError(c->Get("/index.html%00.js"), 400, "invalid_path");
  expectError(c->Get("/api/v1/models/%00"), 400, "invalid_path");  // an id cannot hold a NUL (it cut the message short)
  // One byte range at most (1,100 ranges once made a 1.3 GB reply).
  std::string ranges = "bytes=0-";
  for (int k = 0; k < 1100; ++k) ranges += ",0-";
  expectError(c->Get("/index.html", {{"Range", ranges}}), 416, "range_not_satisfiable");
  const auto one = c->Get("/index.html", {{"Range", "bytes=0-8"}});
  ASSERT_TRUE(one);
  EXPECT_EQ(one->status, 206);
  EXPECT_EQ(one->body, "<!doctype");
  check("/js/alias.js", "text/javascript", "export const y = 2;");
  for (const char* escape : {"/../secret.txt", "/js/../../secret.txt", "/%2e%2e/secret.txt", "/..%2fsecret.txt", "/js/%2E%2E/%2E%2E/secret.txt",
                             "/js/linked.js", "/js/linked/x.js", "/vendor/three/build/linked/x.js"}) {
    const auto r = c->Get(escape);
    ASSERT_TRUE(r) << escape;
    EXPECT_EQ(r->status, 404) << escape;
    EXPECT_EQ(r->body.find("TOP-SECRET-CONTENT"), std::string::npos) << escape;
  }
  expectError(c->Get("/missing.js"), 404, "not_found");
  expectError(c->Post("/index.html", "x", "text/plain"), 405, "method_not_allowed");
  // The API still answers next to the files.
  expectHealthy(server);
  // No folder: the API only.
  EXPECT_FALSE(shared().server().servesWeb());
  fs::remove_all(root);
}

// The head of a request is checked before anything else: a Content-Length that is not a
// count of bytes is a 400 (it was a 413), too many header lines a 431 (100,000 were accepted).
TEST(HttpTransport, MalformedHeadsAreRefused) {
  const auto statusOf = [](const std::string& head) {
    const int fd = connectTo(shared().port());
    sendAll(fd, head);
    bool closed = false;
    const std::string reply = readUntilClosed(fd, 5s, closed);
    ::close(fd);
    return reply.substr(0, reply.find("\r\n"));
  };
  for (const char* length : {"-1", "1e3", "0x10", " "})
    EXPECT_EQ(statusOf(std::string("POST /api/v1/energy HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                                   "Content-Length: ") + length + "\r\nConnection: close\r\n\r\n"),
              "HTTP/1.1 400 Bad Request")
        << length;
  // Two lengths, or a length beside chunks: the ways a request is smuggled past a proxy.
  const std::string body = R"({"model": "planar_2r", "trajectory": {"type": "state", "q": [0, 0]}})";
  const std::string post = "POST /api/v1/energy HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nConnection: close\r\n";
  EXPECT_EQ(statusOf(post + "Content-Length: " + std::to_string(body.size()) + "\r\nContent-Length: 5\r\n\r\n" + body),
            "HTTP/1.1 400 Bad Request");
  EXPECT_EQ(statusOf(post + "Content-Length: " + std::to_string(body.size()) + "\r\nTransfer-Encoding: chunked\r\n\r\n" + body),
            "HTTP/1.1 400 Bad Request");
  EXPECT_EQ(statusOf(post + "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body), "HTTP/1.1 200 OK");
  // 100 header lines are read (the limit the README states), 101 are not.
  const auto withLines = [](int lines) {
    std::string head = "GET /api/v1/health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n";
    for (int k = 3; k <= lines; ++k) head += "X-Filler-" + std::to_string(k) + ": y\r\n";
    return head + "\r\n";
  };
  EXPECT_EQ(statusOf(withLines(100)), "HTTP/1.1 200 OK");
  EXPECT_EQ(statusOf(withLines(101)), "HTTP/1.1 431 Request Header Fields Too Large");
  EXPECT_EQ(statusOf(withLines(200)), "HTTP/1.1 431 Request Header Fields Too Large");
  expectHealthy(shared());
}

// A Range header asks for part of a page's file; an API reply is sent whole (a 200 used to
// be cut into the range, with Content-Range, which a client reads as the whole answer).
TEST(HttpTransport, ApiRepliesIgnoreByteRanges) {
  auto c = shared().client();
  const httplib::Headers range = {{"Range", "bytes=0-9"}};
  const auto whole = c->Get("/api/v1/models");
  const auto ranged = c->Get("/api/v1/models", range);
  ASSERT_TRUE(whole && ranged);
  EXPECT_EQ(ranged->status, 200);
  EXPECT_EQ(ranged->body, whole->body);
  EXPECT_FALSE(ranged->has_header("Content-Range"));
  const auto posted = c->Post("/api/v1/energy", range, R"({"model": "planar_2r", "trajectory": {"type": "state", "q": [0, 0]}})",
                              "application/json");
  ASSERT_TRUE(posted);
  EXPECT_EQ(posted->status, 200);
  EXPECT_NO_THROW(json::parse(posted->body)) << posted->body.substr(0, 100);
  const auto two = c->Get("/api/v1/models", {{"Range", "bytes=0-9,20-30"}});
  ASSERT_TRUE(two);
  EXPECT_EQ(two->status, 200);
  EXPECT_EQ(two->body, whole->body);
}

TEST(HttpTransport, OneAccessLineForEachRequest) {
  LogLines log;
  http::ServerOptions options = testOptions();
  options.accessLog = log.sink();
  LiveServer server(options);
  auto c = server.client();
  ASSERT_TRUE(c->Get("/api/v1/health"));
  ASSERT_TRUE(c->Get("/api/v1/nowhere"));
  ASSERT_TRUE(post(*c, "/api/v1/energy", "{"));
  const auto deadline = Clock::now() + 5s;
  // Each line is written after its response is sent, possibly by another worker thread: wait for all.
  while (!(log.contains("GET /api/v1/health 200") && log.contains("GET /api/v1/nowhere 404") &&
           log.contains("POST /api/v1/energy 400")) &&
         Clock::now() < deadline)
    std::this_thread::sleep_for(5ms);
  const std::regex line(R"(appell: 127\.0\.0\.1 GET /api/v1/health 200 \d+ B \d+\.\d ms)");
  bool found = false;
  {
    std::lock_guard lock(log.mutex);
    for (const auto& l : log.lines) found = found || std::regex_match(l, line);
  }
  EXPECT_TRUE(found);
  EXPECT_TRUE(log.contains("GET /api/v1/nowhere 404"));
  EXPECT_TRUE(log.contains("POST /api/v1/energy 400"));
}

// --- `appell serve` -----------------------------------------------------------------------

// kB of a /proc/PID/status line ("VmRSS", "VmHWM").
long statusKb(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + ":", 0) == 0) return std::stol(line.substr(key.size() + 1));
  return -1;
}

// A 100,000-sample request with every output (135 MB of text, 70 MB of series) is streamed:
// the server's peak memory grows by its series and a piece of text, far below the budget.
TEST(ServeCommand, AHundredThousandSampleResponseStaysWithinTheMemoryBudget) {
  ServeProcess process({"--port", "0", "--models", APPELL_SOURCE_DIR "/models", "--quiet"});
  const std::string port = process.waitFor(std::regex(R"(appell: serving http://127\.0\.0\.1:(\d+)/)"), 60s);
  ASSERT_FALSE(port.empty()) << process.err;
  const long before = statusKb(process.pid, "VmRSS");
  ASSERT_GT(before, 0);
  httplib::Client c("127.0.0.1", std::stoi(port));
  c.set_read_timeout(120);
  std::size_t received = 0;
  const auto r = c.Post("/api/v1/energy", json{{"preset", "negrean2015"}, {"trajectory", {{"samples", 100'000}}}}.dump(),
                        "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  received = r->body.size();
  EXPECT_GT(received, 100'000'000u);
  EXPECT_EQ(json::parse(r->body)["time"].size(), 100'000u);
  const double grownMb = (statusKb(process.pid, "VmHWM") - before) / 1024.0;
  EXPECT_LT(grownMb, 256.0) << "above the default --max-response";
  EXPECT_LT(grownMb, 128.0) << "the response text was held whole";
  ASSERT_EQ(::kill(process.pid, SIGTERM), 0);
  EXPECT_EQ(process.wait(20s), 0);
}

// Memory back to the system when the server is idle: four concurrent 50,000-sample requests,
// each on a thread of its own, grow it by hundreds of MB; 2 s after the last reply the server
// holds about what it held before (each thread's heap of glibc's kept its tens of MB).
TEST(ServeCommand, FreedMemoryIsReturnedWhenIdle) {
  ServeProcess process({"--port", "0", "--models", APPELL_SOURCE_DIR "/models", "--quiet"});
  const std::string port = process.waitFor(std::regex(R"(appell: serving http://127\.0\.0\.1:(\d+)/)"), 60s);
  ASSERT_FALSE(port.empty()) << process.err;
  const long before = statusKb(process.pid, "VmRSS");
  std::vector<std::thread> clients;
  std::atomic<int> answered{0};
  for (int k = 0; k < 4; ++k)
    clients.emplace_back([&] {
      httplib::Client c("127.0.0.1", std::stoi(port));
      c.set_read_timeout(120);
      const auto r = c.Post("/api/v1/energy", json{{"preset", "negrean2015"}, {"trajectory", {{"samples", 50'000}}}}.dump(),
                            "application/json");
      if (r && r->status == 200) ++answered;
    });
  for (std::thread& t : clients) t.join();
  ASSERT_EQ(answered, 4);
  const long busy = statusKb(process.pid, "VmHWM");
  EXPECT_GT(busy - before, 100 * 1024) << "the requests did not grow the server: nothing to return";
  long idle = statusKb(process.pid, "VmRSS");
  for (int wait = 0; wait < 50 && idle - before > 40 * 1024; ++wait) {  // trimmed 2–2.5 s after the last reply
    std::this_thread::sleep_for(100ms);
    idle = statusKb(process.pid, "VmRSS");
  }
  EXPECT_LT(idle - before, 40 * 1024) << "kB: " << before << " before, " << busy << " at the peak, " << idle << " idle";
  ASSERT_EQ(::kill(process.pid, SIGTERM), 0);
  EXPECT_EQ(process.wait(20s), 0);
}

// `appell serve ARGS` as a child process with its standard error on a pipe.
TEST(ServeCommand, ServesUntilSigtermAndExitsZero) {
  ServeProcess process({"--port", "0", "--models", APPELL_SOURCE_DIR "/models", "--web", "/no/such/web/folder"});
  ASSERT_GT(process.pid, 0);
  const std::string port = process.waitFor(std::regex(R"(appell: serving http://127\.0\.0\.1:(\d+)/)"), 60s);
  ASSERT_FALSE(port.empty()) << process.err;
  EXPECT_NE(process.err.find("serving the API only"), std::string::npos) << process.err;
  httplib::Client c("127.0.0.1", std::stoi(port));
  const auto r = c.Get("/api/v1/health");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_FALSE(process.waitFor(std::regex(R"((GET /api/v1/health 200 \d+ B [\d.]+ ms))"), 5s).empty()) << process.err;
  ASSERT_EQ(::kill(process.pid, SIGTERM), 0);
  EXPECT_EQ(process.wait(20s), 0) << process.err;
  EXPECT_NE(process.err.find("appell: stopped"), std::string::npos) << process.err;
}

TEST(ServeCommand, BadFlagsAndAPortInUseExitTwo) {
  for (const std::vector<std::string>& args : {std::vector<std::string>{"--port", "eighty"}, {"--no-such-flag"},
                                               {"--models", "/no/such/models", "--port", "0"}}) {
    ServeProcess process(args);
    EXPECT_EQ(process.wait(30s), 2) << args[0] << "\n" << process.err;
    EXPECT_NE(process.err.find("appell serve: "), std::string::npos) << process.err;
  }
  ServeProcess busy({"--port", std::to_string(shared().port()), "--models", APPELL_SOURCE_DIR "/models", "--web", "/none"});
  EXPECT_EQ(busy.wait(60s), 2) << busy.err;
  EXPECT_NE(busy.err.find("cannot listen on 127.0.0.1:" + std::to_string(shared().port())), std::string::npos) << busy.err;
  expectHealthy(shared());
}

// A new user's first run: their robot's URDF, its meshes in a ROS workspace elsewhere.
TEST(ServeCommand, ServesARobotFileWithTheMeshesOfItsPackagePath) {
  const test::RosPackageTree tree = test::writeRosPackageTree("serve_robot");
  ServeProcess process({"--port", "0", "--models", APPELL_SOURCE_DIR "/models", "--web", "/none", "--robot",
                        "demo_arm=" + tree.urdfPath, "--package-path", tree.workspace});
  const std::string port = process.waitFor(std::regex(R"(appell: serving http://127\.0\.0\.1:(\d+)/)"), 60s);
  ASSERT_FALSE(port.empty()) << process.err;
  EXPECT_EQ(process.err.find("warning"), std::string::npos) << process.err;
  httplib::Client c("127.0.0.1", std::stoi(port));

  const auto list = c.Get("/api/v1/models");
  ASSERT_TRUE(list);
  const json models = json::parse(list->body);
  const auto demo = std::find_if(models.begin(), models.end(), [](const json& m) { return m["id"] == "demo_arm"; });
  ASSERT_NE(demo, models.end()) << list->body;
  EXPECT_EQ((*demo)["dof"], 1);

  const auto doc = c.Get("/api/v1/models/demo_arm");
  ASSERT_TRUE(doc);
  ASSERT_EQ(doc->status, 200) << doc->body;
  const json document = json::parse(doc->body);
  std::string daeMesh;
  for (const json& v : document["visuals"])
    if (v["link"] == "arm") daeMesh = v["mesh"].get<std::string>();
  ASSERT_FALSE(daeMesh.empty()) << doc->body;
  const auto glb = c.Get(daeMesh);
  ASSERT_TRUE(glb);
  EXPECT_EQ(glb->status, 200);
  EXPECT_EQ(glb->get_header_value("Content-Type"), "model/gltf-binary");
  EXPECT_EQ(glb->body.substr(0, 4), "glTF");

  // The one-link arm at rest at q about y: its centre (r = 0.2 m along x) is at height −r sin q,
  // so Q = ∂(m g z)/∂q = −m g r cos q, m = 3 kg.
  const auto energy = c.Post("/api/v1/energy", R"({"model": "demo_arm", "trajectory": {"type": "state", "q": [0.4]}})",
                             "application/json");
  ASSERT_TRUE(energy);
  ASSERT_EQ(energy->status, 200) << energy->body;
  const json response = json::parse(energy->body);
  EXPECT_EQ(response["joints"], json({"shoulder"}));
  EXPECT_NEAR(response["generalized_force"]["0"][0][0].get<double>(), -3 * 9.81 * 0.2 * std::cos(0.4), 1e-12);

  // A request's inline URDF may name the package path's meshes (and only those).
  std::ifstream in(tree.urdfPath);
  const std::string urdfText((std::istreambuf_iterator<char>(in)), {});
  const auto png = c.Post("/api/v1/render", json{{"urdf", urdfText}, {"q", {0.3}}, {"width", 64}, {"height", 48}}.dump(),
                          "application/json");
  ASSERT_TRUE(png);
  EXPECT_EQ(png->status, 200) << png->body;
  EXPECT_EQ(png->body.substr(1, 3), "PNG");
  ::kill(process.pid, SIGTERM);
  EXPECT_EQ(process.wait(20s), 0) << process.err;

  // Without the package path the robot still serves its dynamics, and says which meshes it lacks.
  ServeProcess bare({"--port", "0", "--models", APPELL_SOURCE_DIR "/models", "--web", "/none", "--robot", tree.urdfPath});
  const std::string barePort = bare.waitFor(std::regex(R"(appell: serving http://127\.0\.0\.1:(\d+)/)"), 60s);
  ASSERT_FALSE(barePort.empty()) << bare.err;
  EXPECT_NE(bare.err.find("warning: robot demo: link 'arm': mesh URI package://demo_description/meshes/arm.dae"),
            std::string::npos)
      << bare.err;
  // Over HTTP the same, without the folders the server looked in (its own layout), as for inline URDF.
  httplib::Client b("127.0.0.1", std::stoi(barePort));
  const auto lacking = b.Get("/api/v1/models/demo");
  ASSERT_TRUE(lacking);
  const json lackingDocument = json::parse(lacking->body);
  ASSERT_FALSE(lackingDocument["visual_errors"].empty()) << lacking->body;
  const auto picture = b.Post("/api/v1/render", R"({"model": "demo", "q": [0.3], "width": 32, "height": 24})", "application/json");
  ASSERT_TRUE(picture);
  ASSERT_EQ(picture->status, 200) << picture->body;
  for (const std::string& text : {lacking->body, picture->get_header_value("X-Appell-Missing-Meshes")}) {
    EXPECT_NE(text.find("package://demo_description/meshes/arm.dae"), std::string::npos) << text;
    EXPECT_EQ(text.find(tree.root), std::string::npos) << text;
    EXPECT_EQ(text.find(APPELL_SOURCE_DIR), std::string::npos) << text;
  }
  const json demoEntry = json::parse(b.Get("/api/v1/models")->body).back();
  EXPECT_EQ(demoEntry["source"], std::filesystem::path(tree.urdfPath).filename().string());
  ::kill(bare.pid, SIGTERM);
  EXPECT_EQ(bare.wait(20s), 0) << bare.err;

  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--robot", "/no/such/robot.urdf"}, {"--robot", "fanuc_lrmate200ic5h=" + tree.urdfPath}}) {
    std::vector<std::string> all = {"--port", "0", "--models", APPELL_SOURCE_DIR "/models", "--web", "/none"};
    all.insert(all.end(), args.begin(), args.end());
    ServeProcess refused(all);
    EXPECT_EQ(refused.wait(30s), 2) << refused.err;
    EXPECT_NE(refused.err.find("appell serve: --robot "), std::string::npos) << refused.err;
  }
  std::filesystem::remove_all(tree.root);
}

}  // namespace
}  // namespace appell
