// Translation of the keyframed clips (keyframed_clips.h): the pelvis path that keeps the
// weight-bearing foot in place and the lowest foot on the floor, with ballistic flight, from the
// built-in body's forward kinematics.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "body/forward_kinematics.h"
#include "motion/detail/motion_pose.h"

namespace mp::motion::detail {

// Pelvis positions (y up, m) for root-relative kinematics: on the ground the lowest contact point
// sits on y = 0 and the weight-bearing foot joint keeps its horizontal position; in the air the
// pelvis flies ballistically between the take-off and landing heights, at the take-off's horizontal
// velocity.
struct Translation {
  std::vector<Eigen::Vector3d> tran;  // pelvis, y up, m
  std::vector<int> pinned;  // per frame: the foot held in place (0 left, 1 right), -1 airborne
};

// fk: the clip's root-relative kinematics (joints [T,24,3], global_rot [T,24,3,3], float64) on
// the built-in body; poses: the clip's frames, for their contacts; fps in Hz.
Translation solve_translation(const body::KinematicsResult& fk, const std::vector<Pose>& poses,
                              const Skeleton& sk, double fps);

// With both feet down, solve_translation holds one; the other is held by re-solving its leg with
// the IK, so that knee bends with the feet apart (jumping jacks) do not slide it.
void hold_second_foot(const body::KinematicsResult& fk, const Translation& translation,
                      const Skeleton& sk, std::vector<Pose>& poses);

}  // namespace mp::motion::detail
