// End to end on loopback (127.0.0.1): `replay --data` into `live --out` reproduces `stream`'s
// predictions; in-process at 60/60/25 Hz; the Unity TCP server; a port in use.
#include "live/live_job.h"

#include <ATen/ATen.h>
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <random>
#include <thread>

#include "core/error.h"
#include "core/json.h"
#include "core/process.h"
#include "infer/stream_replay.h"
#include "io/dataset_file.h"
#include "io/npz.h"
#include "live/live_fixtures.h"
#include "live/message_sources.h"
#include "live/replay.h"
#include "live/sensorlogger.h"
#include "live/sensorlogger_recording.h"
#include "live/sockets.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "support/cli.h"
#include "support/datasets.h"
#include "support/errors.h"
#include "support/tensors.h"

namespace mp::live {
namespace {
namespace fs = std::filesystem;

constexpr int64_t kFrames = 40;

using mp::testing::max_diff;

class LiveLoopback : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = ::testing::TempDir() + "/live_loopback";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    at::manual_seed(3);
    models::MobilePoserNet net;
    models::save_weights(*net, dir_ + "/model.pth");
    const auto seq = testing::smooth_sequence(kFrames);
    mp::testing::write_dataset(
        dir_ + "/test.h5",
        mp::testing::imu_record("smooth.npz",
                                at::tensor(seq.acc, at::kFloat).reshape({kFrames, 5, 3}),
                                at::tensor(seq.ori, at::kFloat).reshape({kFrames, 5, 3, 3})));
    // `stream`'s predictions for the same sequence and combo.
    infer::StreamReplayOptions stream;
    stream.weights = dir_ + "/model.pth";
    stream.input.data = dir_ + "/test.h5";
    stream.input.combo = "lw_rp_h";
    stream.input.sequence = 0;
    stream.out = dir_ + "/stream.npz";
    infer::replay_stream(stream, {});
  }

  static std::string dir_;
};
std::string LiveLoopback::dir_;

TEST_F(LiveLoopback, ReplayIntoLiveReproducesStreamOnThe30HzGrid) {
  // The real binaries: live in the background on a random high port (another engineer's tests
  // may hold one: retried), replay once it listens. --speed 4: device timestamps are unchanged,
  // so live computes the same frames in a quarter of the time.
  std::mt19937 random(std::random_device{}());
  for (int attempt = 0; attempt < 5; ++attempt) {
    const int port = std::uniform_int_distribution<int>(20000, 60000)(random);
    const std::string to = "127.0.0.1:" + std::to_string(port);
    const std::string bin = mp::testing::binary();
    const std::string script =
        "cd " + dir_ +
        " && rm -f live.err live.rc && mkdir -p out\n"
        "(" +
        bin + " live --weights model.pth --listen " + to +
        " --calibrate-seconds 0.5 --idle-exit 3 --out out/pred.npz --record out/packets.csv"
        " --send 127.0.0.1:9 >live.out 2>live.err; echo $? >live.rc) &\n"
        "for i in $(seq 400); do grep -q \"listening on\" live.err 2>/dev/null && break; "
        "test -s live.rc && break; sleep 0.05; done\n"
        "test -s live.rc || " +
        bin + " replay --data test.h5 --combo lw_rp_h --to " + to +
        " --speed 4 --calibrate-seconds 0.5 --phone-hz 30 --watch-hz 30 --headphone-hz 30 "
        ">replay.out 2>&1\n"
        "wait\n";
    { std::ofstream(dir_ + "/loopback.sh") << script; }
    ASSERT_EQ(core::run_program({"bash", dir_ + "/loopback.sh"}), 0);
    const auto err = mp::testing::read_text(dir_ + "/live.err");
    if (err.find("already in use") != std::string::npos) continue;
    ASSERT_EQ(mp::testing::read_text(dir_ + "/live.rc"), "0\n") << err;
    break;
  }
  const auto out = mp::testing::read_text(dir_ + "/live.out");
  EXPECT_NE(out.find("wrote out/pred.npz (" + std::to_string(kFrames) + " frames)"),
            std::string::npos)
      << out << mp::testing::read_text(dir_ + "/live.err")
      << mp::testing::read_text(dir_ + "/replay.out");
  EXPECT_NE(out.find("wrote out/calibration.json"), std::string::npos) << out;
  EXPECT_NE(out.find("ignored: malformed 0"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir_ + "/out/packets.csv"));
  const io::NpzReader live(dir_ + "/out/pred.npz"), stream(dir_ + "/stream.npz");
  for (const char* key : {"pose_local", "joints", "tran", "contact_prob"}) {
    ASSERT_EQ(live.float_tensor(key).sizes(), stream.float_tensor(key).sizes()) << key;
    EXPECT_LT(max_diff(live.float_tensor(key), stream.float_tensor(key)), 1e-3) << key;
  }
  EXPECT_EQ(live.read("combo").to_strings().front(), "lw_rp_h");
  EXPECT_NEAR(live.tensor("time")[kFrames - 1].item<double>(), (kFrames - 1) / 30.0, 1e-6);
  // The written calibration loads again.
  EXPECT_NO_THROW(load_calibration(dir_ + "/out/calibration.json"));
}

TEST_F(LiveLoopback, InProcessAt60And25HzStaysClose) {
  LiveOptions options;
  options.weights = dir_ + "/model.pth";
  options.listen = "127.0.0.1:0";  // ephemeral: no collision with parallel runs
  options.session.calibrate_seconds = 0.5;
  options.idle_exit_s = 3;
  options.out = dir_ + "/pred_60_25.npz";
  std::promise<int> port;
  options.on_listening = [&](const std::vector<int>& ports) { port.set_value(ports.front()); };
  auto future = port.get_future();
  auto live = std::async(std::launch::async, [&] { return run_live(options); });
  ReplayOptions replay;
  replay.data = dir_ + "/test.h5";
  replay.to = "127.0.0.1:" + std::to_string(future.get());
  replay.speed = 4;
  replay.calibrate_seconds = 0.5;
  const auto sent = run_replay(replay);
  const auto summary = live.get();
  EXPECT_EQ(summary.counters.datagrams, sent.packets);
  EXPECT_NEAR(summary.rate_hz[static_cast<int>(Device::kLeftHeadphone)], 25, 0.5);
  EXPECT_NEAR(summary.rate_hz[static_cast<int>(Device::kRightPhone)], 60, 0.5);
  const io::NpzReader a(options.out), b(dir_ + "/stream.npz");
  ASSERT_EQ(a.float_tensor("pose_local").sizes(), b.float_tensor("pose_local").sizes());
  EXPECT_LT(max_diff(a.float_tensor("pose_local"), b.float_tensor("pose_local")), 0.05);
}

// Sensor Logger's messages for the test sequence (all devices at 30 Hz, as `stream` sees them),
// with the reference frame turned by a heading the calibration takes out.
std::vector<SlTimedMessage> sensorlogger_session(SlConventionMode mode, const std::string& dir) {
  const io::DatasetReader reader(dir + "/test.h5");
  const auto record = reader.read_sequence(0);
  const auto acc = record.acc.to(at::kFloat).contiguous();
  const auto ori = record.ori.to(at::kFloat).contiguous();
  ReplayOptions o;
  o.data = dir + "/test.h5";
  o.calibrate_seconds = 0.5;
  o.phone_hz = o.watch_hz = o.headphone_hz = 30;
  const auto packets = dataset_packets(
      o, std::vector<float>(acc.data_ptr<float>(), acc.data_ptr<float>() + acc.numel()),
      std::vector<float>(ori.data_ptr<float>(), ori.data_ptr<float>() + ori.numel()), acc.size(0),
      30, 1.7e9);
  return to_sensorlogger_messages(packets, mode, 1.1, 0.1, "iphone-1", "rec-1");
}

void expect_like_stream(const std::string& out, const std::string& dir) {
  const io::NpzReader a(out), b(dir + "/stream.npz");
  for (const char* key : {"pose_local", "joints", "tran", "contact_prob"}) {
    ASSERT_EQ(a.float_tensor(key).sizes(), b.float_tensor(key).sizes()) << key;
    EXPECT_LT(max_diff(a.float_tensor(key), b.float_tensor(key)), 1e-3) << key;
  }
}

// live --sensorlogger on an ephemeral loopback port, calibrating 0.5 s per step like the stream.
LiveOptions sensorlogger_options(const std::string& dir, const std::string& out) {
  LiveOptions options;
  options.weights = dir + "/model.pth";
  options.sensorlogger = "127.0.0.1:0";
  options.session.calibrate_seconds = 0.5;
  options.idle_exit_s = 1;
  options.out = dir + "/" + out;
  return options;
}

class SensorLoggerLoopback : public LiveLoopback,
                             public ::testing::WithParamInterface<SlConventionMode> {};

TEST_P(SensorLoggerLoopback, HttpPushReproducesStreamAfterCalibration) {
  const std::string name = "sl_" + std::to_string(static_cast<int>(GetParam()));
  auto options = sensorlogger_options(dir_, name + ".npz");
  options.record = dir_ + "/" + name + "_packets.csv";  // the converted samples as app packets
  std::promise<int> port;
  options.on_listening = [&](const std::vector<int>& ports) { port.set_value(ports.front()); };
  auto future = port.get_future();
  auto live = std::async(std::launch::async, [&] { return run_live(options); });
  const auto messages = sensorlogger_session(GetParam(), dir_);
  HttpPoster poster("127.0.0.1", future.get());
  std::string answer;
  int first_status = 0, bad_status = 0;
  for (size_t i = 0; i < messages.size(); ++i) {
    // Pairs swapped (the app's messages may arrive out of order), every fifth sent twice, and
    // bad input in between that the server must survive.
    const size_t j = (i % 2 == 0 && i + 1 < messages.size()) ? i + 1 : (i % 2 ? i - 1 : i);
    const int status = poster.post("/data", messages[j].body, &answer);
    if (i == 0) first_status = status;
    EXPECT_TRUE(status == 200 || status == 499) << status;
    if (i == 0) {
      EXPECT_NE(answer.find("T-pose"), std::string::npos) << answer;
    }
    if (i % 5 == 0) poster.post("/data", messages[j].body);
    if (i == 3) {
      const int any = poster.post("/any/path", "{not json");  // answered like any message
      EXPECT_TRUE(any == 200 || any == 499) << any;
      bad_status = poster.post("/data", std::string(5 << 20, 'x'));
    }
  }
  EXPECT_EQ(first_status, 499);  // the calibration instructions, shown by the app
  EXPECT_EQ(bad_status, 413);
  // Once the session streams, the answer is a plain 200 (the loop may still be catching up: up to
  // 10 s, for sanitizer builds on a loaded machine).
  int last = 0;
  for (int k = 0; k < 400 && (last = poster.post("/data", messages.back().body)) != 200; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  EXPECT_EQ(last, 200);
  const auto summary = live.get();
  EXPECT_NE(summary.sensorlogger_counts.find("malformed 1,"), std::string::npos)
      << summary.sensorlogger_counts;
  EXPECT_NE(summary.sensorlogger_counts.find("oversized 1,"), std::string::npos)
      << summary.sensorlogger_counts;
  EXPECT_EQ(summary.conventions.size(), 3u);
  int64_t accepted = 0;
  for (auto n : summary.counters.samples) accepted += n;
  EXPECT_EQ(summary.recorded_packets, accepted);
  EXPECT_EQ(read_recording(options.record).size(), static_cast<size_t>(accepted));
  SCOPED_TRACE(format_summary(summary));
  expect_like_stream(options.out, dir_);
}

INSTANTIATE_TEST_SUITE_P(Conventions, SensorLoggerLoopback,
                         ::testing::Values(SlConventionMode::kIos, SlConventionMode::kStandardised,
                                           SlConventionMode::kAndroid),
                         [](const auto& case_info) {
                           return case_info.param == SlConventionMode::kIos
                                      ? std::string("IosDefault")
                                  : case_info.param == SlConventionMode::kStandardised
                                      ? std::string("IosStandardised")
                                      : std::string("Android");
                         });

TEST_F(LiveLoopback, SensorLoggerLoopThatFellBehindLosesNothing) {
  // Everything arrives while the loop stands still (on_listening runs on its thread): 511 bad
  // messages, then the session with its first pair swapped across the loop's 512-message poll,
  // and the loop starts 0.5 s later. The held message waited well under the reorder wait on the
  // receive clock, and input still queued at the idle check is not idleness.
  auto options = sensorlogger_options(dir_, "sl_behind.npz");
  options.idle_exit_s = 1e-6;
  const auto messages = sensorlogger_session(SlConventionMode::kIos, dir_);
  ASSERT_GT(messages.size(), 3u);
  options.on_listening = [&](const std::vector<int>& ports) {
    HttpPoster poster("127.0.0.1", ports.front());
    for (int i = 0; i < 511; ++i) poster.post("/data", "{}");
    poster.post("/data", messages[1].body);
    poster.post("/data", messages[0].body);
    for (size_t i = 2; i < messages.size(); ++i) poster.post("/data", messages[i].body);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  };
  const auto summary = run_live(options);
  SCOPED_TRACE(format_summary(summary));
  EXPECT_EQ(summary.stop_reason, "--idle-exit");
  const auto& counts = summary.sensorlogger_counts;
  EXPECT_NE(counts.find("malformed 511,"), std::string::npos);
  EXPECT_NE(counts.find("late 0,"), std::string::npos);
  EXPECT_NE(counts.find(" 0 gaps skipped"), std::string::npos);
  expect_like_stream(options.out, dir_);
}

// The same session as a zip export written the way the app writes it (one CSV per sensor).
std::string write_export(SlConventionMode mode, const std::string& dir, const std::string& name) {
  std::vector<SlReading> readings;
  for (const auto& m : sensorlogger_session(mode, dir)) {
    const auto json = core::parse_json(m.body, "message");
    for (const auto& r : json["payload"]) {
      SlReading reading{r["name"].get<std::string>(), r["time"].get<int64_t>(), {}};
      for (const auto& [key, value] : r["values"].items()) {
        if (value.is_number()) reading.values.emplace_back(key, value.get<double>());
      }
      readings.push_back(std::move(reading));
    }
  }
  const std::string path = dir + "/" + name;
  write_sensorlogger_zip(
      path, readings,
      {{"version", "3"},
       {"device name", "iPhone"},
       {"platform", mode == SlConventionMode::kAndroid ? "android" : "ios"},
       {"standardisation", mode == SlConventionMode::kStandardised ? "true" : "false"}});
  return path;
}

TEST_F(LiveLoopback, SensorLoggerZipExportRunsOfflineLikeStream) {
  const auto zip = write_export(SlConventionMode::kStandardised, dir_, "export.zip");
  fs::create_directories(dir_ + "/zip");
  // The real CLI: infer --recording (calibration from the recording's first seconds).
  const std::string bin = mp::testing::binary();
  ASSERT_EQ(core::run_program({bin, "infer", "--weights", dir_ + "/model.pth", "--recording", zip,
                               "--calibrate-seconds", "0.5", "--out", dir_ + "/zip/pred.npz"},
                              {dir_ + "/infer.out", dir_ + "/infer.err"}),
            0)
      << mp::testing::read_text(dir_ + "/infer.err");
  const auto out = mp::testing::read_text(dir_ + "/infer.out");
  EXPECT_NE(out.find("conventions: phone (deviceId recording) → right_phone: Android axes"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("wrote " + dir_ + "/zip/calibration.json"), std::string::npos) << out;
  expect_like_stream(dir_ + "/zip/pred.npz", dir_);
  // The saved calibration instead of calibrating: the same frames once streaming.
  ASSERT_EQ(core::run_program({bin, "infer", "--weights", dir_ + "/model.pth", "--recording", zip,
                               "--calibrate-seconds", "0.5", "--calibration",
                               dir_ + "/zip/calibration.json", "--out", dir_ + "/zip/again.npz"},
                              {"/dev/null", dir_ + "/infer2.err"}),
            0)
      << mp::testing::read_text(dir_ + "/infer2.err");
  EXPECT_TRUE(fs::exists(dir_ + "/zip/again.npz"));
  // Not an export: one line naming the file, exit 2.
  { std::ofstream(dir_ + "/bad.zip") << "not a zip"; }
  mp::testing::expect_bad_input(
      mp::testing::run_cli({"infer", "--weights", dir_ + "/model.pth", "--recording",
                            dir_ + "/bad.zip", "--out", dir_ + "/bad.npz"},
                           dir_ + "/bad"),
      dir_ + "/bad.zip", {dir_ + "/bad.npz"});
}

TEST_F(LiveLoopback, SensorLoggerZipReplaysIntoLiveOverHttp) {
  const auto zip = write_export(SlConventionMode::kIos, dir_, "ios.zip");
  auto options = sensorlogger_options(dir_, "pred_zip_http.npz");
  std::promise<int> port;
  options.on_listening = [&](const std::vector<int>& ports) { port.set_value(ports.front()); };
  auto future = port.get_future();
  auto live = std::async(std::launch::async, [&] { return run_live(options); });
  ReplayOptions replay;
  replay.recording = zip;
  replay.to = "127.0.0.1:" + std::to_string(future.get());
  replay.speed = 8;
  const auto sent = run_replay(replay);
  EXPECT_GT(sent.packets, 0);
  live.get();
  expect_like_stream(options.out, dir_);
}

// A real mosquitto broker on loopback, on a free port; stopped by its pid.
class Broker {
 public:
  Broker(const std::string& dir) {
    std::mt19937 random(std::random_device{}());
    for (int attempt = 0; attempt < 5 && pid_ <= 0; ++attempt) {
      port_ = std::uniform_int_distribution<int>(20000, 60000)(random);
      const std::string conf = dir + "/mosquitto.conf";
      std::ofstream(conf) << "listener " << port_ << " 127.0.0.1\nallow_anonymous true\n";
      const std::string program = "/usr/sbin/mosquitto";
      std::vector<std::string> args = {program, "-c", conf};
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      pid_t pid = 0;
      if (posix_spawn(&pid, program.c_str(), nullptr, nullptr, argv.data(), environ) != 0) return;
      for (int k = 0; k < 60; ++k) {  // until it accepts connections (at most 3 s)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        try {
          MqttPublisher probe({"127.0.0.1", port_, port_}, "--mqtt");
          pid_ = pid;
          return;
        } catch (const Error&) {
        }
        int status = 0;
        if (waitpid(pid, &status, WNOHANG) == pid) break;  // the port was taken: try another
      }
      if (pid_ <= 0) {
        kill(pid, SIGTERM);
        waitpid(pid, nullptr, 0);
      }
    }
  }
  ~Broker() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
  }
  bool running() const { return pid_ > 0; }
  int port() const { return port_; }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
};

TEST_F(LiveLoopback, SensorLoggerThroughARealMosquittoBroker) {
  if (!fs::exists("/usr/sbin/mosquitto")) GTEST_SKIP() << "mosquitto is not installed";
  Broker broker(dir_);
  ASSERT_TRUE(broker.running());
  auto options = sensorlogger_options(dir_, "pred_mqtt.npz");
  options.sensorlogger.clear();
  options.mqtt = "127.0.0.1:" + std::to_string(broker.port());
  options.mqtt_topic = "sensor-logger";
  std::promise<void> ready;
  options.on_listening = [&](const std::vector<int>&) { ready.set_value(); };
  auto subscribed = ready.get_future();
  auto live = std::async(std::launch::async, [&] { return run_live(options); });
  subscribed.get();  // subscribed: QoS 0 loses nothing sent from now on
  MqttPublisher publisher({"127.0.0.1", broker.port(), broker.port()}, "--mqtt");
  for (const auto& m : sensorlogger_session(SlConventionMode::kAndroid, dir_)) {
    publisher.publish("sensor-logger", m.body);
    publisher.publish("other-topic", "{not for us");
  }
  const auto summary = live.get();
  EXPECT_NE(summary.sensorlogger_counts.find("malformed 0,"), std::string::npos)
      << summary.sensorlogger_counts;
  expect_like_stream(options.out, dir_);
  // No broker there: one line naming the flag.
  LiveOptions none = options;
  none.mqtt = "127.0.0.1:1";
  try {
    run_live(none);
    FAIL() << "connected to nothing";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--mqtt 127.0.0.1:1: cannot connect"), std::string::npos)
        << e.what();
  }
}

TEST(TcpTextServer, SendsEachFrameToConnectedClients) {
  TcpTextServer server({"127.0.0.1", 0, 0}, "--unity");
  const int client = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(server.port()));
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  ASSERT_EQ(connect(client, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  for (int i = 0; i < 100 && server.clients() == 0; ++i) {
    server.accept_clients();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(server.clients(), 1);
  server.broadcast("1,2#3,4,5$");
  char buffer[64] = {};
  ASSERT_EQ(recv(client, buffer, sizeof buffer - 1, 0), 10);
  EXPECT_STREQ(buffer, "1,2#3,4,5$");
  close(client);
}

TEST(UdpReceiver, APortInUseIsBadInputNamingThePort) {
  UdpReceiver first({"127.0.0.1", 0, 0}, "--listen");
  const int port = first.ports().front();
  try {
    UdpReceiver second({"127.0.0.1", port, port}, "--listen");
    ADD_FAILURE() << "bound twice";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("port " + std::to_string(port) + " is already in use"),
              std::string::npos);
  }
}

TEST_F(LiveLoopback, CliPortInUseIsOneLineAndExit2) {
  UdpReceiver holder({"127.0.0.1", 0, 0}, "--listen");
  const int port = holder.ports().front();
  const auto r = mp::testing::run_cli("live --weights " + dir_ + "/model.pth --listen 127.0.0.1:" +
                                          std::to_string(port) + " --duration 1",
                                      dir_ + "/busy");
  mp::testing::expect_bad_input(r, "error: --listen 127.0.0.1:" + std::to_string(port) + ": port " +
                                       std::to_string(port) + " is already in use");
  EXPECT_TRUE(r.out.empty()) << r.out;
}

}  // namespace
}  // namespace mp::live
