// The translation solver (translation_solver.h).
#include "motion/detail/translation_solver.h"

#include <ATen/core/Tensor.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "motion/detail/gait.h"
#include "motion/detail/motion_math.h"

namespace mp::motion::detail {

Translation solve_translation(const body::KinematicsResult& fk, const std::vector<Pose>& poses,
                              const Skeleton& sk, double fps) {
  // Contact points in bone frames: under the foot joint (toe bone), under the heel (foot bone).
  const std::array<double, 3> ball_offset{0, -sk.ball_in_foot.y(), 0};
  const Eigen::Vector3d heel = sk.heel_in_foot - sk.ankle_in_foot;
  const std::array<double, 3> heel_offset{heel.x(), heel.y(), heel.z()};
  const int64_t frames = static_cast<int64_t>(poses.size());
  const auto joints = fk.joints.accessor<double, 3>();
  const auto rot = fk.global_rot.accessor<double, 4>();
  auto point_y = [&](int64_t f, int joint, const std::array<double, 3>& offset) {
    double y = joints[f][joint][1];
    for (int c = 0; c < 3; ++c) y += rot[f][joint][1][c] * offset[c];
    return y;
  };
  std::vector<double> lowest(frames);
  std::vector<std::array<double, 2>> foot_low(frames);
  for (int64_t f = 0; f < frames; ++f) {
    for (int k = 0; k < 2; ++k) {
      foot_low[f][k] = std::min(point_y(f, 10 + k, ball_offset), point_y(f, 7 + k, heel_offset));
    }
    lowest[f] = std::min(foot_low[f][0], foot_low[f][1]);
  }
  auto grounded = [&](int64_t f) { return poses[f].contact[0] || poses[f].contact[1]; };

  Translation out;
  out.pinned.assign(frames, -1);
  std::vector<Eigen::Vector3d>& tran = out.tran;
  tran.resize(frames);
  const double dt = 1 / fps;
  int pinned = foot_low[0][1] < foot_low[0][0] - 1e-6 ? 1 : 0;
  tran[0] = {0, -lowest[0], 0};
  out.pinned[0] = pinned;
  std::array<double, 2> flight_velocity{0, 0};  // horizontal (x, z), m/s
  bool landing = false;
  for (int64_t f = 1; f < frames; ++f) {
    if (grounded(f)) {
      const auto& contact = poses[f].contact;
      const bool keep = contact[pinned] && poses[f - 1].contact[pinned] && !landing;
      if (!keep) {
        if (contact[0] && contact[1]) {
          pinned = foot_low[f][1] < foot_low[f][0] - 1e-6 ? 1 : 0;
        } else {
          pinned = contact[0] ? 0 : 1;
        }
      }
      if (landing) {
        tran[f] = {tran[f - 1].x() + flight_velocity[0] * dt, 0,
                   tran[f - 1].z() + flight_velocity[1] * dt};
        landing = false;
      } else {
        const int j = 10 + pinned;
        tran[f] = {tran[f - 1].x() - (joints[f][j][0] - joints[f - 1][j][0]), 0,
                   tran[f - 1].z() - (joints[f][j][2] - joints[f - 1][j][2])};
      }
      tran[f].y() = -lowest[f];
      out.pinned[f] = pinned;
      continue;
    }
    // Airborne from f to land - 1.
    const int64_t takeoff = f - 1;
    int64_t land = f;
    while (land < frames && !grounded(land)) ++land;
    flight_velocity = {0, 0};
    if (takeoff >= 1) {
      flight_velocity = {(tran[takeoff].x() - tran[takeoff - 1].x()) * fps,
                         (tran[takeoff].z() - tran[takeoff - 1].z()) * fps};
    }
    const double y0 = tran[takeoff].y();
    const double y1 = land < frames ? -lowest[land] : y0;
    const double span = static_cast<double>(land - takeoff) * dt;
    const double vy = (y1 - y0) / span + kGravity * span / 2;
    for (int64_t g = f; g < land; ++g) {
      const double tau = static_cast<double>(g - takeoff) * dt;
      tran[g] = {tran[takeoff].x() + flight_velocity[0] * tau,
                 y0 + vy * tau - kGravity * tau * tau / 2,
                 tran[takeoff].z() + flight_velocity[1] * tau};
      tran[g].y() = std::max(tran[g].y(), -lowest[g]);  // never through the floor
    }
    landing = true;
    f = land - 1;
  }
  return out;
}

void hold_second_foot(const body::KinematicsResult& fk, const Translation& translation,
                      const Skeleton& sk, std::vector<Pose>& poses) {
  const auto joints = fk.joints.accessor<double, 3>();
  const auto rot = fk.global_rot.accessor<double, 4>();
  const int64_t frames = static_cast<int64_t>(poses.size());
  Eigen::Vector3d held = Eigen::Vector3d::Zero();
  for (int64_t f = 0; f < frames; ++f) {
    const int pinned = translation.pinned[f];
    if (pinned < 0 || !poses[f].contact[0] || !poses[f].contact[1]) continue;
    const int other = 1 - pinned;
    const Eigen::Vector3d tran = translation.tran[f];
    const Eigen::Vector3d foot = Eigen::Vector3d{joints[f][10 + other][0], joints[f][10 + other][1],
                                                 joints[f][10 + other][2]} +
                                 tran;
    const bool start = f == 0 || translation.pinned[f - 1] != pinned || !poses[f - 1].contact[0] ||
                       !poses[f - 1].contact[1];
    if (start) held = foot;
    FootState target;
    const int ankle = 7 + other;
    target.ankle = Eigen::Vector3d{joints[f][ankle][0] + held.x() - foot.x(), joints[f][ankle][1],
                                   joints[f][ankle][2] + held.z() - foot.z()} +
                   tran;
    // Yaw and pitch of the foot's forward axis (its roll is dropped: the foot lies flat).
    target.yaw = std::atan2(rot[f][ankle][0][2], rot[f][ankle][2][2]);
    target.pitch = -std::asin(std::clamp(rot[f][ankle][1][2], -1.0, 1.0));
    leg_ik(sk, other, tran, euler(poses[f].joint[0]), poses[f].joint[0].y, target, poses[f]);
  }
}

}  // namespace mp::motion::detail
