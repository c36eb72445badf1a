// End to end on loopback (127.0.0.1): `replay --data` into `live --out` reproduces `stream`'s
// predictions; in-process at 60/60/25 Hz; the Unity TCP server; a port in use.
#include "live/live_job.h"

#include <ATen/ATen.h>
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <random>
#include <thread>

#include "core/error.h"
#include "core/process.h"
#include "e2e/cli_runner.h"
#include "infer/stream_replay.h"
#include "io/dataset_file.h"
#include "io/npz.h"
#include "live/live_fixtures.h"
#include "live/replay.h"
#include "live/sockets.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "support/datasets.h"
#include "support/tensors.h"

namespace mp::live {
namespace {
namespace fs = std::filesystem;

constexpr int64_t kFrames = 40;

using testing_support::max_diff;

class LiveLoopback : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = testing::TempDir() + "/live_loopback";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    at::manual_seed(3);
    models::MobilePoserNet net;
    models::save_weights(*net, dir_ + "/model.pth");
    const auto seq = testing_fixtures::smooth_sequence(kFrames);
    testing_support::write_dataset(
        dir_ + "/test.h5",
        testing_support::imu_record("smooth.npz",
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
    const std::string bin = e2e::binary();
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
    const auto err = e2e::read_text(dir_ + "/live.err");
    if (err.find("already in use") != std::string::npos) continue;
    ASSERT_EQ(e2e::read_text(dir_ + "/live.rc"), "0\n") << err;
    break;
  }
  const auto out = e2e::read_text(dir_ + "/live.out");
  EXPECT_NE(out.find("wrote out/pred.npz (" + std::to_string(kFrames) + " frames)"),
            std::string::npos)
      << out << e2e::read_text(dir_ + "/live.err") << e2e::read_text(dir_ + "/replay.out");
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
  const auto r = e2e::run_cli("live --weights " + dir_ + "/model.pth --listen 127.0.0.1:" +
                                  std::to_string(port) + " --duration 1",
                              dir_ + "/busy");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("error: --listen 127.0.0.1:" + std::to_string(port) + ": port " +
                       std::to_string(port) + " is already in use"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

}  // namespace
}  // namespace mp::live
