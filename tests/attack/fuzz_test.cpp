// Bad input and attacks: mutations of valid requests (byte flips, deleted keys, swapped
// types, extreme numbers; a fixed seed and a bounded count) sent to a real server on a free
// port and through `appell energy --jsonl`. Whatever the input: no 5xx, no "internal" error,
// no signal, one answer per line, and no null (a number that was not finite) in a 200.
// APPELL_FUZZ_SEED and APPELL_FUZZ_COUNT change the seed and the count (default 600 each way).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <sys/wait.h>

#include "support/live_server.hpp"
#include "support/scratch.hpp"

namespace appell {
namespace {

using nlohmann::json;

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

unsigned fromEnvironment(const char* name, unsigned fallback) {
  const char* value = std::getenv(name);
  return value != nullptr ? static_cast<unsigned>(std::strtoul(value, nullptr, 10)) : fallback;
}
const int kCount = static_cast<int>(fromEnvironment("APPELL_FUZZ_COUNT", 600));

// The valid requests mutated: the pinned corpus.
std::vector<json> seeds() {
  std::vector<json> out;
  for (const json& entry : json::parse(readFile(APPELL_SOURCE_DIR "/tests/api/pinned/requests.json")))
    out.push_back(entry["request"]);
  return out;
}

// Every value of a document with its parent (null for the root) and its key or index.
struct Place {
  json* parent;
  std::string key;
  std::size_t index;
};
void placesOf(json& value, std::vector<Place>& out) {
  if (value.is_object())
    for (auto& [key, item] : value.items()) {
      out.push_back({&value, key, 0});
      placesOf(item, out);
    }
  if (value.is_array())
    for (std::size_t i = 0; i < value.size(); ++i) {
      out.push_back({&value, "", i});
      placesOf(value[i], out);
    }
}

// One mutation of `request`, as the text to send.
std::string mutated(json request, std::mt19937& rng) {
  const auto pick = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  switch (pick(4)) {
    case 0: {  // flip bytes of the text
      std::string text = request.dump();
      for (std::size_t k = 0, flips = 1 + pick(3); k < flips; ++k) text[pick(text.size())] = static_cast<char>(pick(256));
      return text;
    }
    case 1: {  // delete a key
      std::vector<Place> places;
      placesOf(request, places);
      std::vector<Place> keys;
      for (const Place& p : places)
        if (p.parent->is_object()) keys.push_back(p);
      if (!keys.empty()) {
        const Place& p = keys[pick(keys.size())];
        p.parent->erase(p.key);
      }
      return request.dump();
    }
    default: {  // put another type or an extreme number in a place
      static const json kValues[] = {nullptr, true, "x", "", 0, -1, 1, 2.5, 1e308, -1e308, 1e-320, 123456789012LL,
                                     json::array(), json::object(), json::array({1, 2, 3}), json{{"a", 1}}};
      std::vector<Place> places;
      placesOf(request, places);
      const Place& p = places[pick(places.size())];
      json& slot = p.parent->is_object() ? (*p.parent)[p.key] : (*p.parent)[p.index];
      slot = kValues[pick(std::size(kValues))];
      return request.dump();
    }
  }
}

// The first null in a document ("" if none): a response holds one only for a non-finite number.
std::string firstNull(const json& value, const std::string& at = "") {
  if (value.is_null()) return at.empty() ? "/" : at;
  if (value.is_object())
    for (const auto& [key, item] : value.items())
      if (std::string found = firstNull(item, at + "/" + key); !found.empty()) return found;
  if (value.is_array())
    for (std::size_t i = 0; i < value.size(); ++i)
      if (std::string found = firstNull(value[i], at + "/" + std::to_string(i)); !found.empty()) return found;
  return "";
}

void expectAnAnswer(const std::string& reply, int status, const std::string& sent) {
  ASSERT_LT(status, 500) << sent.substr(0, 300) << "\n" << reply.substr(0, 300);
  const json doc = json::parse(reply, nullptr, false);
  ASSERT_FALSE(doc.is_discarded()) << sent.substr(0, 300) << "\n" << reply.substr(0, 300);
  if (doc.contains("error")) {
    EXPECT_NE(doc["error"]["code"], "internal") << sent.substr(0, 300) << "\n" << reply.substr(0, 300);
  } else {
    EXPECT_EQ(status, 200);
    EXPECT_EQ(firstNull(doc), "") << sent.substr(0, 300);
  }
}

TEST(Fuzz, MutatedRequestsOverHttpGetAnAnswerNeverAFault) {
  std::mt19937 rng(fromEnvironment("APPELL_FUZZ_SEED", 20261217));
  const std::vector<json> corpus = seeds();
  auto client = test::shared().client();
  int answered = 0;
  for (int k = 0; k < kCount; ++k) {
    const std::string body = mutated(corpus[k % corpus.size()], rng);
    const auto r = test::post(*client, "/api/v1/energy", body);
    ASSERT_TRUE(r) << "no answer to " << body.substr(0, 300);
    expectAnAnswer(r->body, r->status, body);
    answered += r->status == 200;
  }
  EXPECT_GT(answered, kCount / 20);  // some mutations stay valid: the valid path is exercised too
  test::expectHealthy(test::shared());
}

TEST(Fuzz, MutatedRenderRequestsGetAPictureOrAnError) {
  std::mt19937 rng(fromEnvironment("APPELL_FUZZ_SEED", 5) + 2);
  const json seed = {{"model", "fanuc_lrmate200ic5h"}, {"q", {0.1, 0.2, 0.3, 0.4, 0.5}}, {"width", 64}, {"height", 48},
                     {"camera", {{"azimuth", 30}, {"elevation", 20}, {"distance", 2}, {"target", {0, 0, 0.4}}, {"fov", 40}}},
                     {"frames_axes", true}, {"background", {1, 1, 1}}, {"sensor", {{"link", "link_5"}, {"point", {0, 0, 0.02}}}}};
  auto client = test::shared().client();
  for (int k = 0; k < kCount / 4; ++k) {
    const std::string body = mutated(seed, rng);
    const auto r = test::post(*client, "/api/v1/render", body);
    ASSERT_TRUE(r) << "no answer to " << body;
    if (r->status == 200) {
      EXPECT_EQ(r->get_header_value("Content-Type"), "image/png") << body;
      continue;
    }
    expectAnAnswer(r->body, r->status, body);
  }
  test::expectHealthy(test::shared());
}

TEST(Fuzz, MutatedRequestsThroughJsonlGetOneAnswerPerLine) {
  std::mt19937 rng(fromEnvironment("APPELL_FUZZ_SEED", 17) + 1);
  const std::vector<json> corpus = seeds();
  std::string input;
  std::vector<std::string> lines;
  for (int k = 0; k < kCount; ++k) {
    std::string line = mutated(corpus[k % corpus.size()], rng);
    std::replace(line.begin(), line.end(), '\n', ' ');  // one request per line
    lines.push_back(line);
    input += line + "\n";
  }
  const std::string path = (test::scratchDirectory() / "fuzz.jsonl").string();
  std::ofstream(path, std::ios::binary) << input;
  FILE* pipe = popen((std::string(APPELL_BINARY) + " energy --jsonl --jobs 2 " + path + " 2>/dev/null").c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buffer[65536];
  for (std::size_t n; (n = fread(buffer, 1, sizeof buffer, pipe)) > 0;) out.append(buffer, n);
  const int status = pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status)) << "appell died of a signal";
  EXPECT_TRUE(WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == 2) << WEXITSTATUS(status);
  std::vector<std::string> answers;
  for (std::size_t start = 0, end; (end = out.find('\n', start)) != std::string::npos; start = end + 1)
    answers.push_back(out.substr(start, end - start));
  ASSERT_EQ(answers.size(), lines.size());
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const json doc = json::parse(answers[i], nullptr, false);
    expectAnAnswer(answers[i], doc.is_object() && doc.contains("error") ? 400 : 200, lines[i]);
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace appell
