// Poses of the generated motions (motions.h): per-joint Euler angles or solved matrices, the
// standing, bent and on-the-toes poses the clips are built from, and the built-in body's leg and
// foot measurements that the gait IK and the translation solver work with.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "body/body_model.h"
#include "motion/detail/motion_math.h"

namespace mp::motion::detail {

// Local joint angles, rad: R = Ry(y)·Rx(x)·Rz(z). For the root, y is the heading (yaw about the
// world's up axis), x the forward lean, z the sideways tilt. In the rest pose the body faces +z
// with its left at +x (docs/method.md §1.2), so a positive x bends the trunk forward, a negative x
// flexes a hip (thigh forward), a positive x flexes a knee, and a negative z lowers the left arm
// from the T-pose.
struct Angles {
  double x = 0, y = 0, z = 0;
};

Eigen::Matrix3d euler(const Angles& a);

struct Pose {
  Pose() { matrix.fill(Eigen::Matrix3d::Identity()); }
  std::array<Angles, body::kNumJoints> joint{};
  // Joints whose local rotation comes from the leg IK (gait clips) instead of `joint`.
  std::array<bool, body::kNumJoints> has_matrix{};
  std::array<Eigen::Matrix3d, body::kNumJoints> matrix;
  // Keyframed clips, per foot (0 left, 1 right): the global pitch the ankle holds (rad, heel up
  // > 0).
  std::array<double, 2> foot_pitch{};
  std::array<bool, 2> contact{true, true};  // the foot may bear weight (both false: airborne)
};

// A generated clip before it is written: one pose per frame and the pelvis path.
struct Clip {
  std::vector<Pose> poses;
  std::vector<Eigen::Vector3d> tran;  // pelvis, y up, m; empty: solved from contacts
};

// Joint angles and foot pitches interpolated linearly; contacts and matrices are a's.
Pose lerp_pose(const Pose& a, const Pose& b, double t);

// Sets a left joint (side 0) or its right mirror (side 1, the joint id + 1): mirroring about the
// x = 0 plane keeps x rotations and negates y and z rotations.
void set_side(Pose& p, int left_joint, int side, Angles a);

// Keyframed clips: the ankle angle that gives each foot its target pitch (the sagittal angles of
// root, hip and knee add up along the leg); the toes bend back by the heel lift so they stay flat.
void finalise_ankles(Pose& p);

inline constexpr double kArmHang = -75 * kDeg;  // left shoulder z with the arm hanging 15° out

// Upright stance facing `heading` (rad), arms hanging, knees soft.
Pose standing_pose(double heading);

// Hips and knees bent with the feet flat: `lean` root pitch, `hip` flexion, `knee` flexion, `spine`
// forward bend (deg), arms raised forward by `arms` (deg) from hanging, `elbow` flexion (deg).
Pose bent_pose(double heading, double lean, double hip, double knee, double spine, double arms,
               double elbow = 10);

// On the balls of the feet (heel lift `pitch`, deg) with `hip`/`knee` flexion, arms at `arms`.
Pose toes_pose(double heading, double hip, double knee, double pitch, double arms);

// The built-in body's legs and feet.
struct Skeleton {
  std::array<Eigen::Vector3d, body::kNumJoints> rest;  // m, rest joints, root at the origin
  double thigh = 0, shank = 0;                         // m, hip-knee and knee-ankle lengths
  double standing_height = 0;                          // m, root above the soles at rest
  // Foot frame: origin on the floor under the ankle, rest-pose axes.
  Eigen::Vector3d ankle_in_foot = Eigen::Vector3d::Zero();  // the ankle joint (7/8)
  Eigen::Vector3d ball_in_foot = Eigen::Vector3d::Zero();   // the foot joint (10/11)
  Eigen::Vector3d heel_in_foot = Eigen::Vector3d::Zero();   // where the heel touches the floor
};

// kInternal unless the rest legs are straight and vertical (the IK bends them from there).
Skeleton make_skeleton(const body::BodyModel& model);

}  // namespace mp::motion::detail
