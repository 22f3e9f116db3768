// appell: the command line. `appell energy [FILE|-]` answers one v1 energy request.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "api/energy_request.hpp"
#include "api/errors.hpp"
#include "api/json_body.hpp"
#include "api/model_document.hpp"
#include "api/model_source.hpp"
#include "api/presets.hpp"
#include "api/request_memory.hpp"
#include "app/jsonl_command.hpp"
#include "app/render_command.hpp"
#include "app/report_command.hpp"
#include "app/serve_command.hpp"
#include "http/handlers.hpp"
#include "model/catalog.hpp"

namespace {

constexpr int kBadInput = 2;

const char* const kUsage =
    "usage: appell <command> [arguments]\n"
    "\n"
    "commands:\n"
    "  energy [--format json|cbor] [FILE|-]\n"
    "                    read a v1 energy request (JSON) from FILE or standard input and\n"
    "                    write the response (JSON, or CBOR with typed arrays) to standard output\n"
    "  energy --jsonl [--jobs N] [FILE|-]\n"
    "                    one request per line in, one response per line out, in order, on\n"
    "                    every core (appell energy --help)\n"
    "  models            list the bundled models: id, dof, name, source\n"
    "  model ID|FILE     print a bundled model or a .urdf file (joints, links, mass properties)\n"
    "                    as JSON\n"
    "  presets           list the named requests (\"preset\": ID in a request)\n"
    "  serve [flags]     serve the HTTP API and web/ (appell serve --help for the flags)\n"
    "  render [flags]    draw a pose or a trajectory's poses as PNG (appell render --help)\n"
    "  report [flags]    a static HTML report of a trajectory (appell report --help)\n"
    "  --version         print the version\n"
    "  --help            print this text\n"
    "\n"
    "energy, render, report and serve take --package-path DIR (repeatable): package://NAME/... meshes\n"
    "resolve as DIR/NAME/... for DIR and every folder under it that holds ROS packages, then\n"
    "in ROS_PACKAGE_PATH (for a server: only its --robot files), then going up from the URDF file.\n"
    "\n"
    "\n"
    "Bad input gives {\"error\": {...}} on standard output and exit status 2.\n"
    "The bundled models are read from APPELL_MODELS if set, else from the source tree's models/.\n";

// Prints the error document; the CLI's exit status for bad input.
int fail(const appell::api::ApiError& error) {
  std::cout << appell::api::errorText(error) << '\n';
  return kBadInput;
}

// The bundled models; package:// meshes of other robots resolve in `packagePath`, then in
// ROS_PACKAGE_PATH. Made once, by the first call.
const appell::model::ModelCatalog& catalog(const std::vector<std::string>& packagePath = {}) {
  static const appell::model::ModelCatalog instance(appell::model::defaultModelsDirectory(), [&] {
    std::vector<std::string> path = packagePath;
    for (const std::string& dir : appell::model::rosPackagePath()) path.push_back(dir);
    return path;
  }());
  return instance;
}

// The arguments of a command without its --package-path DIR (or --package-path=DIR) flags, the
// folders of which go to `packagePath` in their order. A flag without its folder stays, for the
// command to refuse. A folder that is not there is warned of (its meshes would go unfound).
std::vector<std::string> withoutPackagePath(const std::vector<std::string>& args, std::vector<std::string>& packagePath) {
  std::vector<std::string> rest;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i].starts_with("--package-path=")) packagePath.push_back(args[i].substr(15));
    else if (args[i] == "--package-path" && i + 1 < args.size() && !args[i + 1].starts_with("--")) packagePath.push_back(args[++i]);
    else rest.push_back(args[i]);
  }
  for (const std::string& dir : packagePath) {
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) std::cerr << "appell: warning: --package-path " << dir << ": no such folder\n";
  }
  return rest;
}

int modelsCommand() {
  for (const auto& e : catalog().entries())
    std::cout << e.id << "\t" << e.dof << " dof\t" << e.name << "\t" << e.source << '\n';
  return 0;
}

// A bundled model's document, or a .urdf file's (as POST /api/v1/describe gives it).
int modelCommand(int argc, char** argv) {
  if (argc != 3) return fail({400, "usage", "", "model takes one model id or .urdf file"});
  const std::string id = argv[2];
  try {
    // Not a bundled id: a file of any name (robot.URDF, robot.xml; a .xacro one is named as
    // xacro with the line where it shows).
    std::error_code ec;
    if (catalog().find(id) == nullptr && (std::filesystem::is_regular_file(id, ec) || id.ends_with(".urdf"))) {
      std::ifstream in(id, std::ios::binary);
      if (!in || std::filesystem::is_directory(id, ec)) return fail({400, "unreadable_request", "", "cannot read \"" + id + "\""});
      const nlohmann::json request = {{"urdf", std::string(std::istreambuf_iterator<char>(in), {})}};
      std::cout << appell::api::urdfDocument(request).dump(2) << '\n';
      return 0;
    }
    std::cout << appell::api::modelDocument(catalog(), id).dump(2) << '\n';
  } catch (const appell::api::ApiError& e) {
    return fail(e);
  }
  return 0;
}

int presetsCommand() {
  for (const auto& preset : appell::api::presetList())
    std::cout << preset["id"].get<std::string>() << "\t" << preset["title"].get<std::string>() << '\n';
  return 0;
}

int energyCommand(std::vector<std::string> args) {
  // --format json|cbor (or --format=…): the response's encoding.
  bool cbor = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] != "--format" && !args[i].starts_with("--format=")) continue;
    const bool joined = args[i] != "--format";
    if (!joined && i + 1 >= args.size()) return fail({400, "usage", "", "--format needs json or cbor"});
    const std::string format = joined ? args[i].substr(9) : args[i + 1];
    if (format != "json" && format != "cbor")
      return fail({400, "usage", "", "--format: expected json or cbor, got \"" + format + "\""});
    cbor = format == "cbor";
    args.erase(args.begin() + static_cast<std::ptrdiff_t>(i), args.begin() + static_cast<std::ptrdiff_t>(i + (joined ? 1 : 2)));
    break;
  }
  if (cbor && std::any_of(args.begin(), args.end(), [](const std::string& a) { return a.starts_with("--"); }))
    return fail({400, "usage", "", "--format cbor answers one request; --jsonl lines are JSON"});
  // Flags (--jsonl, --jobs, --help) select the batch mode and its usage.
  for (const std::string& arg : args)
    if (arg.rfind("--", 0) == 0)
      return appell::app::jsonlCommand(args, []() -> const appell::model::ModelCatalog& { return catalog(); });
  if (args.size() > 1) return fail({400, "usage", "", "energy takes at most one FILE argument"});
  const std::string source = args.empty() ? "-" : args[0];
  std::string text;
  if (source == "-") {
    text.assign(std::istreambuf_iterator<char>(std::cin), {});
  } else {
    std::ifstream in(source, std::ios::binary);
    std::error_code ec;
    if (!in || std::filesystem::is_directory(source, ec))
      return fail({400, "unreadable_request", "", "cannot read request file \"" + source + "\" (missing, a folder, or unreadable)"});
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  try {
    nlohmann::json request = appell::api::parseJsonBody(text, appell::api::kMaxJsonDepth);
    if (source != "-") appell::api::resolveModelBeside(request, source);
    // Written as it is encoded: the whole text is never in memory.
    const auto evaluation = std::make_shared<const appell::api::EnergyEvaluation>(
        appell::api::evaluateEnergy(appell::api::readEnergyRequest(request, catalog())));
    if (cbor) {
      const std::string bytes = appell::api::energyCbor(*evaluation, appell::api::EnergyLimits{}.maxResponseBytes);
      std::cout.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      return 0;
    }
    appell::api::EnergyTextStream response(evaluation);
    for (std::string piece; response.next(piece); piece.clear()) std::cout << piece;
    std::cout << '\n';
  } catch (const appell::api::ApiError& e) {
    return fail(e);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  appell::api::retainFreedMemory();
  const std::string command = argc > 1 ? argv[1] : "";
  try {
    // --package-path is every robot command's; energies read no mesh, so `energy` takes and ignores it.
    std::vector<std::string> packagePath;
    const std::vector<std::string> args =
        withoutPackagePath(argc > 2 ? std::vector<std::string>(argv + 2, argv + argc) : std::vector<std::string>{}, packagePath);
    if (command == "energy") return energyCommand(args);
    if (command == "models") return modelsCommand();
    if (command == "model") return modelCommand(argc, argv);
    if (command == "presets") return presetsCommand();
    if (command == "serve") return appell::app::serveCommand({argv + 2, argv + argc});
    if (command == "render") return appell::app::renderCommand(args, catalog(packagePath));
    if (command == "report") return appell::app::reportCommand(args, catalog(packagePath));
    if (command == "--version") {
      std::cout << "appell " << appell::http::version() << '\n';
      return 0;
    }
    if (command == "--help" || command == "-h") {
      std::cout << kUsage;
      return 0;
    }
    std::cerr << (command.empty() ? "appell: no command given\n" : "appell: unknown command \"" + command + "\"\n")
              << kUsage;
    return kBadInput;
  } catch (const std::exception& e) {
    std::cout << appell::api::errorText({500, "internal", "", std::string("internal error: ") + e.what()}) << '\n';
    return 1;
  }
}
