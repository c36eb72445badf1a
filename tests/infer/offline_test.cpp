// Offline inference: our kernels against the modules' forward, shapes, post-processing, the
// Velocity state rule (docs/method.md §5.5, §5.6, D1).
#include "infer/offline.h"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>
#include <gtest/gtest.h>

#include <cmath>

#include "body/body_fixtures.h"
#include "body/body_model.h"
#include "body/forward_kinematics.h"
#include "body/joint_sets.h"
#include "core/constants.h"
#include "core/error.h"
#include "infer/physics_hook.h"
#include "models/mobileposer_net.h"
#include "models/post_process.h"
#include "support/models.h"
#include "support/tensors.h"

namespace mp::infer {
namespace {

using mp::testing::masked_imu;
using mp::testing::max_diff;
using mp::testing::seeded_model;

void expect_kernel_matches_module_forward(const LoadedModel& model) {
  c10::NoGradGuard no_grad;
  const auto imu = masked_imu(37);
  const auto p = predict_offline(model.net, imu, -0.9, {});
  const auto ref = model.net->forward(imu.unsqueeze(0));
  EXPECT_LT(max_diff(p.joints.reshape({37, 72}), ref.joints[0]), 1e-5);
  // The r6d → matrix normalisation divides by the r6d column norms (~0.1 for a random network),
  // which scales the 1e-6 rounding differences of the products up by about 10.
  EXPECT_LT(max_diff(p.pose_local, ref.pose[0]), 5e-5);
  EXPECT_LT(max_diff(p.contact_logits, ref.contact[0]), 1e-5);
  EXPECT_LT(max_diff(p.velocity.reshape({37, 72}), ref.velocity[0]), 1e-5);
  const auto tran = fuse_translation(ref.joints[0], ref.contact[0], ref.velocity[0], -0.9, {});
  EXPECT_LT(max_diff(p.tran, tran), 1e-5);
}

TEST(PredictOffline, MatchesTheModuleForwardToFloatRounding) {
  expect_kernel_matches_module_forward(seeded_model());
}

TEST(PredictOffline, KernelHandlesModulesOfDifferentHiddenSizes) {
  // Each module's buffers must use its own hidden size (the published net has three 256s).
  expect_kernel_matches_module_forward(seeded_model(7, mp::testing::distinct_hidden_sizes()));
}

TEST(PredictOffline, ReturnsDocumentedShapesAndPostProcessedPose) {
  const auto model = seeded_model();
  const auto p = predict_offline(model.net, masked_imu(20), -0.9, {});
  EXPECT_EQ(p.pose_local.sizes(), (at::IntArrayRef{20, 24, 3, 3}));
  EXPECT_EQ(p.joints.sizes(), (at::IntArrayRef{20, 24, 3}));
  EXPECT_EQ(p.tran.sizes(), (at::IntArrayRef{20, 3}));
  EXPECT_EQ(p.contact_logits.sizes(), (at::IntArrayRef{20, 2}));
  EXPECT_EQ(p.velocity.sizes(), (at::IntArrayRef{20, 24, 3}));
  // §5.5: identity local rotation at the ignored joints except the root, which is a rotation.
  const auto eye = at::eye(3);
  for (int64_t j : body::kIgnoredJoints) {
    if (j == 0) continue;
    EXPECT_LT(max_diff(p.pose_local.select(1, j), eye.expand({20, 3, 3})), 1e-6) << "joint " << j;
  }
  const auto root = p.pose_local.select(1, 0);
  EXPECT_LT(max_diff(root.matmul(root.transpose(1, 2)), eye.expand({20, 3, 3})), 1e-5);
  EXPECT_GT(max_diff(root, eye.expand({20, 3, 3})), 1e-3);
}

TEST(PredictOffline, StartsEverySequenceFromZeroVelocityStateByDefault) {
  const auto model = seeded_model();
  const auto imu = masked_imu(16);
  models::LstmState carried;
  const auto a = predict_offline(model.net, imu, -0.9, {}, &carried);
  const auto b = predict_offline(model.net, imu, -0.9, {}, &carried);
  EXPECT_TRUE(at::equal(a.velocity, b.velocity));
  EXPECT_FALSE(carried.defined());  // untouched without compat
}

TEST(PredictOffline, CompatCarriesTheVelocityStateAcrossCalls) {
  c10::NoGradGuard no_grad;
  const auto model = seeded_model();
  const auto first = masked_imu(12, 1), second = masked_imu(14, 2);
  OfflineOptions compat;
  compat.compat = true;
  models::LstmState carried;
  predict_offline(model.net, first, -0.9, compat, &carried);
  ASSERT_TRUE(carried.defined());
  const auto b = predict_offline(model.net, second, -0.9, compat, &carried);
  // The original's order: the second item starts from the first one's final state (D1).
  const auto r1 = model.net->forward(first.unsqueeze(0));
  const auto r2 = model.net->forward(second.unsqueeze(0), {}, r1.velocity_state);
  EXPECT_LT(max_diff(b.velocity.reshape({14, 72}), r2.velocity[0]), 1e-5);
  EXPECT_LT(max_diff(carried.h, r2.velocity_state.h), 1e-5);
  const auto fresh = predict_offline(model.net, second, -0.9, {});
  EXPECT_GT(max_diff(fresh.velocity, b.velocity), 1e-4);
}

TEST(PredictOffline, PhysicsRefinesThePoseAndKeepsJointsConsistentWithIt) {
  c10::NoGradGuard no_grad;
  const auto model = seeded_model();
  const auto imu = masked_imu(24);
  const auto body = body::BodyModel::builtin();
  const auto optimizer = make_physics_optimizer(*body, physics::OptimizerOptions());
  OfflineOptions options;
  options.physics.optimizer = optimizer.get();
  const auto plain = predict_offline(model.net, imu, -0.9, {});
  const auto refined = predict_offline(model.net, imu, -0.9, options);
  EXPECT_GT(max_diff(refined.pose_local, plain.pose_local), 1e-3);  // physics changed the pose
  // joints describe the emitted pose: the mean-shape FK of the refined rotations, root at 0.
  const auto rest = body::rest_shape(*body, at::Tensor()).joints;
  const auto fk = body::forward_kinematics(refined.pose_local, rest).joints;
  EXPECT_LT(max_diff(refined.joints, fk), 1e-5);
  // The physics translation by default (D18(d)), starting at x = z = 0 as the fusion's does.
  EXPECT_GT(max_diff(refined.tran, plain.tran), 1e-4);
  EXPECT_EQ(refined.tran[0][0].item<double>(), 0.0);
  EXPECT_EQ(refined.tran[0][2].item<double>(), 0.0);
  // physics_translation = fused keeps the network's.
  physics::OptimizerOptions fused_options;
  fused_options.physics_translation = physics::TranslationSource::kFused;
  const auto fused_optimizer = make_physics_optimizer(*body, fused_options);
  options.physics.optimizer = fused_optimizer.get();
  EXPECT_TRUE(at::equal(predict_offline(model.net, imu, -0.9, options).tran, plain.tran));
}

TEST(PredictOffline, RefinedTranslationIsTheFusionOfTheRefinedPose) {
  c10::NoGradGuard no_grad;
  const auto model = seeded_model();
  // Feet in contact (logits ~ +6, weight 1), so the fusion reads the joints: a random network's
  // contact weights are 0 and its translation would be the Velocity output alone.
  for (auto& item : model.net->named_parameters()) {
    if (item.key().rfind("foot_contact.", 0) == 0 && item.value().dim() == 1 &&
        item.value().numel() == 2) {
      item.value().fill_(6.0);
    }
  }
  const auto imu = masked_imu(24);
  const auto body = body::BodyModel::builtin();
  physics::OptimizerOptions physics_options;
  physics_options.physics_translation = physics::TranslationSource::kRefined;
  const auto optimizer = make_physics_optimizer(*body, physics_options);
  OfflineOptions options;
  options.physics.optimizer = optimizer.get();
  const auto plain = predict_offline(model.net, imu, -0.9, {});
  const auto refined = predict_offline(model.net, imu, -0.9, options);
  // §7 on the joints of the emitted pose, with the network's contacts and velocity.
  const auto expected = fuse_translation(refined.joints.to(at::kFloat), refined.contact_logits,
                                         refined.velocity, -0.9, TranslationOptions{});
  EXPECT_TRUE(at::equal(refined.tran, expected));
  EXPECT_GT(max_diff(refined.tran, plain.tran), 1e-4);  // not the network's fusion
}

// The left elbow (joint 18) swinging about z, 0.5·sin(2π·t/30) rad at 30 fps (1 Hz), the rest of
// the body at rest, feet far above the floor, no velocity input.
Prediction elbow_swing(int64_t frames) {
  Prediction p;
  p.pose_local = at::eye(3).expand({frames, 24, 3, 3}).contiguous();
  for (int64_t t = 0; t < frames; ++t) {
    const double a = 0.5 * std::sin(2 * core::kPi * static_cast<double>(t) / 30);
    auto r = p.pose_local[t][18];
    r[0][0] = std::cos(a);
    r[0][1] = -std::sin(a);
    r[1][0] = std::sin(a);
    r[1][1] = std::cos(a);
  }
  p.velocity = at::zeros({frames, 24, 3});
  p.contact_logits = at::full({frames, 2}, -8.0);
  p.tran = at::zeros({frames, 3});
  return p;
}

double elbow_angle(const at::Tensor& pose_local, int64_t t) {
  const auto r = pose_local[t][18];
  return std::atan2(r[1][0].item<double>(), r[0][0].item<double>());
}

TEST(RefineWithPhysics, OfflineBackwardPassCancelsTheServoLag) {
  // Lag = −Σ (θ_out − θ_in)·θ̇_in: a servo that trails its target has output errors against the
  // motion's direction. The causal PD lags; run again backward over its output the lag of the
  // second pass is the same in the other direction and the two cancel (a forward-backward filter).
  const auto body = body::BodyModel::builtin();
  const int64_t frames = 90;
  double lag[2] = {0, 0};
  Eigen::VectorXd final_q[2];
  for (const bool backward : {false, true}) {
    physics::OptimizerOptions o;
    o.floor_y = -5;
    o.offline_backward_pass = backward;
    const auto optimizer = make_physics_optimizer(*body, o);
    physics::PhysicsState state(*optimizer);
    const Prediction in = elbow_swing(frames);
    Prediction out = elbow_swing(frames);
    refine_with_physics(*optimizer, state, out);
    for (int64_t t = 10; t < frames - 10; ++t) {
      const double rate = elbow_angle(in.pose_local, t + 1) - elbow_angle(in.pose_local, t - 1);
      lag[backward] -= (elbow_angle(out.pose_local, t) - elbow_angle(in.pose_local, t)) * rate;
    }
    final_q[backward] = state.q();
  }
  EXPECT_GT(lag[0], 0);
  EXPECT_LT(std::abs(lag[1]), 0.1 * lag[0]) << lag[0] << " vs " << lag[1];
  // The backward pass runs on a copy: the caller's state is the causal pass's last frame.
  EXPECT_EQ(final_q[0], final_q[1]);
}

TEST(MakePhysicsOptimizer, RejectsABodyWithoutTheFeetTheContactModelNeeds) {
  auto expect_bad = [](const body::BodyModelArrays& arrays, const std::string& expected) {
    const body::BodyModel body(arrays);
    try {
      make_physics_optimizer(body, physics::OptimizerOptions());
      ADD_FAILURE() << "accepted " << expected;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
      EXPECT_EQ(std::string(e.what()).rfind(expected, 0), 0u) << e.what();
    }
  };
  // A valid tree (parents first) whose joint 10 hangs off the knee: no left foot under the ankle.
  auto arrays = body::testing::make_test_body_arrays();
  arrays.name = "nofeet.npz";
  arrays.parents[10] = 4;
  expect_bad(arrays, "nofeet.npz: kintree_table: joint 10: ");
  // The SMPL tree, but the right foot's rest joint above its knee.
  arrays = body::testing::make_test_body_arrays();
  arrays.name = "highfoot.npz";
  arrays.rest_joints = arrays.rest_joints.clone();
  arrays.rest_joints[11][1] = 0.5f;
  expect_bad(arrays, "highfoot.npz: rest joints: joint 11 (foot)");
  EXPECT_NO_THROW(
      make_physics_optimizer(*body::testing::make_test_body(), physics::OptimizerOptions()));
}

TEST(PredictOffline, RejectsABadImuShape) {
  const auto model = seeded_model();
  EXPECT_THROW(predict_offline(model.net, at::zeros({10, 59}), -0.9, {}), Error);
  EXPECT_THROW(predict_offline(model.net, at::zeros({0, 60}), -0.9, {}), Error);
}

}  // namespace
}  // namespace mp::infer
