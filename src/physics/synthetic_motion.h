// Generated in-place motions with noisy "network outputs", for tests, benchmarks and effect checks,
// on the built-in body's skeleton (body/builtin_skeleton.h), y up, facing +z, left = +x. The
// clips of motion/motions.h are out of reach here (physics sits below motion) and walk away from
// the origin; these stay in place, as the optimizer checks need.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "physics/character_model.h"
#include "physics/optimizer.h"

namespace mp::physics {

// The built-in body's 24 rest joints, m, root at the origin, T-pose (arms along ±x).
RestJoints builtin_rest_joints();

enum class SyntheticMotionKind {
  kStanding,  // feet planted; torso twist, arm swing, head nod
  kStepping,  // stepping in place: legs lift alternately (0.6 s per step), upper body as kStanding
};

struct SyntheticMotionOptions {
  SyntheticMotionKind kind = SyntheticMotionKind::kStanding;
  int frames = 150;  // >= 4
  double fps = 30;   // Hz, > 0
  double pose_noise_rad =
      0.03;  // σ of each component of a random rotation vector per joint and frame
  double velocity_noise_mps = 0.1;  // σ of each joint-velocity component, m/s
  uint32_t seed = 1;

  void validate() const;  // kBadInput "physics.synthetic: <field> = <value>: <rule>"
};

struct SyntheticMotion {
  std::vector<Pose> clean_pose;              // the noise-free motion (local rotations, root global)
  std::vector<Eigen::Vector3d> translation;  // root position, m: 0 throughout (in-place motions)
  // Network-like per-frame inputs: noisy pose, noisy global joint velocities (m/s; central
  // differences of the clean FK joint positions), contact logits +4 with the clean foot within
  // 2 cm of the floor, −4 otherwise.
  std::vector<PhysicsInput> input;
};

// The motion on `model` (a build_character_model character; its rest pose stands on the floor).
SyntheticMotion synthetic_motion(const CharacterModel& model,
                                 const SyntheticMotionOptions& options);

}  // namespace mp::physics
