// POSIX socket plumbing of the live path.
#include "live/sockets.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>

#include "core/error.h"

namespace mp::live {

namespace {

constexpr size_t kReceiveBytes = 4096;   // larger than kMaxPacketBytes, so cut packets are seen
constexpr int kReceiveBuffer = 4 << 20;  // kernel buffer, bytes: rides out inference stalls

unsigned int resolve(const std::string& host, const std::string& where) {
  in_addr address{};
  if (inet_pton(AF_INET, host.c_str(), &address) == 1) return address.s_addr;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  addrinfo* result = nullptr;
  if (getaddrinfo(host.c_str(), nullptr, &hints, &result) != 0 || !result) {
    throw Error::bad_input(where + ": cannot resolve host '" + host + "'");
  }
  const auto s = reinterpret_cast<sockaddr_in*>(result->ai_addr)->sin_addr.s_addr;
  freeaddrinfo(result);
  return s;
}

void set_nonblocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL, 0) | O_NONBLOCK); }

int bound_port(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

int parse_port(const std::string& text, const std::string& where) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  MP_CHECK_INPUT(!text.empty() && *end == '\0' && v >= 0 && v <= 65535,
                 where + ": expected a port 0-65535, found '" + text + "'");
  return static_cast<int>(v);
}

}  // namespace

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Endpoint parse_endpoint(const std::string& text, const std::string& flag, bool allow_range) {
  const std::string where = flag + " " + text;
  const auto colon = text.rfind(':');
  MP_CHECK_INPUT(
      colon != std::string::npos && colon > 0,
      where + ": expected HOST:PORT" + std::string(allow_range ? " or HOST:FIRST-LAST" : ""));
  Endpoint e;
  e.host = text.substr(0, colon);
  const std::string ports = text.substr(colon + 1);
  const auto dash = ports.find('-');
  if (dash == std::string::npos) {
    e.first_port = e.last_port = parse_port(ports, where);
  } else {
    MP_CHECK_INPUT(allow_range, where + ": expected one port, found a range");
    e.first_port = parse_port(ports.substr(0, dash), where);
    e.last_port = parse_port(ports.substr(dash + 1), where);
    MP_CHECK_INPUT(
        e.first_port > 0 && e.last_port >= e.first_port && e.last_port - e.first_port < 64,
        where + ": expected FIRST-LAST with 0 < FIRST <= LAST < FIRST + 64");
  }
  return e;
}

UdpReceiver::UdpReceiver(const Endpoint& endpoint, const std::string& flag) {
  const unsigned int address = resolve(endpoint.host, flag);
  for (int port = endpoint.first_port; port <= endpoint.last_port; ++port) {
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0) throw Error::internal(flag + ": socket: " + std::strerror(errno));
    fds_.push_back(fd);
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &kReceiveBuffer, sizeof kReceiveBuffer);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    a.sin_addr.s_addr = address;
    if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      const int err = errno;
      for (int f : fds_) ::close(f);
      fds_.clear();
      const std::string at = flag + " " + endpoint.host + ":" + std::to_string(port);
      if (err == EADDRINUSE)
        throw Error::bad_input(at + ": port " + std::to_string(port) +
                               " is already in use (another `live` running?)");
      throw Error::bad_input(at + ": cannot listen (" + std::strerror(err) + ")");
    }
    set_nonblocking(fd);
    ports_.push_back(bound_port(fd));
  }
}

UdpReceiver::~UdpReceiver() {
  for (int fd : fds_) ::close(fd);
}

std::vector<int> UdpReceiver::ports() const { return ports_; }

int UdpReceiver::poll(int timeout_ms, int max_datagrams, const Handler& handler) {
  std::vector<pollfd> fds;
  for (int fd : fds_) fds.push_back({fd, POLLIN, 0});
  if (::poll(fds.data(), fds.size(), timeout_ms) <= 0) return 0;
  char buffer[kReceiveBytes];
  int count = 0;
  bool more = true;
  // Round robin over the ports so one flooded port cannot starve the others.
  while (more && count < max_datagrams) {
    more = false;
    for (size_t i = 0; i < fds_.size() && count < max_datagrams; ++i) {
      const ssize_t n = recv(fds_[i], buffer, sizeof buffer, MSG_TRUNC);
      if (n < 0) continue;
      more = true;
      ++count;
      const size_t kept = std::min(static_cast<size_t>(n), sizeof buffer);
      handler(std::string_view(buffer, kept), static_cast<size_t>(n), static_cast<int>(i),
              steady_seconds());
    }
  }
  return count;
}

UdpSender::UdpSender(const std::string& host, const std::string& flag) {
  address_ = resolve(host, flag);
  fd_ = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd_ < 0) throw Error::internal(flag + ": socket: " + std::strerror(errno));
  const int size = kReceiveBuffer;
  setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &size, sizeof size);
}

UdpSender::~UdpSender() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSender::send(int port, std::string_view bytes) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = address_;
  return sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a) ==
         static_cast<ssize_t>(bytes.size());
}

TcpTextServer::TcpTextServer(const Endpoint& endpoint, const std::string& flag) {
  fd_ = socket(AF_INET, SOCK_STREAM, 0);
  if (fd_ < 0) throw Error::internal(flag + ": socket: " + std::strerror(errno));
  const int one = 1;
  setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(endpoint.first_port));
  a.sin_addr.s_addr = resolve(endpoint.host, flag);
  if (bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || listen(fd_, 4) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    const std::string at = flag + " " + endpoint.host + ":" + std::to_string(endpoint.first_port);
    if (err == EADDRINUSE)
      throw Error::bad_input(at + ": port " + std::to_string(endpoint.first_port) +
                             " is already in use");
    throw Error::bad_input(at + ": cannot listen (" + std::strerror(err) + ")");
  }
  set_nonblocking(fd_);
  port_ = bound_port(fd_);
}

TcpTextServer::~TcpTextServer() {
  for (int c : clients_) ::close(c);
  if (fd_ >= 0) ::close(fd_);
}

void TcpTextServer::accept_clients() {
  while (true) {
    const int c = accept(fd_, nullptr, nullptr);
    if (c < 0) return;
    set_nonblocking(c);
    clients_.push_back(c);
  }
}

void TcpTextServer::broadcast(const std::string& text) {
  accept_clients();
  for (size_t i = 0; i < clients_.size();) {
    const ssize_t n = ::send(clients_[i], text.data(), text.size(), MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(text.size())) {
      ++i;
      continue;
    }
    ::close(clients_[i]);  // gone, or so slow that a frame would be cut: drop it
    clients_.erase(clients_.begin() + static_cast<long>(i));
  }
}

}  // namespace mp::live
