// `appell energy` as a user runs it: a file or standard input in, JSON out, exit status 2
// with an error document for bad input.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include "api/energy_request.hpp"
#include "support/bundled_catalog.hpp"
#include "support/robots.hpp"

namespace appell {
namespace {

using nlohmann::json;

struct CliRun {
  int status;
  std::string out;
};

CliRun run(const std::string& arguments) {
  const std::string command =
      std::string("cd ") + APPELL_SOURCE_DIR + " && " + APPELL_BINARY + " " + arguments + " 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return {-1, ""};
  std::string out;
  std::array<char, 4096> buffer;
  for (std::size_t n; (n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) out.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::string writeFile(const std::string& text, const std::string& stem) {
  const std::string path = ::testing::TempDir() + stem + "-" + std::to_string(::getpid());
  std::ofstream(path) << text;
  return path;
}

json request() {
  return {{"urdf", test::sixAxisArmUrdf()},
          {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 0.8}, {"start", {0, 0, 0, 0, 0, 0}},
                          {"goal", {0.5, -0.3, 3.14159, 0.2, 0.1, -0.4}}, {"samples", 11}}}};
}

TEST(Cli, EnergyFromAFileEqualsTheHandler) {
  const CliRun r = run("energy " + writeFile(request().dump(), "request.json"));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(json::parse(r.out), api::energy(request(), test::bundledCatalog()));
}

TEST(Cli, EnergyFromStandardInput) {
  const CliRun r = run("energy - < " + writeFile(request().dump(), "stdin.json"));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(json::parse(r.out)["time"].size(), 11u);
}

TEST(Cli, ModelGivenAsAUrdfPath) {
  json req = request();
  req.erase("urdf");
  req["model"] = test::writeTempUrdf(test::sixAxisArmUrdf(), "arm");
  const CliRun r = run("energy " + writeFile(req.dump(), "path.json"));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(json::parse(r.out)["energy"], api::energy(request(), test::bundledCatalog())["energy"]);
}

TEST(Cli, BadInputExitsWithStatusTwoAndAnErrorDocument) {
  struct Case {
    std::string arguments, code;
  };
  json negative = request();
  negative["trajectory"]["duration"] = -1;
  const Case cases[] = {
      {"energy " + writeFile("{\"urdf\": ", "truncated.json"), "invalid_json"},
      {"energy " + writeFile("", "empty.json"), "invalid_json"},
      {"energy " + writeFile("{\"model\": \"pendulum\", \"gravity\": [0, 0, 1e400]}", "huge.json"), "invalid_json"},
      {"energy /no/such/file.json", "unreadable_request"},
      {"energy " + writeFile(negative.dump(), "negative.json"), "invalid_value"},
      {"energy a b", "usage"},
  };
  for (const Case& c : cases) {
    const CliRun r = run(c.arguments);
    EXPECT_EQ(r.status, 2) << c.arguments;
    const json body = json::parse(r.out, nullptr, false);
    ASSERT_FALSE(body.is_discarded()) << r.out;
    EXPECT_EQ(body["error"]["code"], c.code) << r.out;
  }
  EXPECT_NE(json::parse(run("energy " + writeFile(negative.dump(), "negative.json")).out)["error"]["message"]
                .get<std::string>()
                .find("/trajectory/duration"),
            std::string::npos);
}

// The README's run command: the seed's move on the bundled pendulum (I = 0.701 kg·m²) peaks
// at the values the paper reports, 1.1e5 J/s⁴ and 2.2e7 J/s⁶ (MATH.md §10: I·44591.39/T⁶, I·5863943.5/T⁸).
TEST(Cli, ReadmeExampleReproducesTheSeedPeaks) {
  const CliRun r = run("energy tests/api/requests/pendulum-rest-to-rest.json");
  ASSERT_EQ(r.status, 0) << r.out;
  const json response = json::parse(r.out);
  const double inertia = 0.701, t = 0.811;
  EXPECT_NEAR(response["energy"]["2"][2].get<double>(), inertia * 44591.39 / std::pow(t, 6), 1e-2);
  EXPECT_NEAR(response["energy"]["3"][2].get<double>(), inertia * 5863943.5 / std::pow(t, 8), 1.0);
  EXPECT_NEAR(response["energy"]["2"][2].get<double>(), 1.1e5, 0.03 * 1.1e5);
  EXPECT_NEAR(response["energy"]["3"][2].get<double>(), 2.2e7, 0.03 * 2.2e7);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The static report of the seed's experiment: snapshots, SVG plots, summary and the warning.
TEST(Cli, ReportOfTheSeedsExperiment) {
  const std::string out = ::testing::TempDir() + "report-" + std::to_string(::getpid());
  const CliRun r = run("report --preset negrean2015 --frames 3 --out " + out);
  ASSERT_EQ(r.status, 0);
  const std::string html = readFile(out + "/index.html");
  EXPECT_NE(html.find("1.099e+05 J/s^4"), std::string::npos);  // E^(2) peak
  EXPECT_NE(html.find("2.197e+07 J/s^6"), std::string::npos);  // E^(3) peak
  EXPECT_NE(html.find("joint_3: speed 7.26"), std::string::npos);
  for (const char* file : {"pose_0.png", "pose_2.png", "energy_3.svg", "generalized_force_2.svg"})
    EXPECT_GT(readFile(out + "/" + file).size(), 500u) << file;
  EXPECT_EQ(readFile(out + "/energy_0.svg").rfind("<svg", 0), 0u);
  EXPECT_EQ(run("report --preset nope --out " + out).status, 2);
  EXPECT_EQ(run("report --out " + out).status, 2);
  std::filesystem::remove_all(out);
}

TEST(Cli, UnknownCommandIsAUsageError) {
  EXPECT_EQ(run("frobnicate").status, 2);
  EXPECT_EQ(run("").status, 2);
  EXPECT_EQ(run("--help").status, 0);
}

}  // namespace
}  // namespace appell
