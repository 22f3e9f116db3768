// Slow clients kept apart from the rest. cpp-httplib 0.11.4 has a timeout per read only, so a
// client that sends one header byte a second holds its connection (and, with a thread pool, a
// worker) forever. Here every connection gets a thread of its own, up to a cap, and a watchdog
// closes the connections whose request (head and body) has not arrived within a deadline, those
// beyond a cap per client address, and at stop every connection that is not being answered.
// httplib hands out no accepted socket, so the watchdog finds them itself: the process's
// sockets whose local port is the server's, and their peers, matched to requests by the
// client's address and port.
#pragma once

#include <httplib.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>

namespace appell::http {

// httplib's task queue: a thread per connection, at most maxThreads at once (later ones wait).
class ConnectionThreads final : public httplib::TaskQueue {
 public:
  explicit ConnectionThreads(int maxThreads) : maxThreads_(maxThreads) {}
  void enqueue(std::function<void()> task) override;
  void shutdown() override;  // returns when every connection has ended

 private:
  std::mutex mutex_;
  std::condition_variable ended_;
  int maxThreads_, running_ = 0;
};

class ConnectionWatchdog {
 public:
  using Clock = std::chrono::steady_clock;
  // port: the server's; deadline: for a request's head and body, from the connection's start or
  // the previous response; maxPerClient: open connections per client address (0: no cap).
  ConnectionWatchdog(int port, std::chrono::milliseconds deadline, int maxPerClient);
  ~ConnectionWatchdog();
  ConnectionWatchdog(const ConnectionWatchdog&) = delete;
  ConnectionWatchdog& operator=(const ConnectionWatchdog&) = delete;

  // The request from address:port has been read: its answer is not bound by the deadline.
  void answering(const std::string& address, int port);
  // Its response has been sent: the next request's deadline starts now.
  void answered(const std::string& address, int port);
  // From now on every connection that is not being answered is closed at once.
  void closeIdle();
  // Requests being answered now (read, their response not yet all sent).
  int answeringNow();
  // True once the client at address:port, being answered, has closed its connection (seen
  // within a scan, 100 ms).
  bool hasLeft(const std::string& address, int port);

 private:
  struct Connection {
    std::string peer;       // "address port"
    std::string address;
    Clock::time_point since;  // start of what it is doing now
    bool answering = false;
  };
  void run();
  void scan(Clock::time_point now);

  const int port_;
  const std::chrono::milliseconds deadline_;
  const int maxPerClient_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false, closing_ = false;
  std::map<int, Connection> connections_;   // by socket
  std::map<std::string, bool> answering_;   // by peer: true while answered, false once sent
  std::map<std::string, Clock::time_point> answeredAt_;  // by peer: when its last response went out
  std::map<std::string, bool> left_;        // by peer: closed by the client while answered
  std::thread thread_;
};

}  // namespace appell::http
