// Whole responses pinned: each request of tests/api/pinned/requests.json against the response
// kept beside it, key by key and string by string, numbers to 1e-11 relative (the kernel's
// last bits differ between SIMD widths). APPELL_PINNED_OUT=DIR writes the responses there
// instead (to renew the pinned files, or to compare two builds byte for byte).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>

#include "api/energy_request.hpp"
#include "support/bundled_catalog.hpp"

namespace appell {
namespace {

using nlohmann::json;

const std::string kPinned = APPELL_SOURCE_DIR "/tests/api/pinned/";

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Every difference between two documents, with its JSON pointer.
void expectSame(const json& got, const json& pinned, const std::string& at) {
  if (got.is_number() && pinned.is_number()) {
    const double a = got.get<double>(), b = pinned.get<double>();
    EXPECT_LE(std::abs(a - b), 1e-11 * std::max({1.0, std::abs(a), std::abs(b)})) << at << ": " << a << " vs " << b;
    return;
  }
  ASSERT_EQ(got.type_name(), std::string(pinned.type_name())) << at;
  if (got.is_object()) {
    ASSERT_EQ(got.size(), pinned.size()) << at << ": keys " << got.dump().substr(0, 200);
    for (const auto& [key, value] : pinned.items()) {
      ASSERT_TRUE(got.contains(key)) << at << "/" << key;
      expectSame(got[key], value, at + "/" + key);
    }
  } else if (got.is_array()) {
    ASSERT_EQ(got.size(), pinned.size()) << at;
    for (std::size_t i = 0; i < got.size(); ++i) expectSame(got[i], pinned[i], at + "/" + std::to_string(i));
  } else {
    EXPECT_EQ(got, pinned) << at;
  }
}

TEST(PinnedResponses, EveryRequestAnswersAsPinned) {
  const json corpus = json::parse(readFile(kPinned + "requests.json"));
  ASSERT_GE(corpus.size(), 5u);
  const char* out = std::getenv("APPELL_PINNED_OUT");
  for (const json& entry : corpus) {
    const std::string name = entry["name"];
    const std::string text = api::energyResponseText(entry["request"], test::bundledCatalog());
    if (out != nullptr) {
      std::ofstream(std::string(out) + "/" + name + ".json", std::ios::binary) << text << '\n';
      continue;
    }
    SCOPED_TRACE(name);
    const std::string pinned = readFile(kPinned + name + ".json");
    ASSERT_FALSE(pinned.empty()) << "no pinned response " << name << ".json";
    expectSame(json::parse(text), json::parse(pinned), "");
  }
}

}  // namespace
}  // namespace appell
