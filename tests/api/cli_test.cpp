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
#include <string>
#include <sys/wait.h>
#include <vector>

#include "api/energy_request.hpp"
#include "api/model_document.hpp"
#include "support/bundled_catalog.hpp"
#include "support/robots.hpp"
#include "support/scratch.hpp"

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
  const std::string path = (test::scratchDirectory() / stem).string();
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

// `appell model FILE.urdf`: the document POST /api/v1/describe gives for its text.
TEST(Cli, TheModelDocumentOfAUrdfFile) {
  const std::string path = test::writeTempUrdf(test::sixAxisArmUrdf(), "described");
  const CliRun r = run("model " + path);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(json::parse(r.out), api::urdfDocument({{"urdf", test::sixAxisArmUrdf()}}));
  EXPECT_EQ(run("model /no/such/robot.urdf").status, 2);
  EXPECT_EQ(run("model no_such_model").status, 2);
  // A file of another name is read as URDF all the same; xacro text is named as xacro, with its line.
  const std::string upper = writeFile(test::sixAxisArmUrdf(), "DESCRIBED.URDF");
  const CliRun other = run("model " + upper);
  ASSERT_EQ(other.status, 0) << other.out;
  EXPECT_EQ(json::parse(other.out), json::parse(r.out));
  std::string xacroText = test::sixAxisArmUrdf();
  xacroText.replace(xacroText.find("name=\"joint_1\""), 14, "name=\"${prefix}joint_1\"");
  const CliRun xacro = run("model " + writeFile(xacroText, "xacro-text"));
  EXPECT_EQ(xacro.status, 2);
  EXPECT_NE(xacro.out.find("this is xacro"), std::string::npos) << xacro.out;
  EXPECT_NE(xacro.out.find("line "), std::string::npos) << xacro.out;
}

// A request beside its robot names it as a user does ("model": "arm.urdf"), run from anywhere;
// a file found in neither place says where it was looked for.
TEST(Cli, ARelativeUrdfPathIsFoundBesideTheRequest) {
  const std::filesystem::path folder = test::scratchDirectory() / "beside";
  std::filesystem::create_directories(folder);
  std::ofstream(folder / "arm.urdf") << test::sixAxisArmUrdf();
  json req = request();
  req.erase("urdf");
  req["model"] = "arm.urdf";
  std::ofstream(folder / "request.json") << req.dump();
  const CliRun r = run("energy " + (folder / "request.json").string());  // from the source folder
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(json::parse(r.out)["energy"], api::energy(request(), test::bundledCatalog())["energy"]);
  req["model"] = "elsewhere.urdf";
  std::ofstream(folder / "missing.json") << req.dump();
  const CliRun missing = run("energy " + (folder / "missing.json").string());
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.out.find(std::string("in the current directory (") + APPELL_SOURCE_DIR + ") or beside the request (" +
                             folder.lexically_normal().string() + ")"),
            std::string::npos)
      << missing.out;
  std::filesystem::remove_all(folder);
}

// A simulation through the CLI: the same document as the handler's; a blow-up is status 2.
TEST(Cli, SimulatesAndAFailedSimulationExitsWithStatusTwo) {
  json req = {{"urdf", test::sixAxisArmUrdf()},
              {"trajectory", {{"type", "simulation"}, {"order", 2}, {"duration", 0.3}, {"samples", 7},
                              {"initial", {{"q", {0, 0.2, 0, 0, 0, 0}}, {"qd", {0, 0, 0, 0, 0, 0}}, {"qdd", {0, 0, 0, 0, 0, 0}}}},
                              {"generalized_force_rate", {{"constant", {1, 2, 0, 0, 0, 0}}}}}}};
  const CliRun r = run("energy " + writeFile(req.dump(), "simulation.json"));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(json::parse(r.out), api::energy(req, test::bundledCatalog()));
  EXPECT_GT(json::parse(r.out)["simulation"]["steps"].get<int>(), 0);
  req["trajectory"]["generalized_force_rate"]["constant"][0] = 1e305;
  const CliRun failed = run("energy " + writeFile(req.dump(), "blowup.json"));
  EXPECT_EQ(failed.status, 2);
  EXPECT_EQ(json::parse(failed.out)["error"]["code"], "simulation_failed");
}

TEST(Cli, EnergyAsCbor) {
  const CliRun r = run("energy --format cbor " + writeFile(request().dump(), "cbor.json"));
  ASSERT_EQ(r.status, 0);
  const json document = json::from_cbor(r.out, true, true, json::cbor_tag_handler_t::store);
  EXPECT_EQ(document["joints"], api::energy(request(), test::bundledCatalog())["joints"]);
  EXPECT_EQ(document["time"].get_binary().size(), 11u * 8);
  EXPECT_EQ(run("energy --format xml " + writeFile(request().dump(), "xml.json")).status, 2);
  EXPECT_EQ(run("energy --format cbor --jsonl " + writeFile(request().dump(), "jsonl.json")).status, 2);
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
      {"energy " + test::scratchDirectory().string(), "unreadable_request"},  // a folder: once an internal error, exit 1
      {"energy --jsonl " + test::scratchDirectory().string(), "unreadable_request"},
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

// A link whose principal moments break the triangle inequality (as PR2 and TALOS carry):
// a warning by default, exit status 2 with strict_inertia.
TEST(Cli, StrictInertiaTurnsTheWarningIntoStatusTwo) {
  std::string urdf = test::pendulumUrdf(2.0, 0.3, 0.3);
  const std::size_t inertia = urdf.find("<inertia ");
  urdf.replace(inertia, urdf.find("/>", inertia) + 2 - inertia, R"(<inertia ixx="0.01" iyy="0.01" izz="0.12" ixy="0" ixz="0" iyz="0"/>)");
  json lenient = {{"urdf", urdf}, {"trajectory", {{"type", "state"}, {"q", {0.2}}, {"qd", {1.0}}}}};
  const CliRun warned = run("energy " + writeFile(lenient.dump(), "lenient.json"));
  ASSERT_EQ(warned.status, 0) << warned.out;
  const json response = json::parse(warned.out);
  ASSERT_EQ(response["warnings"].size(), 1u) << warned.out;
  EXPECT_EQ(response["warnings"][0]["kind"], "inertia_not_physical");
  EXPECT_EQ(response["warnings"][0]["link"], "arm");
  // Computed as given: E^(0) = ½ (m r² + Izz) q̇².
  EXPECT_NEAR(response["energy"]["0"][0].get<double>(), 0.5 * (2.0 * 0.09 + 0.12), 1e-15);
  lenient["strict_inertia"] = true;
  const CliRun refused = run("energy " + writeFile(lenient.dump(), "strict.json"));
  EXPECT_EQ(refused.status, 2);
  const json error = json::parse(refused.out)["error"];
  EXPECT_EQ(error["code"], "invalid_urdf");
  EXPECT_EQ(error["field"], "/strict_inertia");
}

// --package-path is taken by every robot command; energies read no mesh. A xacro file is
// refused with what to do.
TEST(Cli, EnergyTakesAPackagePathAndRefusesXacroWithWhatToDo) {
  const std::string requestFile = writeFile(request().dump(), "package_path.json");
  const CliRun withPath = run("energy --package-path /tmp " + requestFile);
  EXPECT_EQ(withPath.status, 0);
  EXPECT_EQ(withPath.out, run("energy " + requestFile).out);
  const std::string xacro = writeFile(test::sixAxisArmUrdf(), "arm.urdf.xacro");
  const std::string renamed = xacro + ".xacro";
  std::filesystem::rename(xacro, renamed);
  const CliRun refused = run("energy " + writeFile(json{{"model", renamed}, {"trajectory", {{"type", "state"}, {"q", {0, 0, 0, 0, 0, 0}}}}}.dump(), "xacro.json"));
  EXPECT_EQ(refused.status, 2);
  const json error = json::parse(refused.out)["error"];
  EXPECT_EQ(error["code"], "invalid_urdf");
  EXPECT_NE(error["message"].get<std::string>().find("expand it first"), std::string::npos) << refused.out;
}

// The README's run command: the seed's move on the bundled pendulum (I = 0.701 kg·m²) peaks
// at the values the paper reports, 1.1e5 J/s⁴ and 2.2e7 J/s⁶ (MATH.md §10: I·44591.39/T⁶, I·5863943.5/T⁸).
// Bytes that are not UTF-8 are bad input (status 2, an error document that is valid JSON),
// also when the message quotes them.
TEST(Cli, InvalidUtf8IsBadInputNotAnInternalError) {
  for (const std::string& text : {std::string("{\"model\": \"\xff\xfe\"}"),
                                  std::string("{\"model\": \"abc\xff")}) {
    const CliRun r = run("energy " + writeFile(text, "utf8.json"));
    EXPECT_EQ(r.status, 2) << r.out;
    const json error = json::parse(r.out)["error"];
    EXPECT_NE(error["code"].get<std::string>(), "internal");
  }
}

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
  const std::string out = (test::scratchDirectory() / "report").string();
  const CliRun r = run("report --preset negrean2015 --frames 3 --out " + out);
  ASSERT_EQ(r.status, 0);
  const std::string html = readFile(out + "/index.html");
  EXPECT_NE(html.find("1.099e+05 J/s^4"), std::string::npos);  // E^(2) peak
  EXPECT_NE(html.find("2.197e+07 J/s^6"), std::string::npos);  // E^(3) peak
  EXPECT_NE(html.find("joint_3: speed 7.263 rad/s exceeds its limit 6.981 rad/s"), std::string::npos);
  // joint 1 (a vertical axis) carries rounding only; joint 3 its gravity torque
  EXPECT_NE(html.find("<tr><td>joint_1</td><td>≈ 0</td><td>≈ 0</td><td>≈ 0</td></tr>"), std::string::npos);
  EXPECT_NE(html.find("<tr><td>joint_3</td><td>36.97</td>"), std::string::npos);
  for (const char* file : {"pose_0.png", "pose_2.png", "energy_3.svg", "generalized_force_2.svg"})
    EXPECT_GT(readFile(out + "/" + file).size(), 500u) << file;
  EXPECT_EQ(readFile(out + "/energy_0.svg").rfind("<svg", 0), 0u);
  EXPECT_EQ(run("report --preset nope --out " + out).status, 2);
  EXPECT_EQ(run("report --out " + out).status, 2);
  // an --out that cannot be made (under a file) is the user's: exit 2, named
  EXPECT_EQ(run("report --preset negrean2015 --frames 2 --out " + out + "/index.html/inside").status, 2);
  std::filesystem::remove_all(out);
}

// `appell energy --jsonl`: one request per line in, one response per line out.

std::vector<std::string> linesOf(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  for (std::size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1)
    lines.push_back(text.substr(start, end - start));
  EXPECT_EQ(start, text.size()) << "the output does not end with a newline";
  return lines;
}

// 40 requests of four robots, from one instant to 152 samples in no particular order, so
// that several workers finish them out of order.
std::vector<json> sweepRequests() {
  std::vector<json> requests;
  for (int i = 0; i < 40; ++i) {
    const int samples = 2 + (40 - i) * 37 % 151;
    const double duration = 0.4 + 0.05 * i;
    switch (i % 4) {
      case 0:
        requests.push_back({{"preset", "negrean2015"}, {"trajectory", {{"duration", duration}, {"samples", samples}}}});
        break;
      case 1: {
        json r = request();
        r["trajectory"]["duration"] = duration;
        r["trajectory"]["samples"] = samples;
        requests.push_back(r);
        break;
      }
      case 2:
        requests.push_back({{"model", "planar_2r"},
                            {"trajectory", {{"type", "state"}, {"q", {0.1 * i, -0.5}}, {"qd", {1, 0.5}}}}});
        break;
      default:
        requests.push_back({{"model", "scara"},
                            {"orders", {0, 2, 4}},
                            {"trajectory",
                             {{"type", "polynomial"}, {"degree", 7}, {"duration", duration},
                              {"start", {0, 0, 0, 0}}, {"goal", {1, -1, 0.1, 2}}, {"samples", samples}}}});
    }
  }
  return requests;
}

std::string jsonLines(const std::vector<json>& requests) {
  std::string text;
  for (const json& r : requests) text += r.dump() + "\n";
  return text;
}

TEST(Cli, JsonlAnswersEveryLineInOrderAsTheSingleRequestModeDoes) {
  const std::vector<json> requests = sweepRequests();
  const CliRun r = run("energy --jsonl --jobs 2 " + writeFile(jsonLines(requests), "sweep.jsonl"));
  ASSERT_EQ(r.status, 0) << r.out.substr(0, 2000);
  const std::vector<std::string> lines = linesOf(r.out);
  ASSERT_EQ(lines.size(), requests.size());
  for (std::size_t i = 0; i < requests.size(); ++i)
    EXPECT_TRUE(lines[i] == api::energyResponseText(requests[i], test::bundledCatalog())) << "line " << i + 1 << " differs";
  // The single-request binary itself, byte for byte, for one request of each kind.
  for (std::size_t i = 0; i < 4; ++i) {
    const CliRun single = run("energy " + writeFile(requests[i].dump(), "single.json"));
    ASSERT_EQ(single.status, 0);
    EXPECT_TRUE(lines[i] + "\n" == single.out) << "line " << i + 1 << " differs";
  }
}

TEST(Cli, JsonlGivesTheSameOutputForAnyNumberOfWorkersAndFromStandardInput) {
  const std::string path = writeFile(jsonLines(sweepRequests()), "jobs.jsonl");
  const CliRun one = run("energy --jsonl --jobs 1 " + path);
  ASSERT_EQ(one.status, 0);
  EXPECT_EQ(linesOf(one.out).size(), 40u);
  // Compared as booleans: a failure would print megabytes.
  EXPECT_TRUE(run("energy --jsonl --jobs 2 " + path).out == one.out);
  EXPECT_TRUE(run("energy --jobs=7 --jsonl " + path).out == one.out);
  EXPECT_TRUE(run("energy --jsonl < " + path).out == one.out);
  EXPECT_TRUE(run("energy --jsonl - < " + path).out == one.out);
}

TEST(Cli, JsonlBadLinesGetTheirErrorOnTheirLineAndTheBatchGoesOn) {
  json negative = request();
  negative["trajectory"]["duration"] = -1;
  const json good = {{"model", "planar_2r"}, {"trajectory", {{"type", "state"}, {"q", {0.3, -0.5}}, {"qd", {1, 0.5}}}}};
  const std::vector<std::string> input = {good.dump(), "{\"urdf\": ", negative.dump(), "", "[1, 2]",
                                          R"({"model": "nope", "trajectory": {"type": "state", "q": [0]}})", good.dump()};
  std::string text;
  for (const std::string& line : input) text += line + "\n";
  text.pop_back();  // a last line without its newline is still a line
  const CliRun r = run("energy --jsonl --jobs 2 " + writeFile(text, "bad.jsonl"));
  EXPECT_EQ(r.status, 2);
  const std::vector<std::string> lines = linesOf(r.out);
  ASSERT_EQ(lines.size(), input.size()) << r.out;
  const std::string goodResponse = api::energyResponseText(good, test::bundledCatalog());
  EXPECT_TRUE(lines[0] == goodResponse);
  EXPECT_TRUE(lines[6] == goodResponse);
  // Each bad line's error document is what `appell energy` prints for a file holding that line.
  for (const std::size_t i : {1u, 2u, 4u, 5u}) {
    const CliRun single = run("energy " + writeFile(input[i], "bad-line.json"));
    EXPECT_EQ(single.status, 2);
    EXPECT_EQ(lines[i] + "\n", single.out) << "line " << i + 1;
  }
  EXPECT_EQ(json::parse(lines[1])["error"]["code"], "invalid_json");
  EXPECT_EQ(json::parse(lines[2])["error"]["field"], "/trajectory/duration");
  EXPECT_EQ(json::parse(lines[3])["error"]["code"], "blank_line");  // keeps output line k = input line k
  EXPECT_EQ(json::parse(lines[5])["error"]["code"], "unknown_model");
}

// JSON nested 200,000 deep once crashed the CLI (the parser's recursion); one such line in a
// batch took the batch down with it. Now it is one error, the same limit as over HTTP.
TEST(Cli, NestingBeyondTheLimitIsAnErrorNotACrash) {
  const std::string deep = std::string(200'000, '[') + std::string(200'000, ']');
  const CliRun single = run("energy " + writeFile(deep, "deep.json"));
  EXPECT_EQ(single.status, 2);
  EXPECT_EQ(json::parse(single.out)["error"]["code"], "too_deep");
  const json good = {{"model", "planar_2r"}, {"trajectory", {{"type", "state"}, {"q", {0.3, -0.5}}}}};
  const CliRun batch = run("energy --jsonl " + writeFile(jsonLines({good}) + deep + "\n" + jsonLines({good}), "deep.jsonl"));
  EXPECT_EQ(batch.status, 2);
  const std::vector<std::string> lines = linesOf(batch.out);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(json::parse(lines[1])["error"]["code"], "too_deep");
  EXPECT_TRUE(lines[0] == lines[2]);
  EXPECT_TRUE(json::parse(lines[2]).contains("energy"));
}

TEST(Cli, JsonlOfNothingIsNothing) {
  const CliRun r = run("energy --jsonl " + writeFile("", "empty.jsonl"));
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out, "");
}

TEST(Cli, JsonlBadFlagsAreUsageErrorsNamingThem) {
  const std::string path = writeFile(jsonLines({request()}), "flags.jsonl");
  for (const std::string& arguments : {"energy --jsonl --jobs 0 " + path, "energy --jsonl --jobs x " + path,
                                       "energy --jsonl --jobs=-3 " + path, "energy --jsonl --jobs 99999999999 " + path,
                                       "energy --jsonl " + path + " --jobs", "energy --jobs 2 " + path}) {
    const CliRun r = run(arguments);
    EXPECT_EQ(r.status, 2) << arguments;
    const json body = json::parse(r.out, nullptr, false);
    ASSERT_FALSE(body.is_discarded()) << r.out;
    EXPECT_EQ(body["error"]["code"], "usage") << arguments;
    EXPECT_NE(body["error"]["message"].get<std::string>().find("--jobs"), std::string::npos) << r.out;
  }
  const CliRun unknown = run("energy --jsonl --fast " + path);
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.out.find("--fast"), std::string::npos);
  EXPECT_EQ(run("energy --jsonl " + path + " " + path).status, 2);
  const CliRun missing = run("energy --jsonl /no/such/file.jsonl");
  EXPECT_EQ(missing.status, 2);
  EXPECT_EQ(json::parse(missing.out)["error"]["code"], "unreadable_request");
  EXPECT_EQ(run("energy --help").status, 0);
}

TEST(Cli, UnknownCommandIsAUsageError) {
  EXPECT_EQ(run("frobnicate").status, 2);
  EXPECT_EQ(run("").status, 2);
  EXPECT_EQ(run("--help").status, 0);
}

}  // namespace
}  // namespace appell
