// Plain POSIX sockets for the live path (IPv4): the UDP receiver on a port range, a UDP sender and
// the TCP text server the original's Unity scene connects to. Non-blocking; no threads.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace mp::live {

struct Endpoint {
  std::string host;    // IPv4 address or name ("0.0.0.0", "127.0.0.1", "localhost")
  int first_port = 0;  // 0 = an ephemeral port (receivers only)
  int last_port = 0;   // == first_port unless a range was given
};

// "HOST:PORT" or, with allow_range, "HOST:FIRST-LAST". kBadInput "<flag> <text>: ..." otherwise.
Endpoint parse_endpoint(const std::string& text, const std::string& flag, bool allow_range);

class UdpReceiver {
 public:
  using Handler =
      std::function<void(std::string_view bytes, size_t size, int port_index, double receive_s)>;
  // Binds every port of the range. A port in use: kBadInput "<flag> HOST:PORT: port P is already
  // in use (another live running?)".
  UdpReceiver(const Endpoint& endpoint, const std::string& flag);
  ~UdpReceiver();
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;

  // Waits up to timeout_ms for a datagram, then reads at most `max_datagrams` of those queued,
  // calling `handler` for each (size = full length, bytes cut at 4 KiB). Returns the count.
  int poll(int timeout_ms, int max_datagrams, const Handler& handler);
  std::vector<int> ports() const;  // the bound ports (ephemeral ones resolved)

 private:
  std::vector<int> fds_;
  std::vector<int> ports_;
};

class UdpSender {
 public:
  explicit UdpSender(const std::string& host, const std::string& flag);
  ~UdpSender();
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;
  // Best effort: false when the datagram could not be sent (nobody listening, buffer full).
  bool send(int port, std::string_view bytes);

 private:
  int fd_ = -1;
  unsigned int address_ = 0;  // network byte order
};

// Accepts any number of clients; each frame is written to all of them, non-blocking. A client
// that is gone or too slow (its buffer full) is dropped.
class TcpTextServer {
 public:
  TcpTextServer(const Endpoint& endpoint, const std::string& flag);
  ~TcpTextServer();
  TcpTextServer(const TcpTextServer&) = delete;
  TcpTextServer& operator=(const TcpTextServer&) = delete;
  void accept_clients();
  void broadcast(const std::string& text);
  int clients() const { return static_cast<int>(clients_.size()); }
  int port() const { return port_; }

 private:
  int fd_ = -1, port_ = 0;
  std::vector<int> clients_;
};

// Seconds on the steady clock (receive times, latencies).
double steady_seconds();

}  // namespace mp::live
