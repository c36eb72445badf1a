// Dataset sequences as app packets: per-device rates and sensor clocks, the calibration phases.
#include "live/replay.h"

#include <gtest/gtest.h>

#include <map>

#include "core/error.h"
#include "live/device_stream.h"
#include "live/live_fixtures.h"

namespace mp::live {
namespace {

TEST(DatasetPackets, SendsEachDeviceAtItsRateAndClock) {
  const auto seq = testing::smooth_sequence(31);  // 1 s of motion
  ReplayOptions o;
  o.data = "x";
  o.calibrate_seconds = 1;
  const auto packets = dataset_packets(o, seq.acc, seq.ori, seq.frames, 30, 1.7e9);
  std::map<Device, int> count;
  std::map<Device, double> first_sensor;
  double last = -1;
  for (const auto& p : packets) {
    EXPECT_GE(p.receive_s, last);  // sorted by send time
    last = p.receive_s;
    const auto parsed = parse_packet(p.payload);
    ASSERT_TRUE(parsed.packet) << p.payload;
    EXPECT_EQ(p.port_index, static_cast<int>(parsed.packet->device));
    if (!count[parsed.packet->device]++)
      first_sensor[parsed.packet->device] = parsed.packet->sensor_s;
    EXPECT_NEAR(parsed.packet->unix_s - 1.7e9, p.receive_s, 1e-5);
  }
  // 3 s (two 1 s phases + 1 s of motion) at 60, 60, 25 Hz, both ends included.
  EXPECT_EQ(count[Device::kLeftWatch], 181);
  EXPECT_EQ(count[Device::kRightPhone], 181);
  EXPECT_EQ(count[Device::kLeftHeadphone], 76);
  EXPECT_EQ(count.size(), 3u);                                                     // lw_rp_h
  EXPECT_NE(first_sensor[Device::kLeftWatch], first_sensor[Device::kRightPhone]);  // own clocks
}

TEST(DatasetPackets, HoldsThePhoneInTheSmplFrameDuringStepOne) {
  const auto seq = testing::smooth_sequence(5);
  ReplayOptions o;
  o.data = "x";
  o.combo = "rp";
  o.calibrate_seconds = 0.5;
  o.phone_hz = 30;
  const auto packets = dataset_packets(o, seq.acc, seq.ori, seq.frames, 30, 1.7e9);
  const auto& rig = replay_rig();
  const auto step1 = *parse_packet(packets.front().payload).packet;
  const auto step2 = *parse_packet(packets[20].payload).packet;  // t = 0.67 s: T-pose
  const auto ori = [](const DevicePacket& p) { return to_sample(p, 0, 0).ori.toRotationMatrix(); };
  EXPECT_LT((ori(step1) - rig.imu_from_smpl).cwiseAbs().maxCoeff(), 1e-7);
  const int rp = static_cast<int>(Device::kRightPhone);
  EXPECT_LT((ori(step2) - rig.imu_from_smpl * rig.mounting[rp]).cwiseAbs().maxCoeff(), 1e-7);
  // At rest only the bias is measured (device world).
  EXPECT_LT((to_sample(step2, 0, 0).acc - rig.bias[rp]).cwiseAbs().maxCoeff(), 1e-7);
}

TEST(ReplayOptions, RejectsBadValues) {
  ReplayOptions o;
  EXPECT_THROW(o.validate(), Error);  // no input
  o.recording = "r.csv";
  o.speed = 0;
  EXPECT_THROW(o.validate(), Error);
  o.speed = 2;
  o.to = "localhost";
  EXPECT_THROW(o.validate(), Error);
  o.to = "127.0.0.1:9000-9004";
  EXPECT_NO_THROW(o.validate());
}

}  // namespace
}  // namespace mp::live
