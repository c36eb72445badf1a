// Gait clips of the generated motions (motions.h): footsteps planned along a path, the swing foot
// on a smooth arc, the legs solved by analytic two-bone IK, so both feet are exactly where planned
// and nothing skates, also in double support. Keyframed clips: keyframed_clips.h.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "core/random.h"
#include "motion/detail/motion_pose.h"

namespace mp::motion::detail {

// Where a foot is: its ankle (world, m) and the foot's yaw and pitch (rad, heel up > 0).
struct FootState {
  Eigen::Vector3d ankle = Eigen::Vector3d::Zero();
  double yaw = 0, pitch = 0;
};

// Hip, knee, ankle and toe rotations of leg `side` (0 left, 1 right) that put the ankle at
// foot.ankle with the foot's orientation, for a pelvis at `pelvis` (m, y up) with orientation
// `root` whose yaw is `root_yaw` (rad). Writes p.matrix and p.has_matrix of joints 1/2, 4/5, 7/8,
// 10/11.
void leg_ik(const Skeleton& sk, int side, const Eigen::Vector3d& pelvis,
            const Eigen::Matrix3d& root, double root_yaw, const FootState& foot, Pose& p);

// The gait clips, `frames` frames at `fps` Hz, poses and pelvis path both set. `turns` adds turns
// of 60-150° and about-faces to the walk.
Clip walking(core::Random& rng, int64_t frames, double fps, bool turns, const Skeleton& sk);
Clip jogging(core::Random& rng, int64_t frames, double fps, const Skeleton& sk);
Clip turning_in_place(core::Random& rng, int64_t frames, double fps, const Skeleton& sk);

}  // namespace mp::motion::detail
