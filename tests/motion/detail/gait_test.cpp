// Gait internals of the generated motions: the analytic leg IK reaches its target with the
// requested foot orientation, on the built-in body's skeleton.
#include "motion/detail/gait.h"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include "body/body_model.h"
#include "motion/detail/motion_math.h"
#include "motion/detail/motion_pose.h"

namespace mp::motion::detail {
namespace {

// Ankle position and foot orientation of leg `side` from the IK's joint matrices, by forward
// kinematics along pelvis -> hip -> knee -> ankle.
struct LegEnd {
  Eigen::Vector3d ankle;
  Eigen::Matrix3d foot;
};

LegEnd leg_fk(const Skeleton& sk, int side, const Eigen::Vector3d& pelvis,
              const Eigen::Matrix3d& root, const Pose& p) {
  const Eigen::Matrix3d hip = root * p.matrix[1 + side];
  const Eigen::Matrix3d knee = hip * p.matrix[4 + side];
  const Eigen::Vector3d hip_pos = pelvis + root * sk.rest[1 + side];
  const Eigen::Vector3d knee_pos = hip_pos + hip * (sk.rest[4 + side] - sk.rest[1 + side]);
  const Eigen::Vector3d ankle_pos = knee_pos + knee * (sk.rest[7 + side] - sk.rest[4 + side]);
  return {ankle_pos, knee * p.matrix[7 + side]};
}

// The built-in body's skeleton with its legs made exactly vertical: the IK assumes them so, and the
// body's float32 joints are vertical only to about 1e-7 m.
Skeleton vertical_leg_skeleton() {
  Skeleton sk = make_skeleton(*body::BodyModel::builtin());
  for (int side = 0; side < 2; ++side) {
    sk.rest[4 + side] = sk.rest[1 + side] - Eigen::Vector3d(0, sk.thigh, 0);
    sk.rest[7 + side] = sk.rest[4 + side] - Eigen::Vector3d(0, sk.shank, 0);
  }
  return sk;
}

TEST(LegIk, PutsTheAnkleOnTargetWithTheFootOrientation) {
  const Skeleton sk = vertical_leg_skeleton();
  const double leg = sk.thigh + sk.shank;
  const Eigen::Vector3d pelvis(0.3, 0.95, -0.2);
  const double root_yaw = 0.4;
  const Eigen::Matrix3d root = rot_y(root_yaw) * rot_x(0.15) * rot_z(-0.05);
  for (int side = 0; side < 2; ++side) {
    for (const double reach : {0.75, 0.9, 0.99}) {
      // A target ahead of and beside the hip, `reach` of the leg length away.
      const Eigen::Vector3d hip = pelvis + root * sk.rest[1 + side];
      const Eigen::Vector3d direction = Eigen::Vector3d(0.2, -1, 0.35).normalized();
      FootState foot;
      foot.ankle = hip + reach * leg * direction;
      foot.yaw = root_yaw - 0.3 + 0.6 * side;
      foot.pitch = 0.25;
      Pose p;
      leg_ik(sk, side, pelvis, root, root_yaw, foot, p);
      for (int joint : {1, 4, 7, 10}) EXPECT_TRUE(p.has_matrix[joint + side]);
      const LegEnd end = leg_fk(sk, side, pelvis, root, p);
      EXPECT_LT((end.ankle - foot.ankle).norm(), 1e-9) << "side " << side << " reach " << reach;
      const Eigen::Matrix3d expected = rot_y(foot.yaw) * rot_x(foot.pitch);
      EXPECT_LT((end.foot - expected).norm(), 1e-9) << "side " << side << " reach " << reach;
      // The knee bends forward only (a rotation about the thigh's x axis, positive angle).
      const Eigen::Matrix3d& knee = p.matrix[4 + side];
      EXPECT_NEAR(knee(0, 0), 1, 1e-12);
      EXPECT_GT(knee(2, 1), 0);
    }
  }
}

TEST(LegIk, StretchesTheLegTowardsAnUnreachableTarget) {
  const Skeleton sk = vertical_leg_skeleton();
  const Eigen::Vector3d pelvis(0, 2.0, 0);  // too high for the ankle to reach the floor
  const Eigen::Matrix3d root = Eigen::Matrix3d::Identity();
  FootState foot;
  foot.ankle = Eigen::Vector3d(sk.rest[1].x(), 0.08, 0.1);  // in the hip's sagittal plane
  Pose p;
  leg_ik(sk, 0, pelvis, root, 0, foot, p);
  EXPECT_NEAR(p.matrix[4](1, 1), 1, 1e-12);  // knee straight
  const LegEnd end = leg_fk(sk, 0, pelvis, root, p);
  const Eigen::Vector3d hip = pelvis + sk.rest[1];
  // The straight leg points at the target.
  EXPECT_LT(((end.ankle - hip).normalized() - (foot.ankle - hip).normalized()).norm(), 1e-9);
}

}  // namespace
}  // namespace mp::motion::detail
