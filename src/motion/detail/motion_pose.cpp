// Poses of the generated motions (motion_pose.h).
#include "motion/detail/motion_pose.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>

#include "body/forward_kinematics.h"
#include "core/error.h"

namespace mp::motion::detail {

Eigen::Matrix3d euler(const Angles& a) { return rot_y(a.y) * rot_x(a.x) * rot_z(a.z); }

Pose lerp_pose(const Pose& a, const Pose& b, double t) {
  Pose p = a;
  for (int j = 0; j < body::kNumJoints; ++j) {
    p.joint[j] = {lerp(a.joint[j].x, b.joint[j].x, t), lerp(a.joint[j].y, b.joint[j].y, t),
                  lerp(a.joint[j].z, b.joint[j].z, t)};
  }
  for (int k = 0; k < 2; ++k) p.foot_pitch[k] = lerp(a.foot_pitch[k], b.foot_pitch[k], t);
  return p;
}

void set_side(Pose& p, int left_joint, int side, Angles a) {
  if (side == 1) a = {a.x, -a.y, -a.z};
  p.joint[left_joint + side] = a;
}

void finalise_ankles(Pose& p) {
  for (int k = 0; k < 2; ++k) {
    const double chain = p.joint[0].x + p.joint[1 + k].x + p.joint[4 + k].x;
    p.joint[7 + k].x = p.foot_pitch[k] - chain;
    p.joint[10 + k].x = -0.8 * std::max(0.0, p.foot_pitch[k]);
  }
}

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

Pose bent_pose(double heading, double lean, double hip, double knee, double spine, double arms,
               double elbow) {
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

Pose toes_pose(double heading, double hip, double knee, double pitch, double arms) {
  Pose p = bent_pose(heading, 2, hip, knee, 0, arms, 15);
  p.foot_pitch = {pitch * kDeg, pitch * kDeg};
  return p;
}

Skeleton make_skeleton(const body::BodyModel& model) {
  const auto joints = body::rest_shape(model, at::Tensor()).joints.to(at::kDouble);
  const auto j = joints.accessor<double, 2>();
  Skeleton s;
  for (int i = 0; i < body::kNumJoints; ++i) s.rest[i] = {j[i][0], j[i][1], j[i][2]};
  const double sole = model.v_template().select(1, 1).min().item<double>() -
                      model.stored_rest_joints()[0][1].item<double>();
  const Eigen::Vector3d hip = s.rest[1], knee = s.rest[4], ankle = s.rest[7], ball = s.rest[10];
  // The IK bends straight, vertical rest legs (true of the built-in body).
  MP_CHECK(std::abs(hip.x() - knee.x()) < 1e-4 && std::abs(hip.z() - knee.z()) < 1e-4 &&
               std::abs(knee.x() - ankle.x()) < 1e-4 && std::abs(knee.z() - ankle.z()) < 1e-4,
           "motions: the built-in body's legs are not vertical at rest");
  s.thigh = hip.y() - knee.y();
  s.shank = knee.y() - ankle.y();
  s.standing_height = -sole;
  s.ankle_in_foot = {0, ankle.y() - sole, 0};
  s.ball_in_foot = {0, ball.y() - sole, ball.z() - ankle.z()};
  s.heel_in_foot = {0, 0, -0.04};  // under the calcaneus, 4 cm behind the ankle
  return s;
}

}  // namespace mp::motion::detail
