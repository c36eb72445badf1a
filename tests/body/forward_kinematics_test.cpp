// FK, rotation-only FK/IK and LBS against hand-computed poses (docs/method.md §1.8).
#include "body/forward_kinematics.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>

#include "body/body_fixtures.h"
#include "body/lbs.h"
#include "core/constants.h"
#include "core/rotations.h"

namespace mp::body {
namespace {

at::Tensor identity_pose(int64_t frames) {
  return at::eye(3).expand({frames, 24, 3, 3}).contiguous();
}

at::Tensor rot_z(double angle) {
  return core::axis_angle_to_matrix(at::tensor({0.0, 0.0, angle}, at::kDouble)).to(at::kFloat);
}

TEST(ForwardKinematics, IdentityPoseGivesRestJointsPlusTranslation) {
  const auto rest = testing::test_rest_joints() - testing::test_rest_joints()[0];
  const auto tran = at::tensor({1.f, 2.f, 3.f, -1.f, 0.f, 0.5f}).reshape({2, 3});
  const auto fk = forward_kinematics(identity_pose(2), rest, tran);
  EXPECT_TRUE(at::allclose(fk.joints[1], rest + tran[1], 1e-6, 1e-6));
  EXPECT_TRUE(at::allclose(fk.global_rot, identity_pose(2)));
}

TEST(ForwardKinematics, HipRotationMovesItsChainOnly) {
  const auto rest = testing::test_rest_joints() - testing::test_rest_joints()[0];
  auto pose = identity_pose(1);
  pose[0][1].copy_(rot_z(core::kPi / 2));  // left hip +90° about z: (x, y) -> (-y, x)
  const auto fk = forward_kinematics(pose, rest);
  // Left knee: hip (0.1,-0.1,0) + Rz·(0,-0.35,0) = (0.1+0.35, -0.1, 0).
  EXPECT_NEAR(fk.joints[0][4][0].item<float>(), 0.45f, 1e-6);
  EXPECT_NEAR(fk.joints[0][4][1].item<float>(), -0.1f, 1e-6);
  // Left foot: hip + Rz·(0,-0.78,0.1) = (0.1+0.78, -0.1, 0.1).
  EXPECT_NEAR(fk.joints[0][10][0].item<float>(), 0.88f, 1e-6);
  EXPECT_NEAR(fk.joints[0][10][2].item<float>(), 0.1f, 1e-6);
  EXPECT_TRUE(at::allclose(fk.joints[0][5], rest[5]));  // right leg untouched
  EXPECT_TRUE(at::allclose(fk.global_rot[0][7], rot_z(core::kPi / 2), 1e-6, 1e-6));
}

TEST(ForwardKinematics, RootRotationRotatesEverythingAboutTheRoot) {
  const auto rest = testing::test_rest_joints() - testing::test_rest_joints()[0];
  auto pose = identity_pose(1);
  pose[0][0].copy_(rot_z(core::kPi));
  const auto fk = forward_kinematics(pose, rest);
  EXPECT_TRUE(at::allclose(fk.joints[0], at::matmul(rest, rot_z(core::kPi).t()), 1e-6, 1e-6));
}

TEST(GlobalLocal, RoundTripsRandomPoses) {
  at::manual_seed(1);
  const auto local = core::axis_angle_to_matrix(at::randn({5, 24, 3}, at::kDouble));
  const auto global = local_to_global(local);
  EXPECT_LT((global_to_local(global) - local).abs().max().item<double>(), 1e-12);
  // R^g_4 = R^g_1 · R^l_4 = R^l_0 · R^l_1 · R^l_4
  const auto expected =
      at::matmul(at::matmul(local.select(1, 0), local.select(1, 1)), local.select(1, 4));
  EXPECT_LT((global.select(1, 4) - expected).abs().max().item<double>(), 1e-12);
}

TEST(Lbs, RigidVerticesFollowTheirJoint) {
  const auto model = testing::make_test_body();
  auto pose = identity_pose(1);
  pose[0][1].copy_(rot_z(core::kPi / 2));
  const auto tran = at::tensor({0.f, 1.f, 0.f}).reshape({1, 3});
  const auto posed = pose_body(*model, pose, at::Tensor(), tran, {2 * 4 + 1, 2 * 5 + 1});
  // Knee vertex = knee + Rz·(0.03,0,0) = (0.45, -0.1, 0) + (0, 0.03, 0), plus tran.
  EXPECT_NEAR(posed.vertices[0][0][0].item<float>(), 0.45f, 1e-6);
  EXPECT_NEAR(posed.vertices[0][0][1].item<float>(), -0.07f + 1.f, 1e-6);
  // Right knee vertex unchanged: (-0.1, -0.45, 0) + (0.03, 0, 0) + tran.
  EXPECT_NEAR(posed.vertices[0][1][0].item<float>(), -0.07f, 1e-6);
  EXPECT_NEAR(posed.vertices[0][1][1].item<float>(), -0.45f + 1.f, 1e-6);
}

TEST(Lbs, BlendedWeightsAverageTheTransforms) {
  const auto rest = testing::test_rest_joints() - testing::test_rest_joints()[0];
  auto pose = identity_pose(1);
  pose[0][1].copy_(rot_z(core::kPi / 2));
  const auto fk = forward_kinematics(pose, rest);
  auto weights = at::zeros({1, 24});
  weights[0][0] = 0.5f;
  weights[0][1] = 0.5f;
  const auto v_rest = rest[4].reshape({1, 3});  // the knee's rest position
  const auto v = lbs(fk, rest, v_rest, weights);
  // Half of rest knee (0.1,-0.45,0), half of the rotated knee (0.45,-0.1,0).
  EXPECT_TRUE(at::allclose(v[0][0], at::tensor({0.275f, -0.275f, 0.f}), 1e-6, 1e-6));
}

TEST(RestShape, UsesStoredJointsWithoutBetasAndRegressorWithBetas) {
  auto arrays = testing::make_test_body_arrays();
  arrays.rest_joints = arrays.rest_joints + 0.001f;  // stored J differs slightly from the regressor
  const BodyModel model(arrays);
  const auto mean = rest_shape(model, at::Tensor());
  EXPECT_TRUE(at::allclose(
      mean.joints, testing::test_rest_joints() - testing::test_rest_joints()[0], 1e-6, 1e-6));
  EXPECT_TRUE(at::equal(mean.joints[0], at::zeros({3})));
  auto betas = at::zeros({10});
  betas[0] = 1.f;
  const auto shaped = rest_shape(model, betas, {2 * 15 + 1});
  // β0 stretches y by 10 %: head at y 1.6·1.1 = 1.76, root 0.9·1.1 = 0.99 -> 0.77 above the root.
  EXPECT_NEAR(shaped.joints[15][1].item<float>(), 0.77f, 1e-5);
  EXPECT_EQ(shaped.vertices.size(0), 1);
  EXPECT_NEAR(shaped.vertices[0][1].item<float>(), 0.77f, 1e-5);
}

}  // namespace
}  // namespace mp::body

namespace mp::body {
namespace {

// The no-gradient kernel and the differentiable tensor path must agree.
TEST(ForwardKinematics, FastKernelMatchesDifferentiablePath) {
  at::manual_seed(4);
  const auto local = core::axis_angle_to_matrix(at::randn({7, 24, 3}, at::kDouble));
  const auto rest = at::randn({24, 3}, at::kDouble);
  const auto tran = at::randn({7, 3}, at::kDouble);
  const auto fast = forward_kinematics(local, rest, tran);
  const auto slow = forward_kinematics_reference(local.clone().requires_grad_(true), rest, tran);
  EXPECT_LT((fast.joints - slow.joints).abs().max().item<double>(), 1e-12);
  EXPECT_LT((fast.global_rot - slow.global_rot).abs().max().item<double>(), 1e-12);
  const auto aa = at::randn({50, 3}, at::kDouble);
  EXPECT_LT(
      (core::axis_angle_to_matrix(aa) - core::axis_angle_to_matrix(aa.clone().requires_grad_(true)))
          .abs()
          .max()
          .item<double>(),
      1e-12);
}

// The Poser's FK loss differentiates through forward_kinematics: its one-node adjoint must give
// the gradients autograd gets from the recorded tensor path, for joints and global rotations,
// through translation too, in double and float.
TEST(ForwardKinematics, HandWrittenAdjointMatchesAutogradOfTheTensorPath) {
  at::manual_seed(9);
  for (const auto dtype : {at::kDouble, at::kFloat}) {
    const auto local = core::axis_angle_to_matrix(at::randn({5, 24, 3}, at::kDouble)).to(dtype);
    const auto rest = at::randn({24, 3}, dtype);
    const auto w_joints = at::randn({5, 24, 3}, dtype), w_global = at::randn({5, 24, 3, 3}, dtype);
    const double tolerance = dtype == at::kDouble ? 1e-10 : 1e-4;
    for (const bool with_global : {true, false}) {
      auto a = local.clone().requires_grad_(true), b = local.clone().requires_grad_(true);
      auto ta = at::randn({5, 3}, dtype).requires_grad_(true);
      auto tb = ta.detach().clone().requires_grad_(true);
      const auto fa = forward_kinematics(a, rest, ta);
      const auto fb = forward_kinematics_reference(b, rest, tb);
      EXPECT_LT((fa.joints - fb.joints).abs().max().item<double>(), tolerance);
      auto la = (fa.joints * w_joints).sum(), lb = (fb.joints * w_joints).sum();
      if (with_global) {
        la = la + (fa.global_rot * w_global).sum();
        lb = lb + (fb.global_rot * w_global).sum();
      }
      la.backward();
      lb.backward();
      EXPECT_LT((a.grad() - b.grad()).abs().max().item<double>(), tolerance) << with_global;
      EXPECT_LT((ta.grad() - tb.grad()).abs().max().item<double>(), tolerance);
      EXPECT_GT(a.grad().abs().max().item<double>(), 0.1);  // a real gradient, not zeros
    }
  }
}

}  // namespace
}  // namespace mp::body

namespace mp::body {
namespace {

TEST(Lbs, FastKernelMatchesDifferentiablePath) {
  at::manual_seed(6);
  const auto local = core::axis_angle_to_matrix(at::randn({4, 24, 3}, at::kDouble));
  const auto rest = at::randn({24, 3}, at::kDouble);
  const auto fk = forward_kinematics(local, rest, at::randn({4, 3}, at::kDouble));
  const auto vertices = at::randn({6, 3}, at::kDouble);
  auto weights = at::rand({6, 24}, at::kDouble) * (at::rand({6, 24}, at::kDouble) > 0.7);
  weights[0].zero_();
  weights[0][3] = 1.0;
  weights = weights / weights.sum(1, true);
  const auto fast = lbs(fk, rest, vertices, weights);
  KinematicsResult grad_fk{fk.global_rot.clone().requires_grad_(true), fk.joints};
  const auto slow = lbs(grad_fk, rest, vertices, weights);
  EXPECT_LT((fast - slow).abs().max().item<double>(), 1e-12);
}

}  // namespace
}  // namespace mp::body
