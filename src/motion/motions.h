// Generated motions (the `motions` command): procedural clips (walking, jogging, turning, jumping,
// jumping jacks, arm waving, squats, sitting down, standing still) written as AMASS SMPL+H files
// (docs/formats.md §1), so the whole pipeline runs without a download. Feet are kept planted with
// the built-in body's kinematics. Reading the files back: data/amass.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "data/amass.h"

namespace mp::core {
class Progress;
}  // namespace mp::core

namespace mp::motion {

enum class MotionKind {
  kWalking,         // straight walking with gentle curves and speed changes
  kWalkingTurns,    // walking with 60-150° turns and about-faces
  kJogging,         // running with flight phases
  kTurningInPlace,  // stepping on the spot while turning, with pauses
  kJumping,         // counter-movement jumps, some with a quarter turn in the air
  kJumpingJacks,
  kArmWaving,  // standing, one or both arms waving overhead or swinging forward
  kSquats,
  kSittingDown,  // sitting down on (and standing up from) an unmodelled chair
  kStandingStill,
};

struct MotionClipSpec {
  std::string name;  // file stem: <name>_poses.npz
  MotionKind kind = MotionKind::kStandingStill;
  double duration_s = 10;      // s, > 0
  double fps = 60;             // Hz, the file's mocap_framerate, > 0
  std::string subject = "S1";  // folder below the sub-dataset
};

// The default library: 10 clips, 240 s in all, at 60, 120 and 100 Hz (100 Hz exercises the
// resampling path of docs/method.md §2.2 / D12).
std::vector<MotionClipSpec> default_motion_library();

// One clip, deterministic in (spec, seed). T = max(2, round(duration_s·fps)) frames.
//   poses [T,156] float64: SMPL+H axis-angle (rad); joint 0 holds the z-up root orientation
//     (R_amass = Aᵀ·R_yup, A of docs/method.md §2.4); hand joints 22-51 are zero.
//   trans [T,3] float64, m, z up: the pelvis position (the processed-data convention of
//   docs/method.md
//     §1.8), with the floor at z = 0 for the built-in body at zero shape.
//   betas [16] zeros, mocap_framerate = spec.fps, gender "neutral".
// kBadInput for a non-positive duration or rate.
data::AmassMotion generate_motion(const MotionClipSpec& spec, uint64_t seed);

struct MotionsOptions {
  uint64_t seed = 0;          // --seed; clips differ in timing, amplitudes and turns
  double duration_scale = 1;  // multiplies every clip's duration; (0, 100]
  // Hz, each in (0, 1000]. Empty: every clip at its own rate. Otherwise every clip once per rate,
  // named <name>_<rate>hz.
  std::vector<double> fps;
  std::vector<std::string> clips;         // names from default_motion_library(); empty = all
  std::string sub_dataset = "Generated";  // folder name below out_dir; no '/'
  // kBadInput "motions.<field> = <value>: <rule>".
  void validate() const;
};

struct MotionsSummary {
  std::string root;                // <out_dir>/<sub_dataset>
  std::vector<std::string> files;  // written, in library order
  int64_t clips = 0;
  int64_t frames = 0;
  double duration_s = 0;  // s, summed over clips
};

// Writes <out_dir>/<sub_dataset>/<subject>/<name>_poses.npz for each clip (AMASS layout,
// docs/formats.md §1.1), each file atomically. `progress` (may be null) advances once per clip.
MotionsSummary write_motion_library(const std::string& out_dir, const MotionsOptions& options,
                                    core::Progress* progress = nullptr);

}  // namespace mp::motion
