// Keyframed clips (keyframed_clips.h): pose keys with easing, overlays of small periodic
// motions, and the clips built from them.
#include "motion/detail/keyframed_clips.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "core/constants.h"
#include "core/error.h"
#include "motion/detail/motion_math.h"

namespace mp::motion::detail {
namespace {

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

// Quiet standing: slow sway about the ankles, breathing, looking around (no translation of its
// own).
Overlay standing_sway(core::Random& rng) {
  const double f1 = rng.uniform(0.15, 0.22), f2 = rng.uniform(0.35, 0.45),
               f3 = rng.uniform(0.1, 0.16);
  const double look = rng.uniform(0.08, 0.14), ph1 = rng.uniform(0, 2 * core::kPi),
               ph2 = rng.uniform(0, 2 * core::kPi);
  return [=](double t, Pose& p) {
    p.joint[0].x +=
        (1.2 * std::sin(2 * core::kPi * f1 * t + ph1) + 0.5 * std::sin(2 * core::kPi * f2 * t)) *
        kDeg;
    const double roll = 0.8 * kDeg * std::sin(2 * core::kPi * f3 * t + ph2);
    p.joint[0].z += roll;
    p.joint[1].z -= roll;
    p.joint[2].z -= roll;
    p.joint[9].x += 1.0 * kDeg * std::sin(2 * core::kPi * 0.25 * t);  // breathing
    p.joint[12].y += 10 * kDeg * std::sin(2 * core::kPi * look * t);
    p.joint[15].y += 15 * kDeg * std::sin(2 * core::kPi * look * t + 0.3);
    for (int side = 0; side < 2; ++side)
      p.joint[16 + side].x += 3 * kDeg * std::sin(2 * core::kPi * f2 * t + side);
  };
}

}  // namespace

std::vector<Pose> jumping(core::Random& rng, int64_t frames, double fps) {
  const double duration = static_cast<double>(frames) / fps;
  double heading = rng.uniform(-core::kPi, core::kPi);
  KeyTrack track;
  track.start(standing_pose(heading));
  while (track.time() < duration) {
    const double depth = rng.uniform(0.65, 1.0);
    const double flight = rng.uniform(0.36, 0.44);
    const double turn = rng.chance(0.35) ? rng.sign() * core::kPi / 2 : 0;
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

std::vector<Pose> jumping_jacks(core::Random& rng, int64_t frames, double fps) {
  const double duration = static_cast<double>(frames) / fps;
  const double heading = rng.uniform(-core::kPi, core::kPi);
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

std::vector<Pose> standing_still(core::Random& rng, int64_t frames, double fps) {
  KeyTrack track;
  track.start(standing_pose(rng.uniform(-core::kPi, core::kPi)));
  track.hold(static_cast<double>(frames) / fps + 1);
  return sample_keys(track.keys(), frames, fps, standing_sway(rng));
}

std::vector<Pose> arm_waving(core::Random& rng, int64_t frames, double fps) {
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
      const double s = std::sin(2 * core::kPi * w.frequency * (time - w.start));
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
  track.start(standing_pose(rng.uniform(-core::kPi, core::kPi)));
  track.hold(duration + 1);
  return sample_keys(track.keys(), frames, fps, arms);
}

std::vector<Pose> squats(core::Random& rng, int64_t frames, double fps) {
  const double duration = static_cast<double>(frames) / fps;
  const double heading = rng.uniform(-core::kPi, core::kPi);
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

std::vector<Pose> sitting_down(core::Random& rng, int64_t frames, double fps) {
  const double duration = static_cast<double>(frames) / fps;
  const double heading = rng.uniform(-core::kPi, core::kPi);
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

}  // namespace mp::motion::detail
