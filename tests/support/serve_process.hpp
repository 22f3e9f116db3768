// A child process of a test with its standard error captured: `appell serve` (ServeProcess)
// or another server a test puts in front of it (nginx).
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <regex>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace appell::test {

struct ChildProcess {
  pid_t pid = -1;
  int errFd = -1;
  std::string err;

  // Runs argv[0] (a path) with the arguments argv[1…]; standard output goes to /dev/null.
  explicit ChildProcess(std::vector<std::string> argv) {
    int fds[2];
    if (::pipe(fds) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    std::vector<char*> pointers;
    for (auto& a : argv) pointers.push_back(a.data());
    pointers.push_back(nullptr);
    if (posix_spawn(&pid, argv[0].c_str(), &actions, nullptr, pointers.data(), environ) != 0) pid = -1;
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[1]);
    errFd = fds[0];
  }
  ~ChildProcess() {
    if (pid > 0 && ::waitpid(pid, nullptr, WNOHANG) == 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
    if (errFd >= 0) ::close(errFd);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // Appends what standard error holds, waiting at most `ms`; false at its end.
  bool drain(int ms) {
    pollfd p{errFd, POLLIN, 0};
    if (::poll(&p, 1, ms) <= 0) return true;
    char buffer[4096];
    const ssize_t n = ::read(errFd, buffer, sizeof buffer);
    if (n <= 0) return false;
    err.append(buffer, static_cast<std::size_t>(n));
    return true;
  }

  // Reads standard error until `pattern` (with one group) matches or the time is up; the group, or "".
  std::string waitFor(const std::regex& pattern, std::chrono::seconds limit) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    std::smatch m;
    while (!std::regex_search(err, m, pattern) && std::chrono::steady_clock::now() < deadline)
      if (!drain(100)) break;
    return std::regex_search(err, m, pattern) ? m.str(1) : "";
  }

  // Waits for the exit and returns its status (-1: killed by a signal or still running).
  int wait(std::chrono::seconds limit) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < deadline) {
      drain(0);  // a full pipe would block the child
      int status = 0;
      const pid_t done = ::waitpid(pid, &status, WNOHANG);
      if (done == pid) {
        pid = -1;
        char buffer[4096];
        for (ssize_t n; (n = ::read(errFd, buffer, sizeof buffer)) > 0;) err.append(buffer, static_cast<std::size_t>(n));
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }
};

// `appell serve` with `args`.
struct ServeProcess : ChildProcess {
  explicit ServeProcess(const std::vector<std::string>& args) : ChildProcess(withServe(args)) {}

 private:
  static std::vector<std::string> withServe(const std::vector<std::string>& args) {
    std::vector<std::string> all = {APPELL_BINARY, "serve"};
    all.insert(all.end(), args.begin(), args.end());
    return all;
  }
};

}  // namespace appell::test
