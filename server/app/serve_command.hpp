// `appell serve`: flags -> ServerOptions, then serve until SIGINT or SIGTERM.
#pragma once

#include <string>
#include <vector>

#include "http/server.hpp"

namespace appell::app {

struct ServeFlags {
  std::string host = "127.0.0.1";  // other interfaces only when asked (--host 0.0.0.0)
  int port = 8080;                 // 0: any free port (the chosen one is printed)
  std::string modelsDirectory;     // default: model::defaultModelsDirectory()
  std::string webDirectory;        // default: defaultWebDirectory()
  std::vector<std::string> packagePath;  // --package-path: where package:// meshes resolve
  struct Robot {
    std::string id;    // the model id: --robot ID=FILE, else the file's stem
    std::string file;  // a .urdf file
  };
  std::vector<Robot> robots;       // --robot: served beside the bundled models
  bool quiet = false;              // no access log
  http::ServerOptions server;
};

extern const char* const kServeUsage;

// The source tree's web/ (APPELL_WEB_DIR), unless APPELL_WEB is set.
std::string defaultWebDirectory();

// Parses the arguments after "serve" ("--flag value" or "--flag=value"). Returns "" or what
// is wrong with them; "help" for --help.
std::string parseServeFlags(const std::vector<std::string>& args, ServeFlags& flags);

// The command: exit status 0 after a clean stop (SIGINT/SIGTERM: in-flight requests finish),
// 2 for bad flags, an unreadable models directory or an address that cannot be bound, 1 if
// the server failed while running. Messages and the access log go to standard error.
//
// Signals: SIGINT and SIGTERM are blocked in every thread before any is started, and one
// watcher thread takes them with sigwait() and calls Server::stop() — a normal thread, so
// nothing async-signal-unsafe runs in a signal handler.
int serveCommand(const std::vector<std::string>& args);

}  // namespace appell::app
