// HTTP Push and MQTT receivers for Sensor Logger (docs/sensor-logger.md).
#include "live/message_sources.h"

#include <httplib.h>
#include <mosquitto.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <limits>
#include <mutex>
#include <thread>
#include <utility>

#include "core/error.h"

namespace mp::live {

namespace {

// Bodies with their receive times, filled by a network thread, drained by the live loop.
class Queue {
 public:
  // False (and counted) when the live loop has fallen this far behind: a flood cannot exhaust
  // memory.
  static constexpr size_t kCapacity = 4096;
  bool push(std::string body) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      // Stamped under the lock, so receive times rise in queue order and seen_until() is exact.
      const double t = steady_seconds();
      if (items_.size() >= kCapacity) {
        ++dropped_;
        return false;
      }
      items_.emplace_back(std::move(body), t);
    }
    ready_.notify_one();
    return true;
  }
  int64_t dropped() {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  int drain(int wait_ms, int max_count, const MessageSource::Handler& handler) {
    std::deque<std::pair<std::string, double>> taken;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      ready_.wait_for(lock, std::chrono::milliseconds(wait_ms), [&] { return !items_.empty(); });
      while (!items_.empty() && static_cast<int>(taken.size()) < max_count) {
        taken.push_back(std::move(items_.front()));
        items_.pop_front();
      }
      seen_until_ = items_.empty() ? steady_seconds() : taken.back().second;
    }
    for (const auto& item : taken) handler(item.first, item.second);
    return static_cast<int>(taken.size());
  }
  double seen_until() const { return seen_until_; }  // the draining thread's own

 private:
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::pair<std::string, double>> items_;
  int64_t dropped_ = 0;
  double seen_until_ = -std::numeric_limits<double>::infinity();
};

class HttpPushServer final : public MessageSource {
 public:
  HttpPushServer(const Endpoint& at, const std::string& flag, size_t max_body_bytes)
      : host_(at.host) {
    // Beyond this httplib itself answers 413 before we see the body.
    server_.set_payload_max_length(4 * max_body_bytes + 1024);
    server_.set_keep_alive_max_count(1000);
    server_.set_tcp_nodelay(true);  // small answers without Nagle's wait for the client's ACK
    // httplib's default also sets SO_REUSEPORT, which lets a second server bind a port in use and
    // silently share its connections: keep SO_REUSEADDR only, so a busy port is refused below.
    server_.set_socket_options([](socket_t sock) {
      int yes = 1;
      setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    auto handler = [this, max_body_bytes](const httplib::Request& request,
                                          httplib::Response& response) {
      const bool oversized = request.body.size() > max_body_bytes;
      if (!queue_.push(request.body)) {
        response.status = 503;
        response.set_content("busy", "text/plain");
        return;
      }
      if (oversized) {
        response.status = 413;
        response.set_content("message too large", "text/plain");
        return;
      }
      std::lock_guard<std::mutex> lock(answer_mutex_);
      response.status = status_;
      response.set_content(text_, "text/plain");
    };
    server_.Post(R"(.*)", handler);
    server_.Put(R"(.*)", handler);
    const std::string where = flag + " " + at.host + ":" + std::to_string(at.first_port);
    if (at.first_port == 0) {
      port_ = server_.bind_to_any_port(at.host);
      MP_CHECK_INPUT(port_ > 0, where + ": cannot listen on " + at.host);
    } else {
      MP_CHECK_INPUT(server_.bind_to_port(at.host, at.first_port),
                     where + ": port " + std::to_string(at.first_port) +
                         " is already in use (or the address is not this machine's)");
      port_ = at.first_port;
    }
    thread_ = std::thread([this] {
      server_.listen_after_bind();
      listen_returned_ = true;
    });
  }
  ~HttpPushServer() override {
    // httplib's stop() does nothing until listen_after_bind() has marked the server running, so a
    // stop right after the start (bad input found next) would be lost and the join would hang:
    // wait for the server to run, or for its thread to have ended, first.
    while (!listen_returned_ && !server_.is_running())
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (!listen_returned_) server_.stop();
    if (thread_.joinable()) thread_.join();
  }
  int poll(int wait_ms, int max_count, const Handler& handler) override {
    return queue_.drain(wait_ms, max_count, handler);
  }
  double seen_until() const override { return queue_.seen_until(); }
  void set_answer(int status, const std::string& text) override {
    std::lock_guard<std::mutex> lock(answer_mutex_);
    status_ = status;
    text_ = text;
  }
  int port() const override { return port_; }
  int64_t dropped() override { return queue_.dropped(); }
  std::string describe() const override {
    return "HTTP " + host_ + ":" + std::to_string(port_) + " (POST on any path)";
  }

 private:
  httplib::Server server_;
  std::string host_;
  int port_ = 0;
  std::thread thread_;
  std::atomic<bool> listen_returned_{false};
  Queue queue_;
  std::mutex answer_mutex_;
  int status_ = 200;
  std::string text_ = "ok";
};

class MqttSubscriber final : public MessageSource {
 public:
  MqttSubscriber(const Endpoint& broker, const std::string& topic, const std::string& flag)
      : where_(flag + " " + broker.host + ":" + std::to_string(broker.first_port)), topic_(topic) {
    static const int init = mosquitto_lib_init();
    (void)init;
    client_ = mosquitto_new(nullptr, true, this);
    MP_CHECK(client_ != nullptr, "mosquitto_new");
    mosquitto_connect_callback_set(client_, [](mosquitto* m, void* self, int rc) {
      if (rc == 0)
        mosquitto_subscribe(m, nullptr, static_cast<MqttSubscriber*>(self)->topic_.c_str(), 0);
    });
    mosquitto_subscribe_callback_set(client_, [](mosquitto*, void* self, int, int, const int*) {
      auto* me = static_cast<MqttSubscriber*>(self);
      {
        std::lock_guard<std::mutex> lock(me->state_mutex_);
        me->subscribed_ = true;
      }
      me->state_.notify_all();
    });
    mosquitto_message_callback_set(client_, [](mosquitto*, void* self,
                                               const mosquitto_message* message) {
      static_cast<MqttSubscriber*>(self)->queue_.push(std::string(
          static_cast<const char*>(message->payload), static_cast<size_t>(message->payloadlen)));
    });
    const int rc = mosquitto_connect(client_, broker.host.c_str(), broker.first_port, 30);
    if (rc != MOSQ_ERR_SUCCESS) {
      mosquitto_destroy(client_);
      throw Error::bad_input(where_ + ": cannot connect to the MQTT broker (" +
                             mosquitto_strerror(rc) + ")");
    }
    mosquitto_loop_start(client_);
    std::unique_lock<std::mutex> lock(state_mutex_);
    if (!state_.wait_for(lock, std::chrono::seconds(5), [&] { return subscribed_; })) {
      lock.unlock();
      stop();
      throw Error::bad_input(where_ + ": the broker did not confirm the subscription to " + topic_ +
                             " within 5 s");
    }
  }
  ~MqttSubscriber() override { stop(); }
  int poll(int wait_ms, int max_count, const Handler& handler) override {
    return queue_.drain(wait_ms, max_count, handler);
  }
  double seen_until() const override { return queue_.seen_until(); }
  void set_answer(int, const std::string&) override {}
  int port() const override { return 0; }
  int64_t dropped() override { return queue_.dropped(); }
  std::string describe() const override {
    return "MQTT " + where_.substr(where_.find(' ') + 1) + " topic " + topic_;
  }

 private:
  void stop() {
    if (!client_) return;
    mosquitto_disconnect(client_);
    mosquitto_loop_stop(client_, false);
    mosquitto_destroy(client_);
    client_ = nullptr;
  }

  std::string where_, topic_;
  mosquitto* client_ = nullptr;
  Queue queue_;
  std::mutex state_mutex_;
  std::condition_variable state_;
  bool subscribed_ = false;
};

}  // namespace

std::unique_ptr<MessageSource> make_http_push_server(const Endpoint& at, const std::string& flag,
                                                     size_t max_body_bytes) {
  return std::make_unique<HttpPushServer>(at, flag, max_body_bytes);
}

std::unique_ptr<MessageSource> make_mqtt_subscriber(const Endpoint& broker,
                                                    const std::string& topic,
                                                    const std::string& flag) {
  MP_CHECK_INPUT(broker.first_port > 0, flag + ": expected HOST:PORT with a port > 0");
  MP_CHECK_INPUT(!topic.empty(), "--mqtt-topic: must not be empty");
  return std::make_unique<MqttSubscriber>(broker, topic, flag);
}

struct HttpPoster::Impl {
  Impl(const std::string& host, int port) : client(host, port) {}
  httplib::Client client;
};

HttpPoster::HttpPoster(const std::string& host, int port)
    : impl_(std::make_unique<Impl>(host, port)) {
  impl_->client.set_keep_alive(true);
  impl_->client.set_tcp_nodelay(true);
  impl_->client.set_connection_timeout(2, 0);
  impl_->client.set_read_timeout(5, 0);
}

HttpPoster::~HttpPoster() = default;

int HttpPoster::post(const std::string& path, const std::string& body, std::string* answer) {
  const auto result = impl_->client.Post(path.c_str(), body, "application/json");
  if (!result) return -1;
  if (answer) *answer = result->body;
  return result->status;
}

struct MqttPublisher::Impl {
  mosquitto* client = nullptr;
};

MqttPublisher::MqttPublisher(const Endpoint& broker, const std::string& flag)
    : impl_(std::make_unique<Impl>()) {
  static const int init = mosquitto_lib_init();
  (void)init;
  impl_->client = mosquitto_new(nullptr, true, nullptr);
  MP_CHECK(impl_->client != nullptr, "mosquitto_new");
  const int rc = mosquitto_connect(impl_->client, broker.host.c_str(), broker.first_port, 30);
  if (rc != MOSQ_ERR_SUCCESS) {
    mosquitto_destroy(impl_->client);
    impl_->client = nullptr;
    throw Error::bad_input(flag + " " + broker.host + ":" + std::to_string(broker.first_port) +
                           ": cannot connect to the MQTT broker (" + mosquitto_strerror(rc) + ")");
  }
  mosquitto_loop_start(impl_->client);
}

MqttPublisher::~MqttPublisher() {
  if (!impl_->client) return;
  mosquitto_disconnect(impl_->client);
  mosquitto_loop_stop(impl_->client, false);
  mosquitto_destroy(impl_->client);
}

void MqttPublisher::publish(const std::string& topic, const std::string& body) {
  const int rc = mosquitto_publish(impl_->client, nullptr, topic.c_str(),
                                   static_cast<int>(body.size()), body.data(), 0, false);
  MP_CHECK(rc == MOSQ_ERR_SUCCESS, std::string("mosquitto_publish: ") + mosquitto_strerror(rc));
}

}  // namespace mp::live
