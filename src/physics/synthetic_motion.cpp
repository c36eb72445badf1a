// Generated motions for the effect check and the benchmark (see synthetic_motion.h).
#include "physics/synthetic_motion.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "body/builtin_skeleton.h"
#include "core/constants.h"
#include "core/error.h"
#include "core/random.h"
#include "physics/dynamics.h"

namespace mp::physics {
namespace {

Eigen::Matrix3d rot(const Eigen::Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix();
}

Pose clean_pose_at(double t, SyntheticMotionKind kind) {
  Pose pose;
  pose.fill(Eigen::Matrix3d::Identity());
  const double w = 2 * core::kPi;
  // Upper body: slow torso twist and sway, arms lowered from the T-pose and swinging, elbows, head.
  for (const size_t spine : {3, 6, 9}) {
    pose[spine] = rot({0, 0.05 * std::sin(w * 0.3 * t), 0.02 * std::sin(w * 0.2 * t)});
  }
  const double swing = 0.4 * std::sin(w * 0.5 * t);
  pose[16] = rot({0, 0, -1.2}) * rot({swing, 0, 0});
  pose[17] = rot({0, 0, 1.2}) * rot({-swing, 0, 0});
  pose[18] = rot({0, -0.3 - 0.2 * std::sin(w * 0.5 * t), 0});
  pose[19] = rot({0, 0.3 - 0.2 * std::sin(w * 0.5 * t), 0});
  pose[15] = rot({0.15 * std::sin(w * 0.4 * t), 0, 0});
  if (kind == SyntheticMotionKind::kStepping) {
    // Left leg lifts in the first half of each 1.2-s cycle, right in the second. Hip flexion is a
    // negative rotation about x (the thigh swings to +z), the knee bends back, the ankle keeps
    // the foot level.
    const double phase = std::sin(w * t / 1.2);
    const std::array<double, 2> lift{0.5 * std::max(0.0, phase), 0.5 * std::max(0.0, -phase)};
    for (int side = 0; side < 2; ++side) {
      const double a = lift[static_cast<size_t>(side)];
      pose[static_cast<size_t>(1 + side)] = rot({-a, 0, 0});
      pose[static_cast<size_t>(4 + side)] = rot({2 * a, 0, 0});
      pose[static_cast<size_t>(7 + side)] = rot({-a, 0, 0});
    }
  }
  return pose;
}

}  // namespace

RestJoints builtin_rest_joints() {
  const auto& joints = body::builtin_rest_joints();
  RestJoints rest;
  for (int j = 0; j < kNumSmplJoints; ++j) {
    for (int a = 0; a < 3; ++a) rest(j, a) = joints[static_cast<size_t>(j)][static_cast<size_t>(a)];
  }
  return rest;
}

void SyntheticMotionOptions::validate() const {
  auto fail = [](const char* field, double value, const char* rule) {
    std::ostringstream out;
    out << "physics.synthetic: " << field << " = " << value << ": " << rule;
    throw Error::bad_input(out.str());
  };
  if (frames < 4) fail("frames", frames, "must be >= 4");
  if (!(fps > 0) || !std::isfinite(fps)) fail("fps", fps, "must be finite and > 0");
  if (!(pose_noise_rad >= 0) || !std::isfinite(pose_noise_rad)) {
    fail("pose_noise_rad", pose_noise_rad, "must be >= 0");
  }
  if (!(velocity_noise_mps >= 0) || !std::isfinite(velocity_noise_mps)) {
    fail("velocity_noise_mps", velocity_noise_mps, "must be >= 0");
  }
}

SyntheticMotion synthetic_motion(const CharacterModel& model,
                                 const SyntheticMotionOptions& options) {
  options.validate();
  MP_CHECK_INPUT(model.has_smpl_joints(), "physics: synthetic motion needs a character model");
  const auto frames = static_cast<size_t>(options.frames);
  SyntheticMotion motion;
  motion.clean_pose.resize(frames);
  motion.translation.assign(frames, Eigen::Vector3d::Zero());
  motion.input.resize(frames);

  // Clean joint positions by FK, for the velocities and the contact labels.
  CharacterData data(model);
  std::vector<Eigen::Matrix<double, kNumSmplJoints, 3>> positions(frames);
  for (size_t f = 0; f < frames; ++f) {
    motion.clean_pose[f] = clean_pose_at(static_cast<double>(f) / options.fps, options.kind);
    forward_kinematics(model, data, pose_to_q(model, motion.clean_pose[f]));
    for (int j = 0; j < kNumSmplJoints; ++j) {
      positions[f].row(j) = data.position[static_cast<size_t>(model.joint_body(j))].transpose();
    }
  }
  const double floor_y = std::min(model.rest_joints()(10, 1), model.rest_joints()(11, 1));

  core::Random rng(options.seed);
  for (size_t f = 0; f < frames; ++f) {
    PhysicsInput& in = motion.input[f];
    for (size_t j = 0; j < kNumSmplJoints; ++j) {
      // One declarator each: the arguments of a constructor are evaluated in no fixed order.
      const double n0 = rng.normal(), n1 = rng.normal(), n2 = rng.normal();
      const Eigen::Vector3d noise(n0, n1, n2);
      in.pose[j] = motion.clean_pose[f][j] * rot(options.pose_noise_rad * noise);
    }
    const size_t prev = f == 0 ? 0 : f - 1;
    const size_t next = f + 1 == frames ? f : f + 1;
    in.joint_velocity =
        (positions[next] - positions[prev]) * (options.fps / static_cast<double>(next - prev));
    for (int j = 0; j < kNumSmplJoints; ++j) {
      for (int a = 0; a < 3; ++a) {
        in.joint_velocity(j, a) += options.velocity_noise_mps * rng.normal();
      }
    }
    for (int side = 0; side < 2; ++side) {
      const double height = positions[f](10 + side, 1) - floor_y;
      in.contact_logits[side] = height < 0.02 ? 4.0 : -4.0;
    }
  }
  return motion;
}

}  // namespace mp::physics
