// IMU synthesis against closed forms (docs/method.md §2.7, §2.8).
#include "data/synthesis.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>

#include "body/body_fixtures.h"
#include "body/forward_kinematics.h"
#include "core/error.h"
#include "core/rotations.h"

namespace mp::data {
namespace {

// A point on a circle of radius r in the xz plane, angular speed w, sampled at fps.
at::Tensor circle(int64_t frames, double r, double w, double fps) {
  const auto t = at::arange(frames, at::kDouble) / fps;
  return at::stack({r * at::cos(w * t), at::zeros_like(t), r * at::sin(w * t)}, -1).unsqueeze(1);
}

TEST(SynthesizeAcceleration, CircleGivesCentripetalAcceleration) {
  const double r = 0.5, w = 2.0, fps = 30;
  const auto p = circle(60, r, w, fps);
  const auto a = synthesize_acceleration(p, fps);
  // Smoothed stencil: (P[t-4] + P[t+4] - 2P[t])·900/16 = P[t]·(2cos(4wΔt) - 2)·900/16, pointing
  // to the centre; magnitude 0.5·(2 - 2cos(0.2667))·56.25 = 1.98818 m/s² (continuous: r·w² = 2).
  const double expected = r * (2 - 2 * std::cos(4 * w / fps)) * fps * fps / 16;
  EXPECT_NEAR(expected, 1.98818, 1e-5);
  for (int64_t t = 4; t <= 55; ++t) {
    EXPECT_NEAR(a[t][0].norm().item<double>(), expected, 1e-9) << t;
    // Direction: towards the centre.
    const auto dot = (a[t][0] * p[t][0]).sum().item<double>();
    EXPECT_NEAR(dot, -expected * r, 1e-9);
  }
  // Frames 1-3 and N-4..N-2 keep the one-step value: r(2 - 2cos(wΔt))·900.
  const double one_step = r * (2 - 2 * std::cos(w / fps)) * fps * fps;
  for (int64_t t : {1, 2, 3, 56, 57, 58})
    EXPECT_NEAR(a[t][0].norm().item<double>(), one_step, 1e-9) << t;
  EXPECT_TRUE(at::equal(a[0], at::zeros({1, 3}, at::kDouble)));
  EXPECT_TRUE(at::equal(a[59], at::zeros({1, 3}, at::kDouble)));
}

TEST(SynthesizeAcceleration, ConstantVelocityGivesZero) {
  const auto t = at::arange(40, at::kDouble).unsqueeze(-1).unsqueeze(-1);
  const auto p =
      t * at::tensor({0.1, -0.2, 0.05}, at::kDouble) + at::tensor({1.0, 2.0, 3.0}, at::kDouble);
  EXPECT_LT(synthesize_acceleration(p, 30).abs().max().item<double>(), 1e-9);
}

TEST(SynthesizeAcceleration, ShortSequencesUseOnlyTheOneStepRule) {
  // N = 8 < 2n + 1: no smoothed frames; constant acceleration c along x: P = c t²/2 (per frame²).
  const auto t = at::arange(8, at::kDouble);
  const auto p = at::stack({0.5 * t * t, at::zeros_like(t), at::zeros_like(t)}, -1).unsqueeze(1);
  const auto a = synthesize_acceleration(p, 30);
  for (int64_t i = 1; i <= 6; ++i) EXPECT_NEAR(a[i][0][0].item<double>(), 900.0, 1e-9);
  EXPECT_EQ(a[0][0][0].item<double>(), 0.0);
  EXPECT_EQ(a[7][0][0].item<double>(), 0.0);
}

TEST(FootContactLabels, ThresholdsFootDisplacementPerFrame) {
  auto joints = at::zeros({4, 24, 3});
  // Left foot moves 0.005, 0.009, 0.0079 m; right foot 0.02 then still.
  joints[1][10][0] = 0.005f;
  joints[2][10][0] = 0.014f;
  joints[3][10][0] = 0.0219f;
  joints[1][11][2] = 0.02f;
  joints[2][11][2] = 0.02f;
  joints[3][11][2] = 0.02f;
  const auto c = foot_contact_labels(joints);
  const auto expected = at::tensor({0, 0, 1, 0, 0, 1, 1, 1}, at::kByte).reshape({4, 2});
  EXPECT_TRUE(at::equal(c, expected)) << c;
  EXPECT_DOUBLE_EQ(contact_threshold_m(30), 0.008);
  EXPECT_DOUBLE_EQ(contact_threshold_m(60), 0.004);
}

TEST(LowerFootContact, MarksTheLowerFootAndBothOnATie) {
  auto joints = at::zeros({3, 24, 3});
  joints[0][10][1] = 0.1f;  // left foot higher
  joints[1][11][1] = 0.1f;  // right foot higher
  const auto c = lower_foot_contact(joints);
  EXPECT_TRUE(at::equal(c, at::tensor({0, 1, 1, 0, 1, 1}, at::kByte).reshape({3, 2}))) << c;
}

TEST(PosedRecord, KeepsItsInputsAndAddsTrainingJointsAndContacts) {
  const auto model = body::testing::make_test_body();
  const int64_t n = 6;
  at::manual_seed(3);
  auto axis_angle = at::zeros({n, 24, 3});
  axis_angle.select(1, 1).select(1, 0).fill_(-0.5);  // left hip forward: the left foot rises
  const auto pose = core::axis_angle_to_matrix(axis_angle);
  const auto tran = at::randn({n, 3}), acc = at::randn({n, 5, 3});
  const auto ori = core::axis_angle_to_matrix(at::randn({n, 5, 3}));
  const auto r = posed_record(*model, "walk", pose, tran, acc, ori);
  EXPECT_EQ(r.name, "walk");
  EXPECT_TRUE(at::equal(r.pose, pose));
  EXPECT_TRUE(at::equal(r.tran, tran));
  EXPECT_TRUE(at::equal(r.acc, acc));
  EXPECT_TRUE(at::equal(r.ori, ori));
  EXPECT_TRUE(at::equal(r.joints, training_joints(*model, pose)));
  EXPECT_TRUE(at::equal(r.joints.select(1, 0), at::zeros({n, 3})));  // root at the origin
  EXPECT_TRUE(at::equal(r.contact, at::tensor({0, 1}, at::kByte).expand({n, 2})));
  EXPECT_TRUE(at::equal(r.present, at::ones({n, 5}, at::kByte)));
  EXPECT_TRUE(at::equal(r.shape, at::zeros({10})));
  EXPECT_THROW(posed_record(*model, "walk", pose, tran.narrow(0, 0, n - 1), acc, ori), Error);
}

TEST(SynthesizeSequence, OrientationsAreJointGlobalRotationsAndJointsAreRootCentred) {
  const auto model = body::testing::make_test_body();
  SmplSequence seq;
  const int64_t n = 20;
  at::manual_seed(5);
  seq.local_rot = core::axis_angle_to_matrix(0.3 * at::randn({n, 24, 3})).to(at::kFloat);
  seq.tran = at::randn({n, 3});
  seq.betas = at::zeros({10});
  seq.fps = 30;
  const auto record = synthesize_sequence(*model, sensor_set("mobileposer"), seq, "x");
  const auto global = body::local_to_global(seq.local_rot);
  // Slots lw, rw, lp, rp, h <- joints 18, 19, 1, 2, 15.
  const int64_t joints[5] = {18, 19, 1, 2, 15};
  for (int s = 0; s < 5; ++s)
    EXPECT_TRUE(at::allclose(record.ori.select(1, s), global.select(1, joints[s]), 1e-5, 1e-5));
  EXPECT_TRUE(at::equal(record.joints.select(1, 0), at::zeros({n, 3})));
  EXPECT_TRUE(at::equal(record.present, at::ones({n, 5}, at::kByte)));
  EXPECT_EQ(record.acc.sizes(), (std::vector<int64_t>{n, 5, 3}));
  EXPECT_EQ(record.contact.sizes(), (std::vector<int64_t>{n, 2}));
  // TransPose set: legs from the knees.
  const auto tp = synthesize_sequence(*model, sensor_set("transpose"), seq, "x");
  EXPECT_TRUE(at::allclose(tp.ori.select(1, 2), global.select(1, 4), 1e-5, 1e-5));
}

TEST(SynthesizeSequence, SensorOnRigidBoneMatchesHandComputedAcceleration) {
  // Root translating with constant acceleration (0, 0, 2) m/s² and no rotation: every sensor sees
  // exactly that acceleration on frames 1..N-2.
  const auto model = body::testing::make_test_body();
  SmplSequence seq;
  const int64_t n = 30;
  seq.local_rot = at::eye(3).expand({n, 24, 3, 3}).contiguous();
  const auto t = at::arange(n, at::kFloat) / 30;
  seq.tran = at::stack({at::zeros_like(t), at::zeros_like(t), t * t}, -1);  // z = t², a = 2
  seq.fps = 30;
  const auto record = synthesize_sequence(*model, sensor_set("mobileposer"), seq, "x");
  EXPECT_NEAR(record.acc[10][3][2].item<float>(), 2.f, 1e-3);
  EXPECT_NEAR(record.acc[2][0][2].item<float>(), 2.f, 1e-3);
  EXPECT_EQ(record.acc[0][0][2].item<float>(), 0.f);
}

}  // namespace
}  // namespace mp::data
