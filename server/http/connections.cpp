#include "http/connections.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <dirent.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <system_error>
#include <vector>

namespace appell::http {
namespace {

struct Peer {
  std::string address;
  int port = 0;
};

int portOf(const sockaddr_storage& a) {
  if (a.ss_family == AF_INET) return ntohs(reinterpret_cast<const sockaddr_in&>(a).sin_port);
  if (a.ss_family == AF_INET6) return ntohs(reinterpret_cast<const sockaddr_in6&>(a).sin6_port);
  return -1;
}

// The client at the other end of `fd` if it is a connection accepted on `port`.
std::optional<Peer> acceptedPeer(int fd, int port) {
  sockaddr_storage local{}, remote{};
  socklen_t length = sizeof local;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &length) != 0 || portOf(local) != port) return std::nullopt;
  length = sizeof remote;
  if (::getpeername(fd, reinterpret_cast<sockaddr*>(&remote), &length) != 0) return std::nullopt;  // the listener
  // As httplib writes Request::remote_addr (numeric, IPv6 with its scope).
  char text[NI_MAXHOST] = "";
  if (::getnameinfo(reinterpret_cast<const sockaddr*>(&remote), length, text, sizeof text, nullptr, 0, NI_NUMERICHOST) != 0)
    return std::nullopt;
  return Peer{text, portOf(remote)};
}

std::string peerKey(const std::string& address, int port) { return address + " " + std::to_string(port); }

// The process's open descriptors.
std::vector<int> openDescriptors() {
  std::vector<int> fds;
  if (DIR* dir = ::opendir("/proc/self/fd")) {
    while (const dirent* entry = ::readdir(dir))
      if (entry->d_name[0] >= '0' && entry->d_name[0] <= '9') fds.push_back(std::atoi(entry->d_name));
    ::closedir(dir);
  }
  return fds;
}

}  // namespace

// At the cap the accept loop waits here: later connections wait in the kernel's backlog, unread
// (and unseen by the watchdog, whose deadline starts when they are accepted).
void ConnectionThreads::enqueue(std::function<void()> task) {
  {
    std::unique_lock lock(mutex_);
    ended_.wait(lock, [this] { return running_ < maxThreads_; });
    ++running_;
  }
  try {
    std::thread([this, task]() {
      task();
      std::lock_guard lock(mutex_);
      --running_;
      ended_.notify_all();
    }).detach();
  } catch (const std::system_error&) {  // no thread to be had: serve it on this one
    {
      std::lock_guard lock(mutex_);
      --running_;
    }
    task();
  }
}

void ConnectionThreads::shutdown() {
  std::unique_lock lock(mutex_);
  ended_.wait(lock, [this] { return running_ == 0; });
}

ConnectionWatchdog::ConnectionWatchdog(int port, std::chrono::milliseconds deadline, int maxPerClient)
    : port_(port), deadline_(deadline), maxPerClient_(maxPerClient), thread_([this] { run(); }) {}

ConnectionWatchdog::~ConnectionWatchdog() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void ConnectionWatchdog::answering(const std::string& address, int port) {
  std::lock_guard lock(mutex_);
  answering_[peerKey(address, port)] = true;
}

void ConnectionWatchdog::answered(const std::string& address, int port) {
  std::lock_guard lock(mutex_);
  const std::string key = peerKey(address, port);
  answering_[key] = false;
  answeredAt_[key] = Clock::now();
}

void ConnectionWatchdog::closeIdle() {
  {
    std::lock_guard lock(mutex_);
    closing_ = true;
  }
  wake_.notify_all();
}

bool ConnectionWatchdog::hasLeft(const std::string& address, int port) {
  std::lock_guard lock(mutex_);
  const auto found = left_.find(peerKey(address, port));
  return found != left_.end() && found->second;
}

namespace {
// The client has closed its end: end of file is waiting (or the connection was reset).
bool clientClosed(int fd) {
  pollfd p{fd, POLLIN | POLLRDHUP, 0};
  if (::poll(&p, 1, 0) <= 0) return false;
  if (p.revents & (POLLRDHUP | POLLHUP | POLLERR)) return true;
  char byte;
  return ::recv(fd, &byte, 1, MSG_PEEK | MSG_DONTWAIT) == 0;
}
}  // namespace

int ConnectionWatchdog::answeringNow() {
  std::lock_guard lock(mutex_);
  return static_cast<int>(std::count_if(answering_.begin(), answering_.end(), [](const auto& entry) { return entry.second; }));
}

void ConnectionWatchdog::run() {
  std::unique_lock lock(mutex_);
  while (!stop_) {
    scan(Clock::now());
    wake_.wait_for(lock, closing_ ? std::chrono::milliseconds(20) : std::chrono::milliseconds(100));
  }
}

// Called with mutex_ held.
void ConnectionWatchdog::scan(Clock::time_point now) {
  std::map<int, Connection> seen;
  for (const int fd : openDescriptors()) {
    const std::optional<Peer> peer = acceptedPeer(fd, port_);
    if (!peer) continue;
    const std::string key = peerKey(peer->address, peer->port);
    const auto known = connections_.find(fd);
    Connection c = known != connections_.end() && known->second.peer == key
                       ? known->second
                       : Connection{key, peer->address, now, false};
    const auto state = answering_.find(key);
    c.answering = state != answering_.end() && state->second;
    if (const auto sent = answeredAt_.find(key); sent != answeredAt_.end() && sent->second > c.since) c.since = sent->second;
    seen.emplace(fd, std::move(c));
  }
  connections_ = std::move(seen);
  // Forget the peers whose connections have closed.
  std::map<std::string, int> open;
  for (const auto& [fd, c] : connections_) ++open[c.peer];
  std::erase_if(answering_, [&](const auto& entry) { return !open.count(entry.first); });
  std::erase_if(answeredAt_, [&](const auto& entry) { return !open.count(entry.first); });
  std::erase_if(left_, [&](const auto& entry) { return !open.count(entry.first); });
  for (const auto& [fd, c] : connections_)
    if (c.answering && clientClosed(fd)) left_[c.peer] = true;

  std::vector<int> close;
  std::map<std::string, std::vector<std::pair<Clock::time_point, int>>> byAddress;
  for (const auto& [fd, c] : connections_) {
    if (c.answering) continue;
    if (closing_ || now - c.since > deadline_) close.push_back(fd);
    else byAddress[c.address].push_back({c.since, fd});
  }
  if (maxPerClient_ > 0)
    for (auto& [address, waiting] : byAddress) {
      int answeringHere = 0;
      for (const auto& [fd, c] : connections_) answeringHere += c.address == address && c.answering;
      const int allowed = std::max(0, maxPerClient_ - answeringHere);
      if (static_cast<int>(waiting.size()) <= allowed) continue;
      std::sort(waiting.begin(), waiting.end());  // the oldest keep their place
      for (std::size_t i = allowed; i < waiting.size(); ++i) close.push_back(waiting[i].second);
    }
  for (const int fd : close) {
    // Still the same connection (not a descriptor closed and reused since the listing)?
    const std::optional<Peer> peer = acceptedPeer(fd, port_);
    if (peer && peerKey(peer->address, peer->port) == connections_[fd].peer) ::shutdown(fd, SHUT_RDWR);
  }
}

}  // namespace appell::http
