// Where Sensor Logger's messages arrive (docs/sensor-logger.md): an HTTP server for its HTTP Push
// (cpp-httplib) and an MQTT subscription (libmosquitto). Both run their network on a thread of
// their own and queue each message body with its receive time; the live loop drains the queue.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "live/sockets.h"

namespace mp::live {

class MessageSource {
 public:
  using Handler = std::function<void(std::string_view body, double receive_s)>;
  virtual ~MessageSource() = default;
  // Waits up to wait_ms for messages, then hands each queued one to handler (at most max_count);
  // returns how many.
  virtual int poll(int wait_ms, int max_count, const Handler& handler) = 0;
  // Steady time up to which every message received has been handed out by poll: the receive
  // clock that waits for out-of-order messages are measured on. It lags the wall clock while
  // messages wait in the queue (the live loop was busy), so a slow loop does not give up on a
  // message that has already arrived.
  virtual double seen_until() const = 0;
  // What the app is told: HTTP answers with this status and text (Sensor Logger shows the text of
  // a 499 answer once per recording); MQTT has no answer.
  virtual void set_answer(int status, const std::string& text) = 0;
  virtual int port() const = 0;
  // Messages dropped because the queue was full (the live loop fell behind; HTTP answers 503).
  virtual int64_t dropped() = 0;
  virtual std::string describe() const = 0;  // "HTTP 0.0.0.0:8000 (any path)"
};

// Accepts POSTs on any path. A port in use: kBadInput "<flag> HOST:PORT: ...". Bodies larger
// than max_body_bytes are still queued (so the adapter counts them) and answered 413.
std::unique_ptr<MessageSource> make_http_push_server(const Endpoint& at, const std::string& flag,
                                                     size_t max_body_bytes);

// Subscribes to `topic` on the broker; kBadInput "<flag> HOST:PORT: ..." when it cannot connect.
std::unique_ptr<MessageSource> make_mqtt_subscriber(const Endpoint& broker,
                                                    const std::string& topic,
                                                    const std::string& flag);

// The sending side, for `replay`, benchmarks and tests: what Sensor Logger does.
class HttpPoster {
 public:
  HttpPoster(const std::string& host, int port);
  ~HttpPoster();
  // POSTs body as application/json to path; returns the HTTP status (-1 when no answer came) and
  // the answer's text in *answer when given.
  int post(const std::string& path, const std::string& body, std::string* answer = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class MqttPublisher {
 public:
  // kBadInput "<flag> HOST:PORT: cannot connect ..." when the broker is not there.
  MqttPublisher(const Endpoint& broker, const std::string& flag);
  ~MqttPublisher();
  void publish(const std::string& topic, const std::string& body);  // QoS 0, as the app does

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mp::live
