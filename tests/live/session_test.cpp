// The live session without sockets: calibration on constructed packets, equivalence with the
// streaming pipeline (`stream`), faults counted and ignored, floods, devices leaving, combos.
#include "live/session.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "live/live_fixtures.h"
#include "live/replay.h"
#include "support/tensors.h"

namespace mp::live {
namespace {

using mp::testing::max_diff;

using testing::masked_imu;
using testing::packet_text;
using testing::seeded_model;
using testing::smooth_sequence;

constexpr int64_t kFrames = 30;

struct SessionRun {
  std::vector<LiveFrame> frames;
  SessionCounters counters;
  Calibration calibration;
  std::vector<std::string> messages;
};

class LiveSessionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new infer::LoadedModel(seeded_model());
    pipeline_ = new infer::StreamingPipeline(*model_, -0.9, {});
    sequence_ = new testing::SmoothSequence(smooth_sequence(kFrames));
  }
  static void TearDownTestSuite() {
    delete pipeline_;
    delete model_;
    delete sequence_;
  }

  static ReplayOptions replay_options(double phone_hz = 30, double watch_hz = 30,
                                      double headphone_hz = 30) {
    ReplayOptions o;
    o.data = "x";
    o.calibrate_seconds = 0.5;
    o.phone_hz = phone_hz;
    o.watch_hz = watch_hz;
    o.headphone_hz = headphone_hz;
    return o;
  }

  static std::vector<RecordedPacket> packets(const ReplayOptions& o) {
    return dataset_packets(o, sequence_->acc, sequence_->ori, kFrames, 30, 1.7e9);
  }

  // Feeds datagrams in order, processing after each, as the socket loop does.
  static SessionRun run(const std::vector<RecordedPacket>& datagrams, SessionOptions options = {},
                        const infer::StreamingPipeline* pipeline = nullptr) {
    if (options.calibrate_seconds == 3) options.calibrate_seconds = 0.5;
    SessionRun r;
    LiveSession session(
        pipeline ? *pipeline : *pipeline_, options,
        [&](const LiveFrame& f) { r.frames.push_back(f); }, [] { return 0.0; });
    session.on_message = [&](const std::string& m) { r.messages.push_back(m); };
    for (const auto& d : datagrams) {
      session.receive(d.payload, d.payload.size(), d.receive_s);
      session.process();
    }
    session.finish();
    r.counters = session.counters();
    r.calibration = session.calibration();
    return r;
  }

  static at::Tensor poses(const std::vector<LiveFrame>& frames) {
    std::vector<at::Tensor> p;
    for (const auto& f : frames) p.push_back(f.output.pose_local);
    return at::stack(p);
  }
  static at::Tensor trans(const std::vector<LiveFrame>& frames) {
    std::vector<at::Tensor> p;
    for (const auto& f : frames) p.push_back(f.output.tran);
    return at::stack(p);
  }

  static infer::LoadedModel* model_;
  static infer::StreamingPipeline* pipeline_;
  static testing::SmoothSequence* sequence_;
};
infer::LoadedModel* LiveSessionTest::model_ = nullptr;
infer::StreamingPipeline* LiveSessionTest::pipeline_ = nullptr;
testing::SmoothSequence* LiveSessionTest::sequence_ = nullptr;

double diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

TEST_F(LiveSessionTest, CalibrationRecoversTheRigsFrameMountingsAndBiases) {
  const auto r = run(packets(replay_options()));
  const auto& rig = replay_rig();
  EXPECT_LT(diff(r.calibration.smpl_from_imu, rig.imu_from_smpl.transpose()), 1e-6);
  for (Device d : {Device::kLeftWatch, Device::kRightPhone, Device::kLeftHeadphone}) {
    const int i = static_cast<int>(d);
    ASSERT_TRUE(r.calibration.devices[i].has_value()) << device_name(d);
    EXPECT_LT(diff(r.calibration.devices[i]->device_to_bone, rig.mounting[i].transpose()), 1e-6)
        << device_name(d);
    EXPECT_LT(
        diff(r.calibration.devices[i]->acc_offset, rig.imu_from_smpl.transpose() * rig.bias[i]),
        1e-6);
  }
  EXPECT_FALSE(r.calibration.devices[static_cast<int>(Device::kRightWatch)].has_value());
  EXPECT_EQ(r.counters.calibration_ticks, 30);  // 2 steps × 0.5 s × 30 Hz
}

TEST_F(LiveSessionTest, ReproducesTheStreamingPipelineOnThe30HzGrid) {
  const auto r = run(packets(replay_options()));
  infer::StreamState state(*pipeline_);
  const auto expected =
      infer::stack_outputs(infer::run_stream(*pipeline_, state, masked_imu(*sequence_, "lw_rp_h")));
  ASSERT_EQ(static_cast<int64_t>(r.frames.size()), kFrames);
  EXPECT_LT(max_diff(poses(r.frames), expected.pose_local), 1e-3);
  EXPECT_LT(max_diff(trans(r.frames), expected.tran), 1e-3);
  for (int64_t f = 0; f < kFrames; ++f) {
    EXPECT_EQ(r.frames[f].frame, f);
    EXPECT_NEAR(r.frames[f].time_s, f / 30.0, 1e-9);
    EXPECT_EQ(r.frames[f].combo, "lw_rp_h");
  }
}

TEST_F(LiveSessionTest, StaysCloseWhenDevicesSendAt60And25Hz) {
  const auto r = run(packets(replay_options(60, 60, 25)));
  infer::StreamState state(*pipeline_);
  const auto expected =
      infer::stack_outputs(infer::run_stream(*pipeline_, state, masked_imu(*sequence_, "lw_rp_h")));
  ASSERT_EQ(static_cast<int64_t>(r.frames.size()), kFrames);
  // The earbuds' 25 Hz samples are interpolated onto the 30 Hz ticks; the motion is smooth.
  EXPECT_LT(max_diff(poses(r.frames), expected.pose_local), 0.05);
  EXPECT_GT(r.counters.samples[static_cast<int>(Device::kLeftHeadphone)], 0);
}

TEST_F(LiveSessionTest, LowLatencyModeMatchesToo) {
  infer::StreamingOptions o;
  o.low_latency = true;
  const infer::StreamingPipeline low(*model_, -0.9, o);
  const auto r = run(packets(replay_options()), {}, &low);
  infer::StreamState state(low);
  const auto expected =
      infer::stack_outputs(infer::run_stream(low, state, masked_imu(*sequence_, "lw_rp_h")));
  ASSERT_EQ(static_cast<int64_t>(r.frames.size()), kFrames);
  EXPECT_LT(max_diff(poses(r.frames), expected.pose_local), 1e-3);
}

TEST_F(LiveSessionTest, CountsAndIgnoresBadDatagrams) {
  const auto clean = packets(replay_options());
  std::vector<RecordedPacket> noisy;
  const std::vector<std::string> garbage = {"garbage",
                                            "left;phone:1 2 3",
                                            std::string(3000, 'x'),
                                            "left;phone:1 2 0 0 0 0 0 0 1\xfe",
                                            "up;phone:1 2 0 0 0 0 0 0 1",
                                            "left;watch:1 2 nan 0 0 0 0 0 1",
                                            "stop"};
  for (size_t i = 0; i < clean.size(); ++i) {
    noisy.push_back(clean[i]);
    if (i % 10 == 5) {
      for (const auto& g : garbage) noisy.push_back({clean[i].receive_s, 0, g});
      noisy.push_back(clean[i]);  // a repeated packet: its timestamp does not advance
      if (i >= 3) noisy.push_back(clean[i - 3]);  // and one from the past
    }
  }
  const auto a = run(clean);
  const auto b = run(noisy);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  EXPECT_EQ(max_diff(poses(a.frames), poses(b.frames)), 0.0);
  const int64_t bursts = static_cast<int64_t>((clean.size() + 4) / 10);
  const auto& f = b.counters.faults;
  EXPECT_EQ(f[static_cast<int>(Fault::kMalformed)], bursts);
  EXPECT_EQ(f[static_cast<int>(Fault::kTruncated)], bursts);
  EXPECT_EQ(f[static_cast<int>(Fault::kOversized)], bursts);
  EXPECT_EQ(f[static_cast<int>(Fault::kNotUtf8)], bursts);
  EXPECT_EQ(f[static_cast<int>(Fault::kUnknownDevice)], bursts);
  EXPECT_EQ(f[static_cast<int>(Fault::kBadValue)], bursts);
  EXPECT_GE(f[static_cast<int>(Fault::kTimeBack)], 2 * bursts - 1);
  EXPECT_EQ(b.counters.stops, bursts);
}

TEST_F(LiveSessionTest, AFloodStaysBoundedAndKeepsTheClock) {
  // The phone at 10× its rate (300 Hz): the ticks still come at 30 Hz of device time, the
  // buffers stay bounded, and the frames are those of the 30 Hz stream.
  SessionOptions options;
  options.device_buffer = 64;
  const auto flood = run(packets(replay_options(300, 30, 30)), options);
  const auto normal = run(packets(replay_options()));
  ASSERT_EQ(flood.frames.size(), normal.frames.size());
  EXPECT_LT(max_diff(poses(flood.frames), poses(normal.frames)), 1e-3);
  EXPECT_LE(flood.counters.max_buffered, 64);
  EXPECT_GT(flood.counters.samples[static_cast<int>(Device::kRightPhone)], 10 * kFrames);
}

TEST_F(LiveSessionTest, DropsASilentDeviceAfterHalfASecond) {
  SessionOptions options;
  options.calibration = Calibration{};
  for (Device d : {Device::kLeftWatch, Device::kRightPhone})
    options.calibration->devices[static_cast<int>(d)] = DeviceCalibration{};
  std::vector<RecordedPacket> datagrams;
  for (int i = 0; i <= 60; ++i) {  // 2 s at 30 Hz; the watch stops after 1 s
    const double t = i / 30.0;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3 * std::sin(t), Eigen::Vector3d::UnitY()));
    if (t <= 1.0 + 1e-9) datagrams.push_back({t, 0, packet_text(Device::kLeftWatch, t, q)});
    datagrams.push_back({t, 0, packet_text(Device::kRightPhone, t, q)});
  }
  const auto r = run(datagrams, options);
  ASSERT_EQ(r.frames.size(), 61u);  // every tick emitted, across the switch
  int first_rp = -1;
  for (size_t i = 0; i < r.frames.size(); ++i) {
    EXPECT_NEAR(r.frames[i].time_s, i / 30.0, 1e-9);
    if (first_rp < 0 && r.frames[i].combo == "rp") first_rp = static_cast<int>(i);
  }
  ASSERT_GE(first_rp, 0);
  EXPECT_EQ(r.frames[first_rp - 1].combo, "lw_rp");
  // Held for 0.5 s after its last sample at 1.0 s, then dropped.
  EXPECT_NEAR(r.frames[first_rp].time_s, 1.5, 1.5 / 30);
  EXPECT_EQ(r.counters.combo_switches, 1);
  // The root continues across the switch (no jump back to the origin).
  const auto before = r.frames[first_rp - 1].output.tran, after = r.frames[first_rp].output.tran;
  EXPECT_LT(max_diff(before, after), 0.5);
}

TEST_F(LiveSessionTest, PausesWithAWarningOnAnUntrainedSet) {
  SessionOptions options;
  options.calibration = Calibration{};
  for (Device d : {Device::kLeftWatch, Device::kRightWatch})
    options.calibration->devices[static_cast<int>(d)] = DeviceCalibration{};
  std::vector<RecordedPacket> datagrams;
  for (int i = 0; i < 30; ++i) {
    datagrams.push_back({i / 30.0, 0, packet_text(Device::kLeftWatch, i / 30.0)});
    datagrams.push_back({i / 30.0, 0, packet_text(Device::kRightWatch, i / 30.0)});
  }
  const auto r = run(datagrams, options);
  EXPECT_TRUE(r.frames.empty());
  EXPECT_EQ(r.counters.paused_ticks, 30);
  bool warned = false;
  for (const auto& m : r.messages)
    warned = warned || m.find("slots lw_rw are not a trained combo") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST_F(LiveSessionTest, CompatFeedsRpFromTheLeftPhone) {
  SessionOptions options;
  options.compat = true;
  options.calibration = Calibration{};
  options.calibration->devices[static_cast<int>(Device::kLeftPhone)] = DeviceCalibration{};
  std::vector<RecordedPacket> datagrams;
  for (int i = 0; i < 10; ++i)
    datagrams.push_back({i / 30.0, 0, packet_text(Device::kLeftPhone, i / 30.0)});
  datagrams.push_back(
      {0.4, 0, packet_text(Device::kRightHeadphone, 0.4)});  // no entry in the original's map
  const auto r = run(datagrams, options);
  ASSERT_FALSE(r.frames.empty());
  EXPECT_EQ(r.frames.front().combo, "rp");
  EXPECT_EQ(r.counters.faults[static_cast<int>(Fault::kUnknownDevice)], 1);
  options.compat = false;
  EXPECT_EQ(run(datagrams, options).frames.front().combo, "lp");
}

TEST_F(LiveSessionTest, IgnoresADeviceClockThatJumpsFarAhead) {
  SessionOptions options;
  options.calibration = Calibration{};
  options.calibration->devices[static_cast<int>(Device::kRightPhone)] = DeviceCalibration{};
  std::vector<RecordedPacket> datagrams;
  for (int i = 0; i < 30; ++i) {
    datagrams.push_back({i / 30.0, 0, packet_text(Device::kRightPhone, i / 30.0)});
    if (i == 10) datagrams.push_back({i / 30.0, 0, packet_text(Device::kRightPhone, 1e6)});
  }
  const auto r = run(datagrams, options);
  EXPECT_EQ(r.frames.size(), 30u);
  EXPECT_EQ(r.counters.faults[static_cast<int>(Fault::kTimeBack)], 1);
}

}  // namespace
}  // namespace mp::live
