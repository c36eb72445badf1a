// Procedural motion clips (motions.h): the clip library, one clip's generation and the AMASS
// files. Gait clips plan footsteps along a path and solve the legs by analytic IK, so the feet are
// planted by construction (detail/gait.h); keyframed clips (jumps, squats, sitting, standing)
// interpolate poses (detail/keyframed_clips.h) and then solve the translation with the built-in
// body's FK so that the weight-bearing foot stays put and the lowest foot touches the floor, with
// ballistic flight (detail/translation_solver.h).
#include "motion/motions.h"

#include <ATen/ATen.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>
#include <vector>

#include "body/body_model.h"
#include "body/forward_kinematics.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/random.h"
#include "core/rotations.h"
#include "core/world_frame.h"
#include "motion/detail/gait.h"
#include "motion/detail/keyframed_clips.h"
#include "motion/detail/motion_pose.h"
#include "motion/detail/translation_solver.h"

namespace mp::motion {
namespace {

using detail::Clip;
using detail::Pose;

constexpr int kNumSmplhJoints = 52;
constexpr int kNumSmplhBodyJoints = 22;  // SMPL+H joints 0-21 are SMPL's (docs/formats.md §1.5)

uint64_t clip_seed(uint64_t seed, const std::string& name) {
  uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a of the clip name, so clips differ under one seed
  for (unsigned char c : name) h = (h ^ c) * 0x100000001b3ULL;
  return h ^ (seed * 0x9e3779b97f4a7c15ULL);
}

// [T,24,3,3] float64 local rotations, y up.
at::Tensor local_rotations(const std::vector<Pose>& poses) {
  const int64_t frames = static_cast<int64_t>(poses.size());
  auto rot = at::empty({frames, body::kNumJoints, 3, 3}, at::kDouble);
  double* out = rot.data_ptr<double>();
  for (const Pose& p : poses) {
    for (int j = 0; j < body::kNumJoints; ++j) {
      const Eigen::Matrix3d m = p.has_matrix[j] ? p.matrix[j] : detail::euler(p.joint[j]);
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) *out++ = m(r, c);  // row-major, as the tensor
      }
    }
  }
  return rot;
}

struct BuiltinKinematics {
  std::shared_ptr<const body::BodyModel> model;
  at::Tensor rest_joints;  // [24,3] float64, root at the origin
  detail::Skeleton skeleton;
};

const BuiltinKinematics& builtin_kinematics() {
  static const BuiltinKinematics k = [] {
    BuiltinKinematics b;
    b.model = body::BodyModel::builtin();
    b.rest_joints = body::rest_shape(*b.model, at::Tensor()).joints.to(at::kDouble);
    b.skeleton = detail::make_skeleton(*b.model);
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

data::AmassMotion generate_motion(const MotionClipSpec& spec, uint64_t seed) {
  if (!(spec.duration_s > 0) || !std::isfinite(spec.duration_s)) {
    throw Error::bad_input("motion clip '" + spec.name +
                           "': duration_s = " + std::to_string(spec.duration_s) + ": must be > 0");
  }
  if (!(spec.fps > 0) || !std::isfinite(spec.fps)) {
    throw Error::bad_input("motion clip '" + spec.name + "': fps = " + std::to_string(spec.fps) +
                           ": must be > 0");
  }
  const int64_t frames = std::max<int64_t>(2, std::llround(spec.duration_s * spec.fps));
  core::Random rng(clip_seed(seed, spec.name));
  const auto& kinematics = builtin_kinematics();
  const detail::Skeleton& sk = kinematics.skeleton;
  Clip clip;
  switch (spec.kind) {
    case MotionKind::kWalking:
      clip = detail::walking(rng, frames, spec.fps, false, sk);
      break;
    case MotionKind::kWalkingTurns:
      clip = detail::walking(rng, frames, spec.fps, true, sk);
      break;
    case MotionKind::kJogging:
      clip = detail::jogging(rng, frames, spec.fps, sk);
      break;
    case MotionKind::kTurningInPlace:
      clip = detail::turning_in_place(rng, frames, spec.fps, sk);
      break;
    case MotionKind::kJumping:
      clip.poses = detail::jumping(rng, frames, spec.fps);
      break;
    case MotionKind::kJumpingJacks:
      clip.poses = detail::jumping_jacks(rng, frames, spec.fps);
      break;
    case MotionKind::kArmWaving:
      clip.poses = detail::arm_waving(rng, frames, spec.fps);
      break;
    case MotionKind::kSquats:
      clip.poses = detail::squats(rng, frames, spec.fps);
      break;
    case MotionKind::kSittingDown:
      clip.poses = detail::sitting_down(rng, frames, spec.fps);
      break;
    case MotionKind::kStandingStill:
      clip.poses = detail::standing_still(rng, frames, spec.fps);
      break;
  }
  MP_CHECK(static_cast<int64_t>(clip.poses.size()) == frames, "generated frame count");
  const bool keyframed = clip.tran.empty();
  if (keyframed) {
    for (auto& p : clip.poses) detail::finalise_ankles(p);
  }
  at::Tensor local_rot = local_rotations(clip.poses);  // [T,24,3,3], y up
  if (keyframed) {
    // The feet are placed by the contacts, through the built-in body's FK.
    const auto fk = body::forward_kinematics(local_rot, kinematics.rest_joints);
    const detail::Translation translation = detail::solve_translation(fk, clip.poses, sk, spec.fps);
    detail::hold_second_foot(fk, translation, sk, clip.poses);
    clip.tran = translation.tran;
    local_rot = local_rotations(clip.poses);
  }
  MP_CHECK(static_cast<int64_t>(clip.tran.size()) == frames, "generated translation count");

  const auto align = core::z_up_to_y_up();
  auto rot_amass = local_rot.clone();
  rot_amass.select(1, 0).copy_(
      at::matmul(align.t(), local_rot.select(1, 0)));             // R_amass = Aᵀ·R_yup
  const auto axis_angle = core::matrix_to_axis_angle(rot_amass);  // [T,24,3]
  auto poses_smplh = at::zeros({frames, kNumSmplhJoints, 3}, at::kDouble);
  poses_smplh.narrow(1, 0, kNumSmplhBodyJoints).copy_(axis_angle.narrow(1, 0, kNumSmplhBodyJoints));

  auto tran_yup = at::empty({frames, 3}, at::kDouble);
  auto t = tran_yup.accessor<double, 2>();
  for (int64_t f = 0; f < frames; ++f) {
    t[f][0] = clip.tran[f].x();
    t[f][1] = clip.tran[f].y();
    t[f][2] = clip.tran[f].z();
  }
  data::AmassMotion motion;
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
    const data::AmassMotion motion = generate_motion(spec, options.seed);
    data::write_amass_npz(path, motion);
    summary.files.push_back(path);
    ++summary.clips;
    summary.frames += motion.poses.size(0);
    summary.duration_s += static_cast<double>(motion.poses.size(0)) / spec.fps;
    if (progress != nullptr) progress->advance();
  }
  return summary;
}

}  // namespace mp::motion
