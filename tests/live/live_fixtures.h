// Shared fixtures of the live tests: the seeded random network of tests/support, a smooth synthetic
// sequence (acc, ori of the 5 slots) and its masked network input, app packets of one device.
#pragma once

#include <ATen/ATen.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <string>
#include <vector>

#include "data/device_combo.h"
#include "live/packet.h"
#include "support/models.h"

namespace mp::live::testing {

using mp::testing::seeded_model;

// acc [T,5,3] m/s² and ori [T,5,3,3] (rotations about tilted axes), smooth at 30 fps so that
// resampling from other rates changes little.
struct SmoothSequence {
  int64_t frames = 0;
  std::vector<float> acc, ori;
};

inline SmoothSequence smooth_sequence(int64_t frames) {
  SmoothSequence s;
  s.frames = frames;
  for (int64_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / 30;
    for (int slot = 0; slot < 5; ++slot) {
      for (int k = 0; k < 3; ++k)
        s.acc.push_back(static_cast<float>(2 * std::sin(1.7 * t + slot + 0.9 * k)));
      const Eigen::Vector3d axis =
          Eigen::Vector3d(1 + slot, 0.5 * std::cos(t), -0.3 + 0.2 * slot).normalized();
      const Eigen::Matrix3d r =
          Eigen::AngleAxisd(0.8 * std::sin(1.3 * t + slot), axis).toRotationMatrix();
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) s.ori.push_back(static_cast<float>(r(i, j)));
      }
    }
  }
  return s;
}

// The network input `stream` builds for a combo (docs/method.md §4.3): acc / 30, others zero.
// [T,60].
inline at::Tensor masked_imu(const SmoothSequence& s, const std::string& combo) {
  const auto mask = data::parse_combo(combo).mask();
  const auto acc = at::tensor(s.acc, at::kFloat).reshape({s.frames, 5, 3}) / 30.0;
  const auto ori = at::tensor(s.ori, at::kFloat).reshape({s.frames, 5, 9});
  auto m = at::zeros({1, 5, 1}, at::kFloat);
  for (int k = 0; k < 5; ++k) m[0][k][0] = mask[k] ? 1.0 : 0.0;
  return at::cat({(acc * m).reshape({s.frames, 15}), (ori * m).reshape({s.frames, 45})}, 1)
      .contiguous();
}

// One packet of `device` at session time t: orientation `q` (device to device-world), device-frame
// acceleration in g; unix = 1.7e9 + t, sensor clock 100 + 7·id + t.
inline std::string packet_text(Device device, double t,
                               const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity(),
                               Eigen::Vector3d acc_g = Eigen::Vector3d::Zero()) {
  DevicePacket p;
  p.device = device;
  p.unix_s = 1.7e9 + t;
  p.sensor_s = 100 + 7 * static_cast<int>(device) + t;
  p.acc_g = {acc_g.x(), acc_g.y(), acc_g.z()};
  p.quat_xyzw = {q.x(), q.y(), q.z(), q.w()};
  return format_packet(p);
}

}  // namespace mp::live::testing
