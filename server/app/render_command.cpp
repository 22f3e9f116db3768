#include "app/render_command.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>
#include <system_error>

#include "api/errors.hpp"
#include "api/json_body.hpp"
#include "api/model_document.hpp"
#include "api/model_source.hpp"
#include "api/presets.hpp"
#include "api/render_request.hpp"
#include "render/contact_sheet.hpp"
#include "render/png.hpp"

namespace appell::app {

const char* const kRenderUsage =
    "usage: appell render (--model ID | --urdf FILE) --q Q1,Q2,... [view flags] --out FILE.png\n"
    "       appell render (--preset NAME | --request FILE) --frames N [view flags] --out DIR\n"
    "\n"
    "The first form draws one pose (joint values in rad or m, URDF joint order). The second\n"
    "draws N poses evenly spaced in time along the request's trajectory, the first and last\n"
    "included, as DIR/frame_000.png, frame_001.png, ... and DIR/contact_sheet.png (the frames\n"
    "tiled, each with its time).\n"
    "\n"
    "view flags:\n"
    "  --width W --height H       image size in pixels, 1..4096 (default 800 x 600)\n"
    "  --camera AZ,EL,DIST[,X,Y,Z]  orbit camera: azimuth and elevation (deg), distance (m),\n"
    "                             target (m); default: frames the robot in the drawn pose(s)\n"
    "  --frames-axes              draw every link frame (x red, y green, z blue)\n"
    "  --background R,G,B         background colour, sRGB components in [0, 1]\n"
    "\n"
    "robot flags:\n"
    "  --chain ROOT,TIP           only the joints from link ROOT to link TIP move (--q holds them);\n"
    "                             ROOT is the fixed base, the other joints below it are locked\n"
    "  --locked NAME=VALUE,...    joints fixed at these values (rad or m; default 0 with --chain)\n"
    "  --package-path DIR         where package://NAME/... meshes are (DIR/NAME/...); repeatable\n"
    "\n"
    "Bad input prints one line on standard error and exits with status 2.\n";

void warnOfRobot(const api::RenderRobot& robot, const std::string& command) {
  const std::string prefix = "appell " + command + ": warning: ";
  for (const nlohmann::json& w : api::modelWarnings(*robot.model)) std::cerr << prefix << w["message"].get<std::string>() << '\n';
  for (const std::string& error : robot.visualErrors) std::cerr << prefix << error << '\n';
  if (!robot.visualErrors.empty()) std::cerr << prefix << "the links whose meshes are missing are drawn as the boxes of their inertias (3 cm cubes where they have no mass)\n";
}

namespace {

constexpr int kBadInput = 2;

struct BadInput {
  std::string message;
};

struct Flags {
  std::map<std::string, std::string> values;  // flag -> value
  bool frameAxes = false;
};

const char* const kValueFlags[] = {"--model",  "--urdf",   "--preset", "--request",    "--q",     "--frames", "--width",
                                   "--height", "--camera", "--background", "--chain", "--locked", "--out"};

Flags parseFlags(const std::vector<std::string>& args) {
  Flags flags;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--frames-axes") {
      flags.frameAxes = true;
      continue;
    }
    bool known = false;
    for (const char* f : kValueFlags) known = known || a == f;
    if (!known) throw BadInput{"unknown argument \"" + a + "\" (appell render --help lists the flags)"};
    if (i + 1 >= args.size()) throw BadInput{a + " needs a value"};
    if (!flags.values.emplace(a, args[i + 1]).second) throw BadInput{a + " is given twice"};
    ++i;
  }
  return flags;
}

std::vector<double> numbers(const std::string& flag, const std::string& text) {
  std::vector<double> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    // decimal only (strtod would read 0x10 as 16), with spaces around it and a + sign allowed
    const std::size_t first = item.find_first_not_of(' '), last = item.find_last_not_of(' ');
    item = first == std::string::npos ? std::string() : item.substr(first, last - first + 1);
    if (item.size() > 1 && item[0] == '+' && item[1] != '-') item.erase(0, 1);
    double x = 0;
    const auto [end, error] = std::from_chars(item.data(), item.data() + item.size(), x);
    if (item.empty() || error != std::errc() || end != item.data() + item.size() || !std::isfinite(x))
      throw BadInput{flag + ": expected comma-separated finite decimal numbers, got \"" + text + "\""};
    out.push_back(x);
  }
  if (text.empty() || text.back() == ',') throw BadInput{flag + ": expected comma-separated numbers, got \"" + text + "\""};
  return out;
}

long long integer(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const long long x = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size()) throw BadInput{flag + ": expected an integer, got \"" + text + "\""};
  return x;
}

// The view flags as request keys.
void addView(const Flags& flags, nlohmann::json& request) {
  const auto& v = flags.values;
  for (const char* key : {"width", "height"})
    if (const auto it = v.find(std::string("--") + key); it != v.end()) request[key] = integer(it->first, it->second);
  if (const auto it = v.find("--camera"); it != v.end()) {
    const std::vector<double> c = numbers(it->first, it->second);
    if (c.size() != 3 && c.size() != 6)
      throw BadInput{"--camera: expected AZ,EL,DIST or AZ,EL,DIST,X,Y,Z, got " + std::to_string(c.size()) + " numbers"};
    request["camera"] = {{"azimuth", c[0]}, {"elevation", c[1]}, {"distance", c[2]}};
    if (c.size() == 6) request["camera"]["target"] = {c[3], c[4], c[5]};
  }
  if (const auto it = v.find("--background"); it != v.end()) request["background"] = numbers(it->first, it->second);
  if (flags.frameAxes) request["frames_axes"] = true;
}

// --chain ROOT,TIP and --locked NAME=VALUE,… as the request's "chain" and "locked".
void addModelOptions(const Flags& flags, nlohmann::json& request) {
  const auto& v = flags.values;
  if (const auto it = v.find("--chain"); it != v.end()) {
    const std::size_t comma = it->second.find(',');
    if (comma == std::string::npos || comma == 0 || comma + 1 == it->second.size() ||
        it->second.find(',', comma + 1) != std::string::npos)
      throw BadInput{"--chain: expected ROOT,TIP (two link names), got \"" + it->second + "\""};
    request["chain"] = {{"root", it->second.substr(0, comma)}, {"tip", it->second.substr(comma + 1)}};
  }
  if (const auto it = v.find("--locked"); it != v.end()) {
    nlohmann::json locked = nlohmann::json::object();
    std::stringstream in(it->second);
    for (std::string item; std::getline(in, item, ',');) {
      const std::size_t eq = item.find('=');
      if (eq == std::string::npos || eq == 0)
        throw BadInput{"--locked: expected NAME=VALUE,... (rad or m), got \"" + it->second + "\""};
      locked[item.substr(0, eq)] = numbers("--locked", item.substr(eq + 1)).at(0);
    }
    if (locked.empty()) throw BadInput{"--locked: expected NAME=VALUE,... (rad or m)"};
    request["locked"] = std::move(locked);
  }
}

// "/q/2: …" -> "--q: /q/2: …": the flag a request field came from.
std::string messageFor(const api::ApiError& e, const Flags& flags) {
  const std::string top = e.field.substr(0, e.field.find('/', 1));
  static const std::map<std::string, std::string> flagOf = {
      {"/q", "--q"},           {"/width", "--width"},   {"/height", "--height"}, {"/camera", "--camera"},
      {"/background", "--background"}, {"/preset", "--preset"}, {"/frames", "--frames"},
      {"/chain", "--chain"},           {"/locked", "--locked"}};
  std::string flag;
  if (const auto it = flagOf.find(top); it != flagOf.end()) flag = it->second;
  else if (top == "/model" || top == "/urdf")
    flag = flags.values.contains("--urdf") ? "--urdf" : flags.values.contains("--model") ? "--model" : "";
  if (flag.empty()) {
    if (flags.values.contains("--request")) return "--request " + flags.values.at("--request") + ": " + e.what();
    if (flags.values.contains("--preset")) return "--preset " + flags.values.at("--preset") + ": " + e.what();
    return e.what();
  }
  // what() is "field: message"; keep the field only where it says more than the flag ("/camera/elevation").
  const std::string message = e.field.empty() ? e.what() : std::string(e.what()).substr(e.field.size() + 2);
  return flag + ": " + (e.field != top ? e.field + ": " : "") + message;
}

int poseCommand(const Flags& flags, const model::ModelCatalog& catalog) {
  const auto& v = flags.values;
  if (v.contains("--model") == v.contains("--urdf")) throw BadInput{"give exactly one of --model ID and --urdf FILE"};
  if (!v.contains("--q")) throw BadInput{"--q Q1,Q2,... is required (joint values, rad or m, URDF joint order)"};
  if (v.contains("--frames")) throw BadInput{"--frames draws a trajectory: give --preset or --request, not --model/--urdf"};
  nlohmann::json request;
  if (v.contains("--urdf")) {
    const std::string& path = v.at("--urdf");
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw BadInput{"--urdf: no file \"" + path + "\""};
    if (!model::isUrdfFileName(path)) throw BadInput{"--urdf: expected a .urdf (or .xml, .xacro) file, got \"" + path + "\""};
    request["model"] = path;
  } else {
    request["model"] = v.at("--model");
  }
  request["q"] = numbers("--q", v.at("--q"));
  addView(flags, request);
  addModelOptions(flags, request);
  const std::string& out = v.at("--out");
  const api::RenderRobot robot = api::resolveRenderRobot(request, catalog);
  warnOfRobot(robot, "render");
  const render::Image image = api::renderImage(request, robot, api::sharedRenderer());
  render::writePng(out, image);
  std::cout << out << '\n';
  return 0;
}

std::string timeLabel(double t) {
  char text[64];
  std::snprintf(text, sizeof text, "t = %.3f s", t);
  return text;
}

int sequenceCommand(const Flags& flags, const model::ModelCatalog& catalog) {
  const auto& v = flags.values;
  if (v.contains("--preset") == v.contains("--request")) throw BadInput{"give exactly one of --preset NAME and --request FILE"};
  if (!v.contains("--frames")) throw BadInput{"--frames N is required with --preset or --request"};
  if (v.contains("--q") || v.contains("--model") || v.contains("--urdf"))
    throw BadInput{"--q, --model and --urdf draw one pose; a trajectory takes its robot from the request"};
  nlohmann::json request;
  if (v.contains("--preset")) {
    request = {{"preset", v.at("--preset")}};
  } else {
    const std::string& path = v.at("--request");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw BadInput{"--request: cannot read \"" + path + "\""};
    try {
      request = api::parseJsonBody(std::string(std::istreambuf_iterator<char>(in), {}), api::kMaxJsonDepth);
    } catch (const api::ApiError& e) {
      throw BadInput{"--request " + path + ": " + e.what()};
    }
    if (!request.is_object()) throw BadInput{"--request " + path + ": expected a JSON object"};
    api::resolveModelBeside(request, path);
  }
  const long long frames = integer("--frames", v.at("--frames"));
  const api::RenderLimits limits;
  if (frames < 1 || frames > limits.maxFrames)
    throw BadInput{"--frames: expected 1.." + std::to_string(limits.maxFrames) + " frames, got " + std::to_string(frames)};
  addView(flags, request);
  addModelOptions(flags, request);
  request = api::expandPreset(request);
  const api::RenderRobot robot = api::resolveRenderRobot(request, catalog);  // fails early on a bad robot
  warnOfRobot(robot, "render");
  const api::RenderView view = api::readRenderView(request, *robot.model, limits);  // and on a bad view, before any file is made

  const std::filesystem::path dir = v.at("--out");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir)) throw BadInput{"--out: cannot create the directory \"" + dir.string() + "\""};
  const render::SheetLayout layout = render::contactSheetLayout(static_cast<int>(frames), view.width, view.height);
  std::vector<render::Image> tiles;
  std::vector<std::string> labels;
  api::renderTrajectory(request, static_cast<int>(frames), robot, api::sharedRenderer(),
                        [&](int k, double t, const Eigen::VectorXd&, const render::Image& image) {
                          char name[32];
                          std::snprintf(name, sizeof name, "frame_%03d.png", k);
                          render::writePng((dir / name).string(), image);
                          std::cout << (dir / name).string() << '\n';
                          tiles.push_back(layout.tileWidth == image.width && layout.tileHeight == image.height
                                              ? image
                                              : render::resize(image, layout.tileWidth, layout.tileHeight));
                          labels.push_back(timeLabel(t));
                        });
  const std::string sheet = (dir / "contact_sheet.png").string();
  render::writePng(sheet, render::contactSheet(tiles, labels));
  std::cout << sheet << '\n';
  return 0;
}

}  // namespace

int renderCommand(const std::vector<std::string>& args, const model::ModelCatalog& catalog) {
  if (args.size() == 1 && (args[0] == "--help" || args[0] == "-h")) {
    std::cout << kRenderUsage;
    return 0;
  }
  Flags flags;
  try {
    flags = parseFlags(args);
    if (!flags.values.contains("--out")) throw BadInput{"--out is required (a .png file, or a directory with --frames)"};
    const bool sequence = flags.values.contains("--preset") || flags.values.contains("--request") || flags.values.contains("--frames");
    return sequence ? sequenceCommand(flags, catalog) : poseCommand(flags, catalog);
  } catch (const BadInput& e) {
    std::cerr << "appell render: " << e.message << '\n';
  } catch (const api::ApiError& e) {
    std::cerr << "appell render: " << messageFor(e, flags) << '\n';
  } catch (const render::RenderError& e) {
    std::cerr << "appell render: the renderer failed: " << e.what() << '\n';
    return 1;
  } catch (const std::invalid_argument& e) {  // image sizes
    std::cerr << "appell render: " << e.what() << '\n';
  } catch (const std::runtime_error& e) {  // files that cannot be written
    std::cerr << "appell render: " << e.what() << '\n';
  }
  return kBadInput;
}

}  // namespace appell::app
