// Procedural motion clips (motions.h). Gait clips plan footsteps along a path and solve the legs by
// analytic IK, so the feet are planted by construction; keyframed clips (jumps, squats, sitting,
// standing) interpolate poses and then solve the translation with the built-in body's FK so that
// the weight-bearing foot stays put and the lowest foot touches the floor, with ballistic flight.
#include "data/motions.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <utility>
#include <vector>

#include "body/body_model.h"
#include "body/forward_kinematics.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/rotations.h"

namespace mp::data {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;
constexpr double kGravity = 9.81;  // m/s², for the flight phases
constexpr int kNumSmplhJoints = 52;
constexpr int kNumSmplhBodyJoints = 22;  // SMPL+H joints 0-21 are SMPL's (formats.md §1.5)

// SplitMix64 (Steele, Lea & Flood 2014): fixed output on every platform, unlike std distributions.
class Random {
 public:
  explicit Random(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53;
  }
  double sign() { return uniform(0, 1) < 0.5 ? -1.0 : 1.0; }
  bool chance(double p) { return uniform(0, 1) < p; }

 private:
  uint64_t state_;
};

uint64_t clip_seed(uint64_t seed, const std::string& name) {
  uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a of the clip name, so clips differ under one seed
  for (unsigned char c : name) h = (h ^ c) * 0x100000001b3ULL;
  return h ^ (seed * 0x9e3779b97f4a7c15ULL);
}

double lerp(double a, double b, double t) { return a + (b - a) * t; }
double smoothstep(double edge0, double edge1, double x) {
  const double u = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return u * u * (3 - 2 * u);
}

double minimum_jerk(double u) { return u * u * u * (10 - 15 * u + 6 * u * u); }

// Cubic Hermite on u in [0, 1]: value p0 -> p1 with slopes m0, m1 (per unit u).
double hermite(double p0, double m0, double p1, double m1, double u) {
  const double u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1 +
         (u3 - u2) * m1;
}

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 operator*(double s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

Vec3 hermite(const Vec3& p0, const Vec3& m0, const Vec3& p1, const Vec3& m1, double u) {
  return {hermite(p0.x, m0.x, p1.x, m1.x, u), hermite(p0.y, m0.y, p1.y, m1.y, u),
          hermite(p0.z, m0.z, p1.z, m1.z, u)};
}

// Row-major 3×3 matrix, just enough for composing joint angles and the leg IK.
struct Mat3 {
  std::array<double, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};
  double operator()(int r, int c) const { return m[3 * r + c]; }
};
Mat3 operator*(const Mat3& a, const Mat3& b) {
  Mat3 out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      out.m[3 * r + c] = a(r, 0) * b(0, c) + a(r, 1) * b(1, c) + a(r, 2) * b(2, c);
  }
  return out;
}
Vec3 operator*(const Mat3& a, const Vec3& v) {
  return {a(0, 0) * v.x + a(0, 1) * v.y + a(0, 2) * v.z,
          a(1, 0) * v.x + a(1, 1) * v.y + a(1, 2) * v.z,
          a(2, 0) * v.x + a(2, 1) * v.y + a(2, 2) * v.z};
}
Mat3 transpose(const Mat3& a) {
  Mat3 out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.m[3 * r + c] = a(c, r);
  }
  return out;
}
// Elementary rotations about the coordinate axes (rad, right-handed).
Mat3 rot_x(double a) {
  return {{1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a)}};
}
Mat3 rot_y(double a) {
  return {{std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a)}};
}
Mat3 rot_z(double a) {
  return {{std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1}};
}

// ---------------------------------------------------------------------------------------------
// Poses

// Local joint angles, rad: R = Ry(y)·Rx(x)·Rz(z). For the root, y is the heading (yaw about the
// world's up axis), x the forward lean, z the sideways tilt. In the rest pose the body faces +z
// with its left at +x (method.md §1.2), so a positive x bends the trunk forward, a negative x
// flexes a hip (thigh forward), a positive x flexes a knee, and a negative z lowers the left arm
// from the T-pose.
struct Angles {
  double x = 0, y = 0, z = 0;
};

Mat3 euler(const Angles& a) { return rot_y(a.y) * rot_x(a.x) * rot_z(a.z); }

struct Pose {
  std::array<Angles, body::kNumJoints> joint{};
  // Joints whose local rotation comes from the leg IK (gait clips) instead of `joint`.
  std::array<bool, body::kNumJoints> has_matrix{};
  std::array<Mat3, body::kNumJoints> matrix{};
  // Keyframed clips, per foot (0 left, 1 right): the global pitch the ankle holds (rad, heel up
  // > 0).
  std::array<double, 2> foot_pitch{};
  std::array<bool, 2> contact{true, true};  // the foot may bear weight (both false: airborne)
};

Pose lerp_pose(const Pose& a, const Pose& b, double t) {
  Pose p = a;
  for (int j = 0; j < body::kNumJoints; ++j) {
    p.joint[j] = {lerp(a.joint[j].x, b.joint[j].x, t), lerp(a.joint[j].y, b.joint[j].y, t),
                  lerp(a.joint[j].z, b.joint[j].z, t)};
  }
  for (int k = 0; k < 2; ++k) p.foot_pitch[k] = lerp(a.foot_pitch[k], b.foot_pitch[k], t);
  return p;
}

// Sets a left joint (side 0) or its right mirror (side 1, the joint id + 1): mirroring about the
// x = 0 plane keeps x rotations and negates y and z rotations.
void set_side(Pose& p, int left_joint, int side, Angles a) {
  if (side == 1) a = {a.x, -a.y, -a.z};
  p.joint[left_joint + side] = a;
}

// Keyframed clips: the ankle angle that gives each foot its target pitch (the sagittal angles of
// root, hip and knee add up along the leg); the toes bend back by the heel lift so they stay flat.
void finalise_ankles(Pose& p) {
  for (int k = 0; k < 2; ++k) {
    const double chain = p.joint[0].x + p.joint[1 + k].x + p.joint[4 + k].x;
    p.joint[7 + k].x = p.foot_pitch[k] - chain;
    p.joint[10 + k].x = -0.8 * std::max(0.0, p.foot_pitch[k]);
  }
}

constexpr double kArmHang = -75 * kDeg;  // left shoulder z with the arm hanging 15° out

// Upright stance facing `heading`, arms hanging, knees soft.
Pose standing_pose(double heading) {
  Pose p;
  p.joint[0] = {0, heading, 0};
  for (int side = 0; side < 2; ++side) {
    set_side(p, 4, side, {3 * kDeg, 0, 0});
    set_side(p, 16, side, {0, 0, kArmHang});
    set_side(p, 18, side, {0, -10 * kDeg, 0});  // elbow flexion forward
  }
  return p;
}

// Hips and knees bent with the feet flat: `lean` root pitch, `hip` flexion, `knee` flexion, `spine`
// forward bend (deg), arms raised forward by `arms` (deg) from hanging, `elbow` flexion (deg).
Pose bent_pose(double heading, double lean, double hip, double knee, double spine, double arms,
               double elbow = 10) {
  Pose p = standing_pose(heading);
  p.joint[0].x = lean * kDeg;
  for (int side = 0; side < 2; ++side) {
    set_side(p, 1, side, {-hip * kDeg, 0, 0});
    set_side(p, 4, side, {knee * kDeg, 0, 0});
    set_side(p, 16, side, {-arms * kDeg, 0, kArmHang});
    set_side(p, 18, side, {0, -elbow * kDeg, 0});
  }
  for (int j : {3, 6, 9}) p.joint[j].x = spine * kDeg / 3;
  // Eyes stay level: the neck and head undo most of the lean.
  p.joint[12].x = -0.4 * (lean + spine) * kDeg;
  p.joint[15].x = -0.4 * (lean + spine) * kDeg;
  return p;
}

// On the balls of the feet (heel lift `pitch`, deg) with `hip`/`knee` flexion, arms at `arms`.
Pose toes_pose(double heading, double hip, double knee, double pitch, double arms) {
  Pose p = bent_pose(heading, 2, hip, knee, 0, arms, 15);
  p.foot_pitch = {pitch * kDeg, pitch * kDeg};
  return p;
}

// ---------------------------------------------------------------------------------------------
// The built-in body's legs and feet

struct Skeleton {
  std::array<Vec3, body::kNumJoints> rest;  // m, rest joints, root at the origin
  double thigh = 0, shank = 0;              // m, hip-knee and knee-ankle lengths
  double standing_height = 0;               // m, root above the soles at rest
  // Foot frame: origin on the floor under the ankle, rest-pose axes.
  Vec3 ankle_in_foot, ball_in_foot;  // the ankle (7/8) and foot (10/11) joints
  Vec3 heel_in_foot;                 // where the heel touches the floor
};

Skeleton make_skeleton(const body::BodyModel& model) {
  const auto joints = body::rest_shape(model, at::Tensor()).joints.to(at::kDouble);
  const auto j = joints.accessor<double, 2>();
  Skeleton s;
  for (int i = 0; i < body::kNumJoints; ++i) s.rest[i] = {j[i][0], j[i][1], j[i][2]};
  const double sole = model.v_template().select(1, 1).min().item<double>() -
                      model.stored_rest_joints()[0][1].item<double>();
  const Vec3 hip = s.rest[1], knee = s.rest[4], ankle = s.rest[7], ball = s.rest[10];
  // The IK below bends straight, vertical rest legs (true of the built-in body).
  MP_CHECK(std::abs(hip.x - knee.x) < 1e-4 && std::abs(hip.z - knee.z) < 1e-4 &&
               std::abs(knee.x - ankle.x) < 1e-4 && std::abs(knee.z - ankle.z) < 1e-4,
           "motions: the built-in body's legs are not vertical at rest");
  s.thigh = hip.y - knee.y;
  s.shank = knee.y - ankle.y;
  s.standing_height = -sole;
  s.ankle_in_foot = {0, ankle.y - sole, 0};
  s.ball_in_foot = {0, ball.y - sole, ball.z - ankle.z};
  s.heel_in_foot = {0, 0, -0.04};  // under the calcaneus, 4 cm behind the ankle
  return s;
}

// ---------------------------------------------------------------------------------------------
// Gait: footsteps on a planned path, the swing foot on a smooth arc, legs by analytic IK. Both
// feet are exactly where planned, so nothing skates, also in double support.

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
  std::vector<Vec3> centre;  // the pelvis path on the floor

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
  Vec3 centre_at(double t) const {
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
  Vec3 centre;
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
    centre = centre + (speed * dt) * Vec3{std::sin(mid_heading), 0, std::cos(mid_heading)};
    heading += dt * rate;
  }
  return tl;
}

struct Footstep {
  Vec3 origin;  // floor point under the ankle when the foot is flat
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
  fs.origin = tl.centre_at(t) + rot_y(fs.yaw) * Vec3{side * sk.rest[1].x, 0, 0};
  fs.origin.y = 0;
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

struct FootState {
  Vec3 ankle;  // world, m
  double yaw = 0, pitch = 0;
};

// A foot on the ground: rolling over the heel (pitch < 0) or over the ball (pitch > 0).
FootState planted_foot(const Skeleton& sk, const Footstep& fs, double pitch) {
  const Mat3 heading = rot_y(fs.yaw);
  const Mat3 orientation = heading * rot_x(pitch);
  const Vec3 pivot = pitch >= 0 ? sk.ball_in_foot : sk.heel_in_foot;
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
  s.ankle.y += lift * 28.935 * w * w * (1 - w) * (1 - w) * (1 - w);  // peaks (= lift) at w = 0.4
  s.yaw = lerp(from.yaw, to.yaw, minimum_jerk(w));
  s.pitch = hermite(p0, per_w * (p0 - p0_before), p1, per_w * (p1_after - p1), w);
  return s;
}

// Hip, knee, ankle and toe rotations that put the ankle at foot.ankle with the foot's orientation,
// for a pelvis at `pelvis` with orientation `root`. Two-bone IK: the knee angle from the hip-ankle
// distance (law of cosines), then the hip rotation Ry(twist)·Rx(α)·Rz(γ) that aims the leg.
void leg_ik(const Skeleton& sk, int side, const Vec3& pelvis, const Mat3& root, double root_yaw,
            const FootState& foot, Pose& p) {
  const Vec3 hip = pelvis + root * sk.rest[1 + side];
  const Vec3 d = transpose(root) * (foot.ankle - hip);
  const double l1 = sk.thigh, l2 = sk.shank;
  const double cos_knee = std::clamp((dot(d, d) - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0, 1.0);
  const double knee = std::acos(cos_knee);
  const Vec3 e{0, -l1 - l2 * cos_knee, -l2 * std::sin(knee)};  // ankle in the thigh frame
  const double twist = foot.yaw - root_yaw;
  const Vec3 target = rot_y(-twist) * d;
  const double gamma = std::asin(std::clamp(target.x / -e.y, -1.0, 1.0));
  const double alpha = std::atan2(target.z, target.y) - std::atan2(e.z, e.y * std::cos(gamma));
  const Mat3 hip_rot = rot_y(twist) * rot_x(alpha) * rot_z(gamma);
  const Mat3 knee_rot = rot_x(knee);
  const Mat3 foot_rot = rot_y(foot.yaw) * rot_x(foot.pitch);
  const Mat3 knee_global = root * hip_rot * knee_rot;
  const std::array<std::pair<int, Mat3>, 4> rotations = {
      std::pair{1 + side, hip_rot}, std::pair{4 + side, knee_rot},
      std::pair{7 + side, transpose(knee_global) * foot_rot},
      std::pair{10 + side, rot_x(-0.8 * std::max(0.0, foot.pitch))}};  // toes stay flat
  for (const auto& [joint, rotation] : rotations) {
    p.has_matrix[joint] = true;
    p.matrix[joint] = rotation;
  }
}

struct Clip {
  std::vector<Pose> poses;
  std::vector<Vec3> tran;  // pelvis, y up, m; empty: solved from contacts (solve_translation)
};

Clip sample_gait(const std::vector<GaitSegment>& segments, const GaitStyle& style, double heading0,
                 int64_t frames, double fps, const Skeleton& sk) {
  const GaitTimeline tl = gait_timeline(segments, heading0, frames, fps);
  Clip clip;
  std::vector<std::array<FootState, 2>> feet(frames);
  std::vector<Mat3> roots(frames);
  std::vector<double> root_yaw(frames), reach(frames), bob(frames, 0.0);
  for (int64_t f = 0; f < frames; ++f) {
    const double phase = tl.phase[f], heading = tl.heading[f], a = tl.activity[f];
    const double size = std::clamp(tl.speed[f] / style.nominal_speed, 0.0, 1.0) * a;
    const double motion =
        a * (0.3 + 0.7 * size);  // body motion still present when stepping on the spot
    // Pelvis yaw follows the forward leg; the pelvis rises and shifts over the stance foot.
    const double yaw = -style.pelvis_yaw_deg * kDeg * size * std::cos(2 * kPi * phase);
    const double over_left = std::cos(2 * kPi * (phase - style.stance / 2));
    const double roll = style.pelvis_roll_deg * kDeg * a * over_left;
    const double lean = style.lean_deg * kDeg * motion, spine = style.spine_deg * kDeg * motion;
    Pose p;
    p.joint[0] = {lean, heading + yaw, roll};
    for (int side = 0; side < 2; ++side) {
      const double swing =
          style.arm_swing_deg * motion * std::cos(2 * kPi * (phase - 0.5 + 0.5 * side));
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
    clip.tran.push_back(tl.centre[f] + rot_y(heading) * Vec3{style.sway * a * over_left, 0, 0});
    // Highest pelvis for which both ankles are within 99.8 % of the leg length.
    const double max_leg = 0.998 * (sk.thigh + sk.shank);
    reach[f] = 1e9;
    for (int k = 0; k < 2; ++k) {
      feet[f][k] = foot_state(tl, style, sk, k, phase);
      const Vec3 offset = roots[f] * sk.rest[1 + k];
      const double dx = feet[f][k].ankle.x - clip.tran[f].x - offset.x;
      const double dz = feet[f][k].ankle.z - clip.tran[f].z - offset.z;
      const double vertical = std::sqrt(std::max(0.0, max_leg * max_leg - dx * dx - dz * dz));
      reach[f] = std::min(reach[f], feet[f][k].ankle.y - offset.y + vertical);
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
        bob[f] = -(v * t_stance / kPi) * std::sin(kPi * u / style.stance);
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
    clip.tran[f].y = height[f];
    for (int k = 0; k < 2; ++k)
      leg_ik(sk, k, clip.tran[f], roots[f], root_yaw[f], feet[f][k], clip.poses[f]);
  }
  return clip;
}

// ---------------------------------------------------------------------------------------------
// Keyframed clips

enum class Ease { kInOut, kIn, kOut };

struct PoseKey {
  double time;  // s
  Pose pose;    // pose.contact holds from this key until the next one
  Ease ease = Ease::kInOut;
};

double ease(Ease e, double u) {
  switch (e) {
    case Ease::kIn:
      return u * u;  // accelerating: the push-off ends fast, as the take-off velocity needs
    case Ease::kOut:
      return 1 - (1 - u) * (1 - u);  // decelerating: landing absorbs the fall
    case Ease::kInOut:
      break;
  }
  return u * u * (3 - 2 * u);
}

using Overlay = std::function<void(double t, Pose& pose)>;

std::vector<Pose> sample_keys(const std::vector<PoseKey>& keys, int64_t frames, double fps,
                              const Overlay& overlay = {}) {
  MP_CHECK(!keys.empty(), "no keys");
  std::vector<Pose> poses;
  poses.reserve(frames);
  size_t i = 0;
  for (int64_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / fps;
    while (i + 1 < keys.size() && t >= keys[i + 1].time) ++i;
    Pose p = keys[i].pose;
    if (i + 1 < keys.size() && t > keys[i].time) {
      const double u = (t - keys[i].time) / (keys[i + 1].time - keys[i].time);
      p = lerp_pose(keys[i].pose, keys[i + 1].pose, ease(keys[i].ease, std::clamp(u, 0.0, 1.0)));
      p.contact = keys[i].pose.contact;
    }
    if (overlay) overlay(t, p);
    poses.push_back(p);
  }
  return poses;
}

class KeyTrack {
 public:
  // Holds `pose` from the current time on (contact as in `pose`).
  void start(const Pose& pose) { keys_.push_back({0, pose}); }
  // Moves to `pose`, reached `duration` s after the previous key.
  void to(const Pose& pose, double duration, Ease e = Ease::kInOut) {
    keys_.back().ease = e;
    keys_.push_back({keys_.back().time + duration, pose});
  }
  // Stays in the previous pose for `duration` s.
  void hold(double duration) { to(keys_.back().pose, duration); }
  double time() const { return keys_.back().time; }
  const std::vector<PoseKey>& keys() const { return keys_; }

 private:
  std::vector<PoseKey> keys_;
};

Pose airborne(Pose p) {
  p.contact = {false, false};
  return p;
}

// ---------------------------------------------------------------------------------------------
// The clips

constexpr double kMargin = 3;  // s of gait planned past the clip's end

Clip walking(Random& rng, int64_t frames, double fps, bool turns, const Skeleton& sk) {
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
  return sample_gait(segments, kWalkStyle, rng.uniform(-kPi, kPi), frames, fps, sk);
}

Clip jogging(Random& rng, int64_t frames, double fps, const Skeleton& sk) {
  const double duration = static_cast<double>(frames) / fps + kMargin;
  std::vector<GaitSegment> segments;
  double total = 0;
  while (total < duration) {
    segments.push_back({rng.uniform(3, 6), rng.uniform(-10, 10) * kDeg, rng.uniform(2.6, 3.1), 1,
                        rng.uniform(0.68, 0.74)});
    total += segments.back().duration;
  }
  return sample_gait(segments, kJogStyle, rng.uniform(-kPi, kPi), frames, fps, sk);
}

Clip turning_in_place(Random& rng, int64_t frames, double fps, const Skeleton& sk) {
  const double duration = static_cast<double>(frames) / fps + kMargin;
  std::vector<GaitSegment> segments = {{rng.uniform(1, 1.5), 0, 0, 0, 0.9}};
  double total = segments.back().duration;
  while (total < duration) {
    segments.push_back(
        {rng.uniform(1.2, 2.5), rng.sign() * rng.uniform(60, 100) * kDeg, 0, 1, 0.9});
    segments.push_back({rng.uniform(1, 2), 0, 0, 0, 0.9});
    total += segments[segments.size() - 2].duration + segments.back().duration;
  }
  return sample_gait(segments, kWalkStyle, rng.uniform(-kPi, kPi), frames, fps, sk);
}

std::vector<Pose> jumping(Random& rng, int64_t frames, double fps) {
  const double duration = static_cast<double>(frames) / fps;
  double heading = rng.uniform(-kPi, kPi);
  KeyTrack track;
  track.start(standing_pose(heading));
  while (track.time() < duration) {
    const double depth = rng.uniform(0.65, 1.0);
    const double flight = rng.uniform(0.36, 0.44);
    const double turn = rng.chance(0.35) ? rng.sign() * kPi / 2 : 0;
    track.hold(rng.uniform(0.5, 1.1));
    // Counter-movement: hips back, arms back; then the push-off accelerates into the take-off.
    // Legs inclined forward at take-off keep the pelvis behind the balls of the feet, as in the
    // crouch: a jump on the spot. Some jumps lean into a forward hop instead.
    const double take_off_hip = rng.chance(0.3) ? -6 : 5;
    track.to(bent_pose(heading, 25 * depth, 75 * depth, 90 * depth, 10 * depth, -35 * depth, 25),
             rng.uniform(0.4, 0.55));
    track.to(airborne(toes_pose(heading, take_off_hip, 3, 35, 110)), 0.22 + 0.1 * depth, Ease::kIn);
    track.to(airborne(toes_pose(heading + turn / 2, 15, 25, 25, 140)), flight / 2);
    track.to(toes_pose(heading + turn, 10, 8, 18, 100), flight / 2);
    heading += turn;
    track.to(bent_pose(heading, 15 * depth, 45 * depth, 55 * depth, 5, 60, 20), 0.22, Ease::kOut);
    track.to(standing_pose(heading), 0.55);
  }
  track.hold(1);
  return sample_keys(track.keys(), frames, fps);
}

std::vector<Pose> jumping_jacks(Random& rng, int64_t frames, double fps) {
  const double duration = static_cast<double>(frames) / fps;
  const double heading = rng.uniform(-kPi, kPi);
  // Feet together or apart (hip abduction, feet kept flat), arms down or overhead, on the toes.
  auto jack = [&](bool open, double knee, double pitch, double arms_deg, bool contact) {
    Pose p = toes_pose(heading, knee / 2, knee, pitch, 0);
    const double spread = open ? 14 * kDeg : 0;
    for (int side = 0; side < 2; ++side) {
      set_side(p, 1, side, {-knee / 2 * kDeg, 0, spread});
      set_side(p, 7, side, {0, 0, -spread});
      set_side(p, 16, side, {0, 0, arms_deg * kDeg});
      set_side(p, 18, side, {0, -10 * kDeg, 0});
    }
    if (!contact) p.contact = {false, false};
    return p;
  };
  KeyTrack track;
  track.start(standing_pose(heading));
  track.hold(rng.uniform(0.8, 1.2));
  track.to(jack(false, 20, 15, -75, true), 0.3);
  while (track.time() < duration) {
    const double period = rng.uniform(0.9, 1.05), flight = 0.2 * period;
    const double contact = (period - 2 * flight) / 2;
    // The arms start rising in the push-off and finish after landing, not all in the air. The
    // feet stay on their balls at one pitch, so the hops go straight up.
    track.to(airborne(jack(false, 5, 15, -30, false)), contact * 0.5, Ease::kIn);
    track.to(jack(true, 8, 15, 45, true), flight);
    track.to(jack(true, 22, 15, 75, true), contact * 0.5, Ease::kOut);
    track.to(airborne(jack(true, 5, 15, 30, false)), contact * 0.5, Ease::kIn);
    track.to(jack(false, 8, 15, -45, true), flight);
    track.to(jack(false, 22, 15, -75, true), contact * 0.5, Ease::kOut);
  }
  track.to(standing_pose(heading), 0.5);
  track.hold(1);
  return sample_keys(track.keys(), frames, fps);
}

// Quiet standing: slow sway about the ankles, breathing, looking around (no translation of its
// own).
Overlay standing_sway(Random& rng) {
  const double f1 = rng.uniform(0.15, 0.22), f2 = rng.uniform(0.35, 0.45),
               f3 = rng.uniform(0.1, 0.16);
  const double look = rng.uniform(0.08, 0.14), ph1 = rng.uniform(0, 2 * kPi),
               ph2 = rng.uniform(0, 2 * kPi);
  return [=](double t, Pose& p) {
    p.joint[0].x +=
        (1.2 * std::sin(2 * kPi * f1 * t + ph1) + 0.5 * std::sin(2 * kPi * f2 * t)) * kDeg;
    const double roll = 0.8 * kDeg * std::sin(2 * kPi * f3 * t + ph2);
    p.joint[0].z += roll;
    p.joint[1].z -= roll;
    p.joint[2].z -= roll;
    p.joint[9].x += 1.0 * kDeg * std::sin(2 * kPi * 0.25 * t);  // breathing
    p.joint[12].y += 10 * kDeg * std::sin(2 * kPi * look * t);
    p.joint[15].y += 15 * kDeg * std::sin(2 * kPi * look * t + 0.3);
    for (int side = 0; side < 2; ++side)
      p.joint[16 + side].x += 3 * kDeg * std::sin(2 * kPi * f2 * t + side);
  };
}

std::vector<Pose> standing_still(Random& rng, int64_t frames, double fps) {
  KeyTrack track;
  track.start(standing_pose(rng.uniform(-kPi, kPi)));
  track.hold(static_cast<double>(frames) / fps + 1);
  return sample_keys(track.keys(), frames, fps, standing_sway(rng));
}

std::vector<Pose> arm_waving(Random& rng, int64_t frames, double fps) {
  const double duration = static_cast<double>(frames) / fps;
  struct Wave {
    double start, end;
    int style;  // 0 left overhead, 1 right overhead, 2 both overhead, 3 both swinging forward
    double frequency;  // Hz
  };
  std::vector<Wave> waves;
  double t = rng.uniform(0.8, 1.5);
  while (t < duration) {
    const double length = rng.uniform(3, 5);
    waves.push_back({t, t + length, static_cast<int>(rng.uniform(0, 4)), rng.uniform(1.0, 1.8)});
    t += length + rng.uniform(0.8, 1.5);
  }
  const Overlay sway = standing_sway(rng);
  const Overlay arms = [waves, sway](double time, Pose& p) {
    sway(time, p);
    for (const auto& w : waves) {
      const double amount =
          smoothstep(w.start, w.start + 0.7, time) * (1 - smoothstep(w.end - 0.7, w.end, time));
      if (amount <= 0) continue;
      const double s = std::sin(2 * kPi * w.frequency * (time - w.start));
      for (int side = 0; side < 2; ++side) {
        if ((w.style == 0 && side == 1) || (w.style == 1 && side == 0)) continue;
        Angles shoulder, elbow;
        if (w.style == 3) {  // forward swings from hanging, in anti-phase
          shoulder = {-(50 + 40 * (side == 0 ? s : -s)) * kDeg, 0, kArmHang};
          elbow = {0, -20 * kDeg, 0};
        } else {  // overhead, swaying side to side
          shoulder = {0, 0, (105 + 20 * s) * kDeg};
          elbow = {0, -(20 + 12 * s) * kDeg, 0};
        }
        if (side == 1) {
          shoulder = {shoulder.x, -shoulder.y, -shoulder.z};
          elbow = {elbow.x, -elbow.y, -elbow.z};
        }
        Angles& js = p.joint[16 + side];
        Angles& je = p.joint[18 + side];
        js = {lerp(js.x, shoulder.x, amount), lerp(js.y, shoulder.y, amount),
              lerp(js.z, shoulder.z, amount)};
        je = {lerp(je.x, elbow.x, amount), lerp(je.y, elbow.y, amount),
              lerp(je.z, elbow.z, amount)};
      }
    }
  };
  KeyTrack track;
  track.start(standing_pose(rng.uniform(-kPi, kPi)));
  track.hold(duration + 1);
  return sample_keys(track.keys(), frames, fps, arms);
}

std::vector<Pose> squats(Random& rng, int64_t frames, double fps) {
  const double duration = static_cast<double>(frames) / fps;
  const double heading = rng.uniform(-kPi, kPi);
  KeyTrack track;
  track.start(standing_pose(heading));
  while (track.time() < duration) {
    const double depth = rng.uniform(0.7, 1.0);
    track.hold(rng.uniform(0.6, 1.2));
    track.to(bent_pose(heading, 30 * depth, 110 * depth, 120 * depth, 10 * depth, 85 * depth),
             rng.uniform(1.0, 1.4));
    track.hold(rng.uniform(0.2, 0.4));
    track.to(standing_pose(heading), rng.uniform(1.0, 1.3));
  }
  track.hold(1);
  return sample_keys(track.keys(), frames, fps);
}

std::vector<Pose> sitting_down(Random& rng, int64_t frames, double fps) {
  const double duration = static_cast<double>(frames) / fps;
  const double heading = rng.uniform(-kPi, kPi);
  KeyTrack track;
  track.start(standing_pose(heading));
  while (track.time() < duration) {
    track.hold(rng.uniform(1.5, 2.5));
    track.to(bent_pose(heading, 30, 50, 25, 8, 20), 0.8);              // lean forward
    track.to(bent_pose(heading, 20, 88, 92, 4, 25), 1.0, Ease::kOut);  // lower onto the seat
    track.to(bent_pose(heading, 5, 90, 90, 0, 35, 60), 0.6);           // sit back, hands on the lap
    track.hold(rng.uniform(3, 5));
    track.to(bent_pose(heading, 32, 100, 92, 10, 30), 0.7);  // lean forward to stand up
    track.to(bent_pose(heading, 15, 35, 22, 4, 10), 1.0, Ease::kIn);
    track.to(standing_pose(heading), 0.7, Ease::kOut);
  }
  track.hold(1);
  Overlay look = standing_sway(rng);
  return sample_keys(track.keys(), frames, fps, look);
}

// ---------------------------------------------------------------------------------------------
// Rotations, kinematics and translation

// A maps AMASS (z up) to our frame (y up), method.md §2.4.
at::Tensor z_up_to_y_up() {
  return at::tensor(std::vector<double>{1, 0, 0, 0, 0, 1, 0, -1, 0}, at::kDouble).reshape({3, 3});
}

// [T,24,3,3] float64 local rotations, y up.
at::Tensor local_rotations(const std::vector<Pose>& poses) {
  const int64_t frames = static_cast<int64_t>(poses.size());
  auto rot = at::empty({frames, body::kNumJoints, 3, 3}, at::kDouble);
  double* out = rot.data_ptr<double>();
  for (const Pose& p : poses) {
    for (int j = 0; j < body::kNumJoints; ++j) {
      const Mat3 m = p.has_matrix[j] ? p.matrix[j] : euler(p.joint[j]);
      out = std::copy(m.m.begin(), m.m.end(), out);
    }
  }
  return rot;
}

// Pelvis positions (y up, m) for root-relative kinematics: on the ground the lowest contact point
// sits on y = 0 and the weight-bearing foot joint keeps its horizontal position; in the air the
// pelvis flies ballistically between the take-off and landing heights, at the take-off's horizontal
// velocity.
struct Translation {
  std::vector<Vec3> tran;   // pelvis, y up, m
  std::vector<int> pinned;  // per frame: the foot held in place (0 left, 1 right), -1 airborne
};

Translation solve_translation(const body::KinematicsResult& fk, const std::vector<Pose>& poses,
                              const Skeleton& sk, double fps) {
  // Contact points in bone frames: under the foot joint (toe bone), under the heel (foot bone).
  const std::array<double, 3> ball_offset{0, -sk.ball_in_foot.y, 0};
  const Vec3 heel = sk.heel_in_foot - sk.ankle_in_foot;
  const std::array<double, 3> heel_offset{heel.x, heel.y, heel.z};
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
  std::vector<Vec3>& tran = out.tran;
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
        tran[f] = {tran[f - 1].x + flight_velocity[0] * dt, 0,
                   tran[f - 1].z + flight_velocity[1] * dt};
        landing = false;
      } else {
        const int j = 10 + pinned;
        tran[f] = {tran[f - 1].x - (joints[f][j][0] - joints[f - 1][j][0]), 0,
                   tran[f - 1].z - (joints[f][j][2] - joints[f - 1][j][2])};
      }
      tran[f].y = -lowest[f];
      out.pinned[f] = pinned;
      continue;
    }
    // Airborne from f to land - 1.
    const int64_t takeoff = f - 1;
    int64_t land = f;
    while (land < frames && !grounded(land)) ++land;
    flight_velocity = {0, 0};
    if (takeoff >= 1) {
      flight_velocity = {(tran[takeoff].x - tran[takeoff - 1].x) * fps,
                         (tran[takeoff].z - tran[takeoff - 1].z) * fps};
    }
    const double y0 = tran[takeoff].y;
    const double y1 = land < frames ? -lowest[land] : y0;
    const double span = static_cast<double>(land - takeoff) * dt;
    const double vy = (y1 - y0) / span + kGravity * span / 2;
    for (int64_t g = f; g < land; ++g) {
      const double tau = static_cast<double>(g - takeoff) * dt;
      tran[g] = {tran[takeoff].x + flight_velocity[0] * tau,
                 y0 + vy * tau - kGravity * tau * tau / 2,
                 tran[takeoff].z + flight_velocity[1] * tau};
      tran[g].y = std::max(tran[g].y, -lowest[g]);  // never through the floor
    }
    landing = true;
    f = land - 1;
  }
  return out;
}

// With both feet down, solve_translation holds one; the other is held by re-solving its leg with
// the IK, so that knee bends with the feet apart (jumping jacks) do not slide it.
void hold_second_foot(const body::KinematicsResult& fk, const Translation& translation,
                      const Skeleton& sk, std::vector<Pose>& poses) {
  const auto joints = fk.joints.accessor<double, 3>();
  const auto rot = fk.global_rot.accessor<double, 4>();
  const int64_t frames = static_cast<int64_t>(poses.size());
  Vec3 held;
  for (int64_t f = 0; f < frames; ++f) {
    const int pinned = translation.pinned[f];
    if (pinned < 0 || !poses[f].contact[0] || !poses[f].contact[1]) continue;
    const int other = 1 - pinned;
    const Vec3 tran = translation.tran[f];
    const Vec3 foot =
        Vec3{joints[f][10 + other][0], joints[f][10 + other][1], joints[f][10 + other][2]} + tran;
    const bool start = f == 0 || translation.pinned[f - 1] != pinned || !poses[f - 1].contact[0] ||
                       !poses[f - 1].contact[1];
    if (start) held = foot;
    FootState target;
    const int ankle = 7 + other;
    target.ankle = Vec3{joints[f][ankle][0] + held.x - foot.x, joints[f][ankle][1],
                        joints[f][ankle][2] + held.z - foot.z} +
                   tran;
    // Yaw and pitch of the foot's forward axis (its roll is dropped: the foot lies flat).
    target.yaw = std::atan2(rot[f][ankle][0][2], rot[f][ankle][2][2]);
    target.pitch = -std::asin(std::clamp(rot[f][ankle][1][2], -1.0, 1.0));
    leg_ik(sk, other, tran, euler(poses[f].joint[0]), poses[f].joint[0].y, target, poses[f]);
  }
}

struct BuiltinKinematics {
  std::shared_ptr<const body::BodyModel> model;
  at::Tensor rest_joints;  // [24,3] float64, root at the origin
  Skeleton skeleton;
};

const BuiltinKinematics& builtin_kinematics() {
  static const BuiltinKinematics k = [] {
    BuiltinKinematics b;
    b.model = body::BodyModel::builtin();
    b.rest_joints = body::rest_shape(*b.model, at::Tensor()).joints.to(at::kDouble);
    b.skeleton = make_skeleton(*b.model);
    return b;
  }();
  return k;
}

std::string rate_suffix(double fps) {
  std::ostringstream s;
  s << fps;
  std::string text = s.str();
  std::replace(text.begin(), text.end(), '.', 'p');
  return "_" + text + "hz";
}

}  // namespace

std::vector<MotionClipSpec> default_motion_library() {
  return {
      {"walking", MotionKind::kWalking, 30, 60, "S1"},
      {"walking_turns", MotionKind::kWalkingTurns, 30, 120, "S1"},
      {"jogging", MotionKind::kJogging, 20, 60, "S1"},
      {"turning_in_place", MotionKind::kTurningInPlace, 20, 120, "S1"},
      {"jumping", MotionKind::kJumping, 20, 120, "S2"},
      {"jumping_jacks", MotionKind::kJumpingJacks, 15, 60, "S2"},
      {"arm_waving", MotionKind::kArmWaving, 25, 60, "S2"},
      {"squats", MotionKind::kSquats, 20, 120, "S2"},
      {"sitting_down", MotionKind::kSittingDown, 30, 60, "S3"},
      {"standing_still", MotionKind::kStandingStill, 30, 100, "S3"},
  };
}

AmassMotion generate_motion(const MotionClipSpec& spec, uint64_t seed) {
  if (!(spec.duration_s > 0) || !std::isfinite(spec.duration_s)) {
    throw Error::bad_input("motion clip '" + spec.name +
                           "': duration_s = " + std::to_string(spec.duration_s) + ": must be > 0");
  }
  if (!(spec.fps > 0) || !std::isfinite(spec.fps)) {
    throw Error::bad_input("motion clip '" + spec.name + "': fps = " + std::to_string(spec.fps) +
                           ": must be > 0");
  }
  const int64_t frames = std::max<int64_t>(2, std::llround(spec.duration_s * spec.fps));
  Random rng(clip_seed(seed, spec.name));
  const auto& kinematics = builtin_kinematics();
  const Skeleton& sk = kinematics.skeleton;
  Clip clip;
  switch (spec.kind) {
    case MotionKind::kWalking:
      clip = walking(rng, frames, spec.fps, false, sk);
      break;
    case MotionKind::kWalkingTurns:
      clip = walking(rng, frames, spec.fps, true, sk);
      break;
    case MotionKind::kJogging:
      clip = jogging(rng, frames, spec.fps, sk);
      break;
    case MotionKind::kTurningInPlace:
      clip = turning_in_place(rng, frames, spec.fps, sk);
      break;
    case MotionKind::kJumping:
      clip.poses = jumping(rng, frames, spec.fps);
      break;
    case MotionKind::kJumpingJacks:
      clip.poses = jumping_jacks(rng, frames, spec.fps);
      break;
    case MotionKind::kArmWaving:
      clip.poses = arm_waving(rng, frames, spec.fps);
      break;
    case MotionKind::kSquats:
      clip.poses = squats(rng, frames, spec.fps);
      break;
    case MotionKind::kSittingDown:
      clip.poses = sitting_down(rng, frames, spec.fps);
      break;
    case MotionKind::kStandingStill:
      clip.poses = standing_still(rng, frames, spec.fps);
      break;
  }
  MP_CHECK(static_cast<int64_t>(clip.poses.size()) == frames, "generated frame count");
  const bool keyframed = clip.tran.empty();
  if (keyframed) {
    for (auto& p : clip.poses) finalise_ankles(p);
  }
  at::Tensor local_rot = local_rotations(clip.poses);  // [T,24,3,3], y up
  if (keyframed) {
    // The feet are placed by the contacts, through the built-in body's FK.
    const auto fk = body::forward_kinematics(local_rot, kinematics.rest_joints);
    const Translation translation = solve_translation(fk, clip.poses, sk, spec.fps);
    hold_second_foot(fk, translation, sk, clip.poses);
    clip.tran = translation.tran;
    local_rot = local_rotations(clip.poses);
  }
  MP_CHECK(static_cast<int64_t>(clip.tran.size()) == frames, "generated translation count");

  const auto align = z_up_to_y_up();
  auto rot_amass = local_rot.clone();
  rot_amass.select(1, 0).copy_(
      at::matmul(align.t(), local_rot.select(1, 0)));             // R_amass = Aᵀ·R_yup
  const auto axis_angle = core::matrix_to_axis_angle(rot_amass);  // [T,24,3]
  auto poses_smplh = at::zeros({frames, kNumSmplhJoints, 3}, at::kDouble);
  poses_smplh.narrow(1, 0, kNumSmplhBodyJoints).copy_(axis_angle.narrow(1, 0, kNumSmplhBodyJoints));

  auto tran_yup = at::empty({frames, 3}, at::kDouble);
  auto t = tran_yup.accessor<double, 2>();
  for (int64_t f = 0; f < frames; ++f) {
    t[f][0] = clip.tran[f].x;
    t[f][1] = clip.tran[f].y;
    t[f][2] = clip.tran[f].z;
  }
  AmassMotion motion;
  motion.poses = poses_smplh.reshape({frames, 3 * kNumSmplhJoints}).contiguous();
  motion.trans = at::matmul(tran_yup, align).contiguous();  // rows: (Aᵀ·tran)ᵀ = tranᵀ·A
  motion.betas = at::zeros({16}, at::kDouble);
  motion.mocap_framerate = spec.fps;
  motion.gender = "neutral";
  return motion;
}

void MotionsOptions::validate() const {
  auto fail = [](const std::string& field, const std::string& value, const std::string& rule) {
    throw Error::bad_input("motions." + field + " = " + value + ": " + rule);
  };
  if (!(duration_scale > 0 && duration_scale <= 100)) {
    fail("duration_scale", std::to_string(duration_scale), "must be in (0, 100]");
  }
  for (double rate : fps) {
    if (!(rate > 0 && rate <= 1000))
      fail("fps", std::to_string(rate), "each rate must be in (0, 1000] Hz");
  }
  const auto library = default_motion_library();
  for (const auto& name : clips) {
    const bool known = std::any_of(library.begin(), library.end(),
                                   [&](const MotionClipSpec& s) { return s.name == name; });
    if (!known) {
      std::string names;
      for (const auto& s : library) names += (names.empty() ? "" : ", ") + s.name;
      fail("clips", "'" + name + "'", "unknown clip; expected one of [" + names + "]");
    }
  }
  if (sub_dataset.empty() || sub_dataset.find('/') != std::string::npos || sub_dataset == "." ||
      sub_dataset == "..") {
    fail("sub_dataset", "'" + sub_dataset + "'", "must be one folder name");
  }
}

MotionsSummary write_motion_library(const std::string& out_dir, const MotionsOptions& options,
                                    core::Progress* progress) {
  options.validate();
  std::vector<MotionClipSpec> specs;
  for (auto spec : default_motion_library()) {
    if (!options.clips.empty() &&
        std::find(options.clips.begin(), options.clips.end(), spec.name) == options.clips.end()) {
      continue;
    }
    spec.duration_s *= options.duration_scale;
    if (options.fps.empty()) {
      specs.push_back(spec);
      continue;
    }
    for (double rate : options.fps) {
      MotionClipSpec s = spec;
      s.fps = rate;
      s.name += rate_suffix(rate);
      specs.push_back(s);
    }
  }
  MotionsSummary summary;
  summary.root = (std::filesystem::path(out_dir) / options.sub_dataset).string();
  for (const auto& spec : specs) {
    const auto folder = std::filesystem::path(summary.root) / spec.subject;
    std::error_code error;
    std::filesystem::create_directories(folder, error);
    if (error)
      throw Error::bad_input(folder.string() + ": cannot create folder: " + error.message());
    const std::string path = (folder / (spec.name + "_poses.npz")).string();
    const AmassMotion motion = generate_motion(spec, options.seed);
    write_amass_npz(path, motion);
    summary.files.push_back(path);
    ++summary.clips;
    summary.frames += motion.poses.size(0);
    summary.duration_s += static_cast<double>(motion.poses.size(0)) / spec.fps;
    if (progress != nullptr) progress->advance();
  }
  return summary;
}

}  // namespace mp::data
