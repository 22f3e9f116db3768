#include "app/serve_command.hpp"

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <mutex>
#include <thread>

#include "api/request_memory.hpp"
#include "model/urdf_loader.hpp"

namespace appell::app {
namespace {

// Parses a whole decimal integer in [min, max].
bool parseInteger(const std::string& text, long long min, long long max, long long& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  if (errno != 0 || *end != '\0' || value < min || value > max) return false;
  out = value;
  return true;
}

bool parseSeconds(const std::string& text, std::chrono::milliseconds& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (*end != '\0' || !std::isfinite(value) || value < 0.001 || value > 3600) return false;
  out = std::chrono::milliseconds(static_cast<long long>(std::llround(value * 1000)));
  return true;
}

std::string urlOf(const std::string& host, int port) {
  const bool ipv6 = host.find(':') != std::string::npos;
  return "http://" + (ipv6 ? "[" + host + "]" : host) + ":" + std::to_string(port) + "/";
}

}  // namespace

const char* const kServeUsage =
    "usage: appell serve [flags]\n"
    "\n"
    "  --host HOST           interface to listen on (default 127.0.0.1; 0.0.0.0 for all)\n"
    "  --port PORT           port (default 8080; 0 picks a free one and prints it)\n"
    "  --models DIR          bundled models (default: APPELL_MODELS or the source tree's models/)\n"
    "  --web DIR             static files served at / (default: APPELL_WEB or the source tree's web/);\n"
    "                        without it only the API is served\n"
    "  --robot [ID=]FILE     serve the robot of a .urdf file as model ID (default: the file's stem),\n"
    "                        its meshes with it; repeatable\n"
    "  --package-path DIR    package://NAME/... meshes resolve as DIR/NAME/... (and in every folder\n"
    "                        of DIR that holds ROS packages), for --robot files and for requests'\n"
    "                        inline URDF; repeatable. --robot files also search ROS_PACKAGE_PATH\n"
    "  --threads N           requests computed at once (default max(16, 4 x cores))\n"
    "  --max-connections N   open connections, each with a thread of its own (default 1024); later\n"
    "                        ones wait for one to close\n"
    "  --max-client-connections N  open connections per client address (default 64; 0: no cap):\n"
    "                        beyond it the newest that wait for their request are closed\n"
    "  --request-deadline S  seconds a request's head and body may take to arrive (default 10); stop\n"
    "                        closes connections that wait for a request at once\n"
    "  --cors ORIGIN         allow cross-origin requests from ORIGIN (or *)\n"
    "  --max-body BYTES      request body limit (default 2097152 = 2 MiB) -> 413\n"
    "  --max-urdf BYTES      inline URDF limit (default 1048576 = 1 MiB) -> 413\n"
    "  --max-samples N       trajectory and measured samples per request (default 100000) -> 422\n"
    "  --max-response BYTES  estimated size of a response and of its series in memory\n"
    "                        (default 268435456, 256 MiB) -> 413\n"
    "  --max-joints N        movable joints per robot (default 64) -> 422\n"
    "  --max-depth N         JSON nesting depth (default 64) -> 400\n"
    "  --urdf-cache N        parsed inline URDFs kept (default 32)\n"
    "  --read-timeout S      seconds a read may stall (default 5)\n"
    "  --write-timeout S     seconds a write may stall (default 5)\n"
    "  --keep-alive S        seconds an idle connection is kept (whole seconds, default 2)\n"
    "  --quiet               no access log\n"
    "\n"
    "Prints the URL it listens on and one line per request (method, path, status, bytes, ms) to\n"
    "standard error; SIGINT or SIGTERM stop it after the requests in flight. Exit status 2 for\n"
    "bad flags or an address in use.\n";

std::string defaultWebDirectory() {
  if (const char* env = std::getenv("APPELL_WEB")) return env;
  return APPELL_WEB_DIR;
}

std::string parseServeFlags(const std::vector<std::string>& args, ServeFlags& flags) {
  http::Limits& limits = flags.server.limits;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string name = args[i], value;
    bool hasValue = false;
    if (const std::size_t eq = name.find('='); name.rfind("--", 0) == 0 && eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      hasValue = true;
    }
    if (name == "--help" || name == "-h") return "help";
    if (name == "--quiet") {
      if (hasValue) return "--quiet takes no value";
      flags.quiet = true;
      continue;
    }
    if (!hasValue) {
      if (i + 1 >= args.size()) return name.rfind("--", 0) == 0 ? name + " needs a value" : "unexpected argument \"" + name + "\"";
      value = args[++i];
    }
    long long n = 0;
    const auto integer = [&](long long min, long long max) {
      if (!parseInteger(value, min, max, n))
        throw std::string(name + ": expected an integer in " + std::to_string(min) + ".." + std::to_string(max) + ", got \"" + value + "\"");
      return n;
    };
    try {
      if (name == "--host") {
        if (value.empty()) return "--host: expected a host name or address";
        flags.host = value;
      } else if (name == "--port") {
        flags.port = static_cast<int>(integer(0, 65535));
      } else if (name == "--models") {
        flags.modelsDirectory = value;
      } else if (name == "--web") {
        flags.webDirectory = value;
      } else if (name == "--package-path") {
        if (value.empty()) return "--package-path: expected a folder";
        flags.packagePath.push_back(value);
      } else if (name == "--robot") {
        const std::size_t eq = value.find('=');
        const bool named = eq != std::string::npos && value.substr(0, eq).find('/') == std::string::npos;
        ServeFlags::Robot robot{named ? value.substr(0, eq) : "", named ? value.substr(eq + 1) : value};
        if (robot.file.empty()) return "--robot: expected FILE.urdf or ID=FILE.urdf";
        if (!named) robot.id = std::filesystem::path(robot.file).stem().string();
        flags.robots.push_back(std::move(robot));
      } else if (name == "--threads") {
        flags.server.threads = static_cast<int>(integer(1, 1024));
      } else if (name == "--cors") {
        if (value.empty() || value.find_first_of("\r\n") != std::string::npos) return "--cors: expected an origin such as http://localhost:5173, or *";
        flags.server.corsOrigin = value;
      } else if (name == "--max-body") {
        limits.maxBodyBytes = static_cast<std::size_t>(integer(1, 1LL << 32));
      } else if (name == "--max-urdf") {
        limits.maxUrdfBytes = static_cast<std::size_t>(integer(1, 1LL << 32));
      } else if (name == "--max-samples") {
        limits.energy.maxSamples = static_cast<int>(integer(2, 100'000'000));
      } else if (name == "--max-response") {
        limits.energy.maxResponseBytes = static_cast<std::size_t>(integer(1024, 1LL << 40));
      } else if (name == "--max-joints") {
        limits.maxJoints = static_cast<int>(integer(1, 100'000));
      } else if (name == "--max-depth") {
        limits.maxJsonDepth = static_cast<int>(integer(1, 10'000));
      } else if (name == "--urdf-cache") {
        limits.urdfCacheEntries = static_cast<std::size_t>(integer(1, 100'000));
      } else if (name == "--read-timeout" || name == "--write-timeout") {
        std::chrono::milliseconds& t = name == "--read-timeout" ? flags.server.readTimeout : flags.server.writeTimeout;
        if (!parseSeconds(value, t)) return name + ": expected seconds in 0.001..3600, got \"" + value + "\"";
      } else if (name == "--keep-alive") {
        flags.server.keepAliveSeconds = static_cast<int>(integer(0, 3600));
      } else if (name == "--max-connections") {
        flags.server.maxConnections = static_cast<int>(integer(1, 100'000));
      } else if (name == "--max-client-connections") {
        flags.server.maxConnectionsPerClient = static_cast<int>(integer(0, 100'000));
      } else if (name == "--request-deadline") {
        if (!parseSeconds(value, flags.server.requestDeadline))
          return name + ": expected seconds in 0.001..3600, got \"" + value + "\"";
      } else {
        return "unknown flag \"" + name + "\"";
      }
    } catch (const std::string& message) {
      return message;
    }
  }
  return "";
}

int serveCommand(const std::vector<std::string>& args) {
  constexpr int kBadInput = 2;
  api::allocateFromOneHeap();  // before any thread: what requests free goes back when idle
  ServeFlags flags;
  if (const std::string error = parseServeFlags(args, flags); !error.empty()) {
    if (error == "help") {
      std::cout << kServeUsage;
      return 0;
    }
    std::cerr << "appell serve: " << error << "\n\n" << kServeUsage;
    return kBadInput;
  }

  // Before any thread exists, so that every thread inherits the mask and only the watcher takes them.
  sigset_t stopSignals;
  sigemptyset(&stopSignals);
  sigaddset(&stopSignals, SIGINT);
  sigaddset(&stopSignals, SIGTERM);
  // They stay blocked when this returns: the process exits next, and a second Ctrl-C during
  // the shutdown must not kill it halfway.
  pthread_sigmask(SIG_BLOCK, &stopSignals, nullptr);

  const std::string modelsDirectory = flags.modelsDirectory.empty() ? model::defaultModelsDirectory() : flags.modelsDirectory;
  std::unique_ptr<model::ModelCatalog> catalog;
  try {
    catalog = std::make_unique<model::ModelCatalog>(modelsDirectory, flags.packagePath);
  } catch (const std::exception& e) {
    std::cerr << "appell serve: cannot load the models in \"" << modelsDirectory << "\": " << e.what() << '\n';
    return kBadInput;
  }
  for (const ServeFlags::Robot& robot : flags.robots) {
    try {
      catalog->addRobot(robot.id, robot.file, model::rosPackagePath());
    } catch (const std::exception& e) {
      std::cerr << "appell serve: --robot " << robot.file << ": " << e.what() << '\n';
      return kBadInput;
    }
    for (const std::string& error : catalog->visuals(robot.id)->errors)
      std::cerr << "appell: warning: robot " << robot.id << ": " << error << '\n';
  }

  flags.server.webDirectory = flags.webDirectory.empty() ? defaultWebDirectory() : flags.webDirectory;
  if (!flags.quiet) flags.server.accessLog = [](const std::string& line) { std::cerr << line + "\n" << std::flush; };
  http::Server server(*catalog, flags.server);
  if (!server.servesWeb())
    std::cerr << "appell: no web folder at \"" << flags.server.webDirectory << "\"; serving the API only\n";

  const int port = server.bind(flags.host, flags.port);
  if (port < 0) {
    std::cerr << "appell serve: cannot listen on " << flags.host << ":" << flags.port << ": " << server.bindError() << '\n';
    return kBadInput;
  }
  if (flags.host != "127.0.0.1" && flags.host != "localhost" && flags.host != "::1")
    std::cerr << "appell: listening on " << flags.host << ", reachable from other machines\n";
  std::cerr << "appell: serving " << urlOf(flags.host, port) << std::endl;

  std::atomic<bool> listenDone{false};
  std::thread watcher([&] {
    int signal = 0;
    sigwait(&stopSignals, &signal);
    if (listenDone) return;  // woken by the main thread below
    std::cerr << "appell: " << (signal == SIGINT ? "SIGINT" : "SIGTERM") << ", finishing the requests in flight\n";
    server.stop();
  });
  const bool ok = server.listen();
  listenDone = true;
  server.stop();  // no-op after a signal; otherwise nothing is left to stop
  pthread_kill(watcher.native_handle(), SIGTERM);  // blocked, so it only wakes sigwait
  watcher.join();
  if (!ok) {
    std::cerr << "appell serve: the server stopped accepting connections\n";
    return 1;
  }
  std::cerr << "appell: stopped\n";
  return 0;
}

}  // namespace appell::app
