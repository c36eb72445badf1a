// The app's wire format (docs/method.md §11.1): valid packets and every rejected kind.
#include "live/packet.h"

#include <gtest/gtest.h>

#include <string>

#include "live/slot_map.h"

namespace mp::live {
namespace {

const char* kPhone = "left;phone:1700000000.5 12.25 0.1 -0.2 0.3 0 0 0.6 0.8";

TEST(ParsePacket, ReadsNineFloatsInTheOriginalsOrder) {
  const auto r = parse_packet(kPhone);
  ASSERT_TRUE(r.packet.has_value());
  EXPECT_FALSE(r.fault.has_value());
  EXPECT_EQ(r.packet->device, Device::kLeftPhone);
  EXPECT_DOUBLE_EQ(r.packet->unix_s, 1700000000.5);
  EXPECT_DOUBLE_EQ(r.packet->sensor_s, 12.25);
  EXPECT_DOUBLE_EQ(r.packet->acc_g[1], -0.2);
  EXPECT_DOUBLE_EQ(r.packet->quat_xyzw[2], 0.6);  // z
  EXPECT_DOUBLE_EQ(r.packet->quat_xyzw[3], 0.8);  // w last
  EXPECT_FALSE(r.packet->has_euler);
}

TEST(ParsePacket, ReadsTwelveFloatsAndEveryDevice) {
  const auto r = parse_packet("Right;Headphone:1 2 0 0 0 0 0 0 1 0.1 0.2 0.3\n");
  ASSERT_TRUE(r.packet.has_value());
  EXPECT_EQ(r.packet->device, Device::kRightHeadphone);
  EXPECT_TRUE(r.packet->has_euler);
  EXPECT_DOUBLE_EQ(r.packet->euler_rad[2], 0.3);
  EXPECT_EQ(parse_packet("right;watch:1 2 0 0 0 0 0 0 1").packet->device, Device::kRightWatch);
  EXPECT_EQ(parse_packet("left;headphone:1 2 0 0 0 0 0 0 1").packet->device,
            Device::kLeftHeadphone);
}

TEST(ParsePacket, IgnoresStop) {
  const auto r = parse_packet("stop");
  EXPECT_TRUE(r.stop);
  EXPECT_FALSE(r.packet || r.fault);
}

Fault fault_of(const std::string& text) {
  const auto r = parse_packet(text);
  EXPECT_FALSE(r.packet.has_value()) << text;
  return r.fault.value_or(Fault::kOverflow);
}

TEST(ParsePacket, ClassifiesEveryBadInput) {
  EXPECT_EQ(fault_of("hello"), Fault::kMalformed);
  EXPECT_EQ(fault_of("left:phone;1 2 3"), Fault::kMalformed);
  EXPECT_EQ(fault_of("left;phone:1 2 x 0 0 0 0 0 1"), Fault::kMalformed);
  EXPECT_EQ(fault_of("left;phone:1,2,0,0,0,0,0,0,1"), Fault::kMalformed);
  EXPECT_EQ(fault_of("left;phone:1 2 0 0 0 0 0 0 1 5"), Fault::kMalformed);        // 10 floats
  EXPECT_EQ(fault_of("left;phone:1 2 0 0 0 0 0 0 1 5 5 5 5"), Fault::kMalformed);  // 13
  EXPECT_EQ(fault_of("left;phone:1 2 0 0 0 0 0"), Fault::kTruncated);
  EXPECT_EQ(fault_of("left;phone:"), Fault::kTruncated);
  EXPECT_EQ(fault_of("middle;phone:1 2 0 0 0 0 0 0 1"), Fault::kUnknownDevice);
  EXPECT_EQ(fault_of("left;tablet:1 2 0 0 0 0 0 0 1"), Fault::kUnknownDevice);
  EXPECT_EQ(fault_of("left;phone:1 2 nan 0 0 0 0 0 1"), Fault::kBadValue);
  EXPECT_EQ(fault_of("left;phone:1 2 0 0 0 0 0 0 inf"), Fault::kBadValue);
  EXPECT_EQ(fault_of("left;phone:1 2 0 0 0 0 0 0 0"), Fault::kBadValue);  // zero quaternion
  EXPECT_EQ(fault_of(std::string("left;phone:1 2 0 0 0 0 0 0 1") + std::string(3000, ' ')),
            Fault::kOversized);
  EXPECT_EQ(fault_of("left;phone:1 2 0 0 0 0 0 0 1\xff"), Fault::kNotUtf8);
  EXPECT_EQ(fault_of("left;phone:1 2 0 0 0 0 0 0 \xc3"), Fault::kNotUtf8);  // cut sequence
  EXPECT_EQ(fault_of(std::string("\xc0\xaf")), Fault::kNotUtf8);            // overlong
  // A datagram the receiver saw longer than its buffer is oversized whatever it kept.
  EXPECT_EQ(parse_packet(kPhone, 5000).fault, Fault::kOversized);
}

TEST(ValidUtf8, AcceptsMultiByteText) {
  EXPECT_TRUE(is_valid_utf8("left \xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80"));
  EXPECT_FALSE(is_valid_utf8("\xed\xa0\x80"));  // a UTF-16 surrogate
}

TEST(FormatPacket, RoundTripsThroughTheParser) {
  DevicePacket p;
  p.device = Device::kRightWatch;
  p.unix_s = 1765432100.123456;
  p.sensor_s = 4321.000125;
  p.acc_g = {0.125, -1.5e-3, 2};
  p.quat_xyzw = {0.1, 0.2, 0.3, 0.9273618495495703};
  const auto r = parse_packet(format_packet(p));
  ASSERT_TRUE(r.packet.has_value()) << format_packet(p);
  EXPECT_EQ(r.packet->device, p.device);
  EXPECT_NEAR(r.packet->unix_s, p.unix_s, 1e-6);
  EXPECT_NEAR(r.packet->sensor_s, p.sensor_s, 1e-6);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r.packet->acc_g[k], p.acc_g[k], 1e-8);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(r.packet->quat_xyzw[k], p.quat_xyzw[k], 1e-8);
}

// Found by fuzzing: a timestamp of 80 digits (parsed as a number like any other) was cut by a
// fixed 64-byte buffer, and the text no longer parsed.
TEST(FormatPacket, KeepsEveryDigitOfAnAbsurdTimestamp) {
  DevicePacket p;
  p.device = Device::kLeftWatch;
  p.unix_s = 8.8e79;
  p.sensor_s = -1e300;
  p.quat_xyzw = {0, 0, 0, 1};
  const std::string text = format_packet(p);
  const auto r = parse_packet(text);
  ASSERT_TRUE(r.packet.has_value()) << text;
  EXPECT_EQ(r.packet->unix_s, p.unix_s);
  EXPECT_EQ(r.packet->sensor_s, p.sensor_s);
}

TEST(SlotMap, MapsBySideByDefaultAndSwapsPhonesUnderCompat) {
  // D19 default: lw, rw from the watches, lp/rp from the left/right phone, h from either headphone.
  const std::array<int, kNumDevices> by_side = {2, 0, 4, 3, 1, 4};
  EXPECT_EQ(slot_map(false), by_side);
  // The original's slot <- wire id [1, 4, 3, 0, 2] (§11.4): lp <- Right_phone, rp <- Left_phone.
  const auto compat = slot_map(true);
  EXPECT_EQ(compat[static_cast<int>(Device::kRightPhone)], 2);
  EXPECT_EQ(compat[static_cast<int>(Device::kLeftPhone)], 3);
  EXPECT_EQ(compat[static_cast<int>(Device::kLeftWatch)], 0);
  EXPECT_EQ(compat[static_cast<int>(Device::kRightWatch)], 1);
  EXPECT_EQ(compat[static_cast<int>(Device::kLeftHeadphone)], 4);
  EXPECT_EQ(compat[static_cast<int>(Device::kRightHeadphone)], -1);
  EXPECT_EQ(device_for_slot(2, true), static_cast<int>(Device::kRightPhone));
  EXPECT_EQ(device_for_slot(4, false), static_cast<int>(Device::kLeftHeadphone));
}

}  // namespace
}  // namespace mp::live
