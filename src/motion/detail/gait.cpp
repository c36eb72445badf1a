// Gait clips (gait.h): the path and gait-cycle timeline, footsteps, swing arcs, leg IK, pelvis
// height.
#include "motion/detail/gait.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include "core/constants.h"
#include "motion/detail/motion_math.h"

namespace mp::motion::detail {
namespace {

struct GaitStyle {
  double stance;         // fraction of the cycle a foot is on the ground
  double nominal_speed;  // m/s at which heel strike, push-off and body motion reach full size
  double strike_deg;     // toes up at contact (heel rocker)
  double push_off_deg;   // heel lift at toe-off, on top of 15° (also when stepping on the spot)
  double rise_start;     // stance fraction where the heel starts to rise
  double lift;           // m, extra ankle lift at mid-swing
  double drop;           // m, pelvis below its standing height at full size
  double lean_deg, spine_deg, arm_swing_deg, elbow_deg, pelvis_yaw_deg, pelvis_roll_deg;
  double sway;        // m, pelvis shift towards the stance foot
  double over_ankle;  // stance fraction at which the pelvis passes over the ankle
};
// Walking: stance 60 % of the cycle; running: 36 %, so each step has a flight phase (Novacheck
// 1998, "The biomechanics of running", Gait & Posture 7).
constexpr GaitStyle kWalkStyle{0.60, 1.3, 8, 20, 0.40, 0.05, 0.022, 3, 2, 16, 14, 4, 2, 0.02, 0.4};
constexpr GaitStyle kJogStyle{0.36, 2.8, 3, 25, 0.20, 0.15, 0.04, 6, 6, 30, 80, 6, 3, 0.01, 0.3};

// A stretch of gait with constant targets; neighbours blend over ±kBlend seconds.
struct GaitSegment {
  double duration;      // s
  double heading_rate;  // rad/s
  double speed;         // m/s
  double activity;      // 0 standing still .. 1 stepping
  double period;        // s per gait cycle (two steps)
};

constexpr double kBlend = 0.4;  // s

// Gait controls sampled on the frame grid (extended past the clip so the last steps can be placed).
struct GaitTimeline {
  double fps = 60;
  std::vector<double> phase, heading, speed, activity;
  std::vector<Eigen::Vector3d> centre;  // the pelvis path on the floor

  // Linear interpolation on the grid, linear extrapolation beyond it.
  double at(const std::vector<double>& v, double t) const {
    const double x = t * fps;
    const int64_t n = static_cast<int64_t>(v.size());
    const int64_t i = std::clamp<int64_t>(static_cast<int64_t>(std::floor(x)), 0, n - 2);
    return lerp(v[i], v[i + 1], x - static_cast<double>(i));
  }
  double clamped(const std::vector<double>& v, double t) const {
    return at(v, std::clamp(t, 0.0, static_cast<double>(v.size() - 1) / fps));
  }
  Eigen::Vector3d centre_at(double t) const {
    const double x = t * fps;
    const int64_t n = static_cast<int64_t>(centre.size());
    const int64_t i = std::clamp<int64_t>(static_cast<int64_t>(std::floor(x)), 0, n - 2);
    const double u = x - static_cast<double>(i);
    return centre[i] + u * (centre[i + 1] - centre[i]);
  }
  // The time at which the (increasing) phase reaches `target`.
  double time_of_phase(double target) const {
    const int64_t n = static_cast<int64_t>(phase.size());
    int64_t i = 0;
    if (target >= phase[n - 1]) {
      i = n - 2;
    } else if (target > phase[0]) {
      i = std::upper_bound(phase.begin(), phase.end(), target) - phase.begin() - 1;
    }
    const double u = (target - phase[i]) / (phase[i + 1] - phase[i]);
    return (static_cast<double>(i) + u) / fps;
  }
};

GaitTimeline gait_timeline(const std::vector<GaitSegment>& segments, double heading0,
                           int64_t frames, double fps) {
  std::vector<double> starts;
  double total = 0;
  for (const auto& s : segments) {
    starts.push_back(total);
    total += s.duration;
  }
  // Each quantity is the segment's value, blended with its neighbours around the boundaries.
  auto value_at = [&](double t, double GaitSegment::*field) {
    size_t i = 0;
    while (i + 1 < segments.size() && t >= starts[i + 1]) ++i;
    double v = segments[i].*field;
    if (i + 1 < segments.size()) {
      const double edge = starts[i + 1];
      v = lerp(v, segments[i + 1].*field, smoothstep(edge - kBlend, edge + kBlend, t));
    }
    if (i > 0) {
      const double edge = starts[i];
      v = lerp(segments[i - 1].*field, v, smoothstep(edge - kBlend, edge + kBlend, t));
    }
    return v;
  };
  GaitTimeline tl;
  tl.fps = fps;
  const int64_t n = frames + static_cast<int64_t>(std::ceil(3 * fps)) + 2;
  const double dt = 1 / fps;
  double phase = 0, heading = heading0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int64_t f = 0; f < n; ++f) {
    const double t = static_cast<double>(f) * dt;
    const double speed = value_at(t, &GaitSegment::speed);
    tl.phase.push_back(phase);
    tl.heading.push_back(heading);
    tl.speed.push_back(speed);
    tl.activity.push_back(value_at(t, &GaitSegment::activity));
    tl.centre.push_back(centre);
    phase += dt / value_at(t, &GaitSegment::period);
    const double rate = value_at(t, &GaitSegment::heading_rate);
    const double mid_heading = heading + 0.5 * dt * rate;
    centre =
        centre + (speed * dt) * Eigen::Vector3d{std::sin(mid_heading), 0, std::cos(mid_heading)};
    heading += dt * rate;
  }
  return tl;
}

struct Footstep {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // floor point under the ankle, foot flat
  double yaw = 0;
  double size = 0;      // 0..1: heel strike and push-off amplitude
  double activity = 0;  // 0..1
};

// Stance n of a foot (0 left, 1 right) covers phases [n + foot/2, n + foot/2 + stance): the foot is
// put down beside the pelvis path where the pelvis is at mid-stance, pointing along the heading.
Footstep footstep(const GaitTimeline& tl, const GaitStyle& style, const Skeleton& sk, int foot,
                  double n) {
  const double t = tl.time_of_phase(n + 0.5 * foot + style.over_ankle * style.stance);
  Footstep fs;
  fs.yaw = tl.at(tl.heading, t);
  const double side = foot == 0 ? 1.0 : -1.0;
  fs.origin = tl.centre_at(t) + rot_y(fs.yaw) * Eigen::Vector3d{side * sk.rest[1].x(), 0, 0};
  fs.origin.y() = 0;
  fs.activity = std::clamp(tl.clamped(tl.activity, t), 0.0, 1.0);
  fs.size = std::clamp(tl.clamped(tl.speed, t) / style.nominal_speed, 0.0, 1.0) * fs.activity;
  return fs;
}

// Foot pitch (rad, heel up > 0) at stance progress u in [0, stance].
double stance_pitch(const GaitStyle& style, const Footstep& fs, double u) {
  const double strike = -style.strike_deg * fs.size * kDeg;
  const double push = (15 + style.push_off_deg * fs.size) * fs.activity * kDeg;
  const double rise =
      u > style.rise_start ? (u - style.rise_start) / (style.stance - style.rise_start) : 0;
  return strike * (1 - smoothstep(0, 0.08 * style.stance / 0.6, u)) + push * rise * rise;
}

// A foot on the ground: rolling over the heel (pitch < 0) or over the ball (pitch > 0).
FootState planted_foot(const Skeleton& sk, const Footstep& fs, double pitch) {
  const Eigen::Matrix3d heading = rot_y(fs.yaw);
  const Eigen::Matrix3d orientation = heading * rot_x(pitch);
  const Eigen::Vector3d pivot = pitch >= 0 ? sk.ball_in_foot : sk.heel_in_foot;
  return {fs.origin + heading * pivot + orientation * (sk.ankle_in_foot - pivot), fs.yaw, pitch};
}

FootState foot_state(const GaitTimeline& tl, const GaitStyle& style, const Skeleton& sk, int foot,
                     double phase) {
  const double own = phase - 0.5 * foot;
  const double n = std::floor(own), u = own - n;
  if (u < style.stance) {
    const Footstep fs = footstep(tl, style, sk, foot, n);
    return planted_foot(sk, fs, stance_pitch(style, fs, u));
  }
  // Swing: C1 Hermite from the toe-off state to the next contact state, plus a lift.
  const double w = (u - style.stance) / (1 - style.stance);
  const Footstep from = footstep(tl, style, sk, foot, n), to = footstep(tl, style, sk, foot, n + 1);
  constexpr double kStep = 1e-4;  // phase step for the end slopes
  const double per_w = (1 - style.stance) / kStep;
  const double p0 = stance_pitch(style, from, style.stance),
               p0_before = stance_pitch(style, from, style.stance - kStep);
  const double p1 = stance_pitch(style, to, 0), p1_after = stance_pitch(style, to, kStep);
  const FootState s0 = planted_foot(sk, from, p0), s0_before = planted_foot(sk, from, p0_before);
  const FootState s1 = planted_foot(sk, to, p1), s1_after = planted_foot(sk, to, p1_after);
  const double activity = 0.5 * (from.activity + to.activity), size = 0.5 * (from.size + to.size);
  const double lift =
      (style.lift + 0.04 * (1 - size)) * activity;  // stepping on the spot lifts higher
  FootState s;
  s.ankle = hermite(s0.ankle, per_w * (s0.ankle - s0_before.ankle), s1.ankle,
                    per_w * (s1_after.ankle - s1.ankle), w);
  s.ankle.y() += lift * 28.935 * w * w * (1 - w) * (1 - w) * (1 - w);  // peaks (= lift) at w = 0.4
  s.yaw = lerp(from.yaw, to.yaw, minimum_jerk(w));
  s.pitch = hermite(p0, per_w * (p0 - p0_before), p1, per_w * (p1_after - p1), w);
  return s;
}

}  // namespace

// Two-bone IK: the knee angle from the hip-ankle distance (law of cosines), then the hip rotation
// Ry(twist)·Rx(α)·Rz(γ) that aims the leg.
void leg_ik(const Skeleton& sk, int side, const Eigen::Vector3d& pelvis,
            const Eigen::Matrix3d& root, double root_yaw, const FootState& foot, Pose& p) {
  const Eigen::Vector3d hip = pelvis + root * sk.rest[1 + side];
  const Eigen::Vector3d d = root.transpose() * (foot.ankle - hip);
  const double l1 = sk.thigh, l2 = sk.shank;
  const double cos_knee = std::clamp((d.dot(d) - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0, 1.0);
  const double knee = std::acos(cos_knee);
  // The ankle in the thigh frame.
  const Eigen::Vector3d e{0, -l1 - l2 * cos_knee, -l2 * std::sin(knee)};
  const double twist = foot.yaw - root_yaw;
  const Eigen::Vector3d target = rot_y(-twist) * d;
  const double gamma = std::asin(std::clamp(target.x() / -e.y(), -1.0, 1.0));
  const double alpha =
      std::atan2(target.z(), target.y()) - std::atan2(e.z(), e.y() * std::cos(gamma));
  const Eigen::Matrix3d hip_rot = rot_y(twist) * rot_x(alpha) * rot_z(gamma);
  const Eigen::Matrix3d knee_rot = rot_x(knee);
  const Eigen::Matrix3d foot_rot = rot_y(foot.yaw) * rot_x(foot.pitch);
  const Eigen::Matrix3d knee_global = root * hip_rot * knee_rot;
  using JointRotation = std::pair<int, Eigen::Matrix3d>;
  const std::array<JointRotation, 4> rotations = {
      JointRotation{1 + side, hip_rot}, JointRotation{4 + side, knee_rot},
      JointRotation{7 + side, knee_global.transpose() * foot_rot},
      JointRotation{10 + side, rot_x(-0.8 * std::max(0.0, foot.pitch))}};  // toes stay flat
  for (const auto& [joint, rotation] : rotations) {
    p.has_matrix[joint] = true;
    p.matrix[joint] = rotation;
  }
}

namespace {

Clip sample_gait(const std::vector<GaitSegment>& segments, const GaitStyle& style, double heading0,
                 int64_t frames, double fps, const Skeleton& sk) {
  const GaitTimeline tl = gait_timeline(segments, heading0, frames, fps);
  Clip clip;
  std::vector<std::array<FootState, 2>> feet(frames);
  std::vector<Eigen::Matrix3d> roots(frames);
  std::vector<double> root_yaw(frames), reach(frames), bob(frames, 0.0);
  for (int64_t f = 0; f < frames; ++f) {
    const double phase = tl.phase[f], heading = tl.heading[f], a = tl.activity[f];
    const double size = std::clamp(tl.speed[f] / style.nominal_speed, 0.0, 1.0) * a;
    const double motion =
        a * (0.3 + 0.7 * size);  // body motion still present when stepping on the spot
    // Pelvis yaw follows the forward leg; the pelvis rises and shifts over the stance foot.
    const double yaw = -style.pelvis_yaw_deg * kDeg * size * std::cos(2 * core::kPi * phase);
    const double over_left = std::cos(2 * core::kPi * (phase - style.stance / 2));
    const double roll = style.pelvis_roll_deg * kDeg * a * over_left;
    const double lean = style.lean_deg * kDeg * motion, spine = style.spine_deg * kDeg * motion;
    Pose p;
    p.joint[0] = {lean, heading + yaw, roll};
    for (int side = 0; side < 2; ++side) {
      const double swing =
          style.arm_swing_deg * motion * std::cos(2 * core::kPi * (phase - 0.5 + 0.5 * side));
      const double elbow = style.elbow_deg * a + 10 * (1 - a) + 0.3 * swing;
      set_side(p, 16, side, {-swing * kDeg, 0, kArmHang});
      set_side(p, 18, side, {0, -elbow * kDeg, 0});
    }
    for (int j : {3, 6, 9}) p.joint[j] = {spine / 3, -0.3 * yaw, -roll / 3};
    p.joint[12].x = -0.4 * (lean + spine);
    p.joint[15].x = -0.4 * (lean + spine);
    clip.poses.push_back(p);
    roots[f] = euler(p.joint[0]);
    root_yaw[f] = heading + yaw;
    clip.tran.push_back(tl.centre[f] +
                        rot_y(heading) * Eigen::Vector3d{style.sway * a * over_left, 0, 0});
    // Highest pelvis for which both ankles are within 99.8 % of the leg length.
    const double max_leg = 0.998 * (sk.thigh + sk.shank);
    reach[f] = 1e9;
    for (int k = 0; k < 2; ++k) {
      feet[f][k] = foot_state(tl, style, sk, k, phase);
      const Eigen::Vector3d offset = roots[f] * sk.rest[1 + k];
      const double dx = feet[f][k].ankle.x() - clip.tran[f].x() - offset.x();
      const double dz = feet[f][k].ankle.z() - clip.tran[f].z() - offset.z();
      const double vertical = std::sqrt(std::max(0.0, max_leg * max_leg - dx * dx - dz * dz));
      reach[f] = std::min(reach[f], feet[f][k].ankle.y() - offset.y() + vertical);
    }
    if (style.stance < 0.5) {
      // Running: the pelvis dips over the stance foot and flies ballistically in between, C1 at
      // touch-down and take-off (vertical speed ±v with v = g·T_flight/2).
      const double period = 1 / ((tl.phase[f + 1] - tl.phase[f]) * fps);
      const double t_stance = style.stance * period, t_flight = (0.5 - style.stance) * period;
      const double v = kGravity * t_flight / 2;
      const double u = phase - std::floor(phase) < 0.5 ? phase - std::floor(phase)
                                                       : phase - 0.5 - std::floor(phase - 0.5);
      if (u < style.stance) {
        bob[f] = -(v * t_stance / core::kPi) * std::sin(core::kPi * u / style.stance);
      } else {
        const double tau = (u - style.stance) * period;
        bob[f] = v * tau - kGravity * tau * tau / 2;
      }
      bob[f] *= a;
    }
  }
  // Pelvis height: walking = standing height less a knee bend, capped by the reach and smoothed
  // (the cap makes the compass-gait dip at double support); running = a constant base plus `bob`.
  std::vector<double> height(frames);
  if (style.stance < 0.5) {
    double base = sk.standing_height - style.drop;
    for (int64_t f = 0; f < frames; ++f) base = std::min(base, reach[f] - bob[f] - 0.003);
    for (int64_t f = 0; f < frames; ++f) height[f] = base + bob[f];
  } else {
    std::vector<double> raw(frames);
    for (int64_t f = 0; f < frames; ++f) {
      const double size = std::clamp(tl.speed[f] / style.nominal_speed, 0.0, 1.0) * tl.activity[f];
      raw[f] = std::min(sk.standing_height - 0.003 - style.drop * size, reach[f] - 0.004);
    }
    const int64_t half = std::max<int64_t>(1, std::llround(0.06 * fps));
    for (int64_t f = 0; f < frames; ++f) {
      double sum = 0;
      int64_t count = 0;
      for (int64_t g = std::max<int64_t>(0, f - half); g <= std::min(frames - 1, f + half);
           ++g, ++count)
        sum += raw[g];
      height[f] = std::min(sum / static_cast<double>(count), reach[f]);
    }
  }
  for (int64_t f = 0; f < frames; ++f) {
    clip.tran[f].y() = height[f];
    for (int k = 0; k < 2; ++k)
      leg_ik(sk, k, clip.tran[f], roots[f], root_yaw[f], feet[f][k], clip.poses[f]);
  }
  return clip;
}

}  // namespace

constexpr double kMargin = 3;  // s of gait planned past the clip's end

Clip walking(core::Random& rng, int64_t frames, double fps, bool turns, const Skeleton& sk) {
  const double duration = static_cast<double>(frames) / fps + kMargin;
  const double speed0 = rng.uniform(1.15, 1.35), period0 = rng.uniform(1.0, 1.1);
  std::vector<GaitSegment> segments;
  double total = 0;
  while (total < duration) {
    GaitSegment s{rng.uniform(3, 6), rng.uniform(-8, 8) * kDeg, speed0 * rng.uniform(0.85, 1.05), 1,
                  period0 * rng.uniform(0.95, 1.05)};
    if (turns) {
      s.duration = rng.uniform(2, 4);
      s.heading_rate = rng.uniform(-5, 5) * kDeg;
    }
    segments.push_back(s);
    total += s.duration;
    if (turns && total < duration) {
      GaitSegment turn{0, 0, 0.75 * speed0, 1, period0};
      if (rng.chance(0.25)) {  // about-face, nearly on the spot
        turn.heading_rate = rng.sign() * 90 * kDeg;
        turn.duration = 2;
        turn.speed = 0.2;
        turn.period = 1.0;
      } else {
        const double angle = rng.uniform(60, 150) * kDeg, rate = rng.uniform(50, 80) * kDeg;
        turn.heading_rate = rng.sign() * rate;
        turn.duration = angle / rate;
      }
      segments.push_back(turn);
      total += turn.duration;
    }
  }
  return sample_gait(segments, kWalkStyle, rng.uniform(-core::kPi, core::kPi), frames, fps, sk);
}

Clip jogging(core::Random& rng, int64_t frames, double fps, const Skeleton& sk) {
  const double duration = static_cast<double>(frames) / fps + kMargin;
  std::vector<GaitSegment> segments;
  double total = 0;
  while (total < duration) {
    segments.push_back({rng.uniform(3, 6), rng.uniform(-10, 10) * kDeg, rng.uniform(2.6, 3.1), 1,
                        rng.uniform(0.68, 0.74)});
    total += segments.back().duration;
  }
  return sample_gait(segments, kJogStyle, rng.uniform(-core::kPi, core::kPi), frames, fps, sk);
}

Clip turning_in_place(core::Random& rng, int64_t frames, double fps, const Skeleton& sk) {
  const double duration = static_cast<double>(frames) / fps + kMargin;
  std::vector<GaitSegment> segments = {{rng.uniform(1, 1.5), 0, 0, 0, 0.9}};
  double total = segments.back().duration;
  while (total < duration) {
    segments.push_back(
        {rng.uniform(1.2, 2.5), rng.sign() * rng.uniform(60, 100) * kDeg, 0, 1, 0.9});
    segments.push_back({rng.uniform(1, 2), 0, 0, 0, 0.9});
    total += segments[segments.size() - 2].duration + segments.back().duration;
  }
  return sample_gait(segments, kWalkStyle, rng.uniform(-core::kPi, core::kPi), frames, fps, sk);
}

}  // namespace mp::motion::detail
