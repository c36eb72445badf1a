// Metrics on hand-made poses with known answers (docs/method.md §10.2–10.5, D5–D9), on the tiny
// test body of tests/body/test_body.h.
#include "eval/metrics.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "body/body_fixtures.h"
#include "body/forward_kinematics.h"
#include "core/constants.h"
#include "core/error.h"
#include "core/rotations.h"

namespace mp::eval {
namespace {

constexpr double kDeg = core::kPi / 180;

at::Tensor identity_pose(int64_t frames) {
  return at::eye(3, at::kDouble).expand({frames, 24, 3, 3}).clone();
}

at::Tensor rotation_x(double angle_rad) {
  return core::axis_angle_to_matrix(at::tensor({angle_rad, 0.0, 0.0}, at::kDouble));
}

int index_of(const std::vector<ReportedMetric>& metrics, const std::string& key) {
  for (size_t i = 0; i < metrics.size(); ++i) {
    if (metrics[i].key == key) return static_cast<int>(i);
  }
  ADD_FAILURE() << "no metric " << key;
  return 0;
}

MetricOptions no_vertices() {
  MetricOptions o;
  o.vertices = false;
  return o;
}

TEST(MeanStd, AveragesEntriesAndPerColumnUnbiasedStd) {
  // Columns (1, 3, 5) and (2, 4, 9): mean 24/6 = 4; std 2 and sqrt(26/2) = 3.605551.
  const auto x = at::tensor({1.0, 2.0, 3.0, 4.0, 5.0, 9.0}, at::kDouble).view({3, 2});
  const auto r = mean_std(x);
  EXPECT_DOUBLE_EQ(r.mean, 4.0);
  EXPECT_NEAR(r.std, (2.0 + std::sqrt(13.0)) / 2, 1e-12);
  EXPECT_TRUE(std::isnan(mean_std(x.narrow(0, 0, 1)).std));
  EXPECT_TRUE(std::isnan(mean_std(x.narrow(0, 0, 0)).mean));
}

TEST(ResetIgnoredJoints, SetsTheNineIgnoredJointsRootIncludedToIdentity) {
  auto pose = identity_pose(2);
  for (int j = 0; j < 24; ++j) pose.select(1, j).copy_(rotation_x(0.1 * (j + 1)).expand({2, 3, 3}));
  const auto out = reset_ignored_joints(pose);
  const auto eye = at::eye(3, at::kDouble);
  for (int j = 0; j < 24; ++j) {
    const bool ignored = j == 0 || j == 7 || j == 8 || j == 10 || j == 11 || j >= 20;
    EXPECT_EQ(at::allclose(out.select(1, j)[1], eye), ignored) << "joint " << j;
    if (!ignored) {
      EXPECT_TRUE(at::equal(out.select(1, j), pose.select(1, j)));
    }
  }
  EXPECT_FALSE(at::allclose(pose.select(1, 0)[0], eye));  // input untouched
}

TEST(AngleError, IsTheRelativeRotationAngleInDegrees) {
  const auto a = rotation_x(10 * kDeg), b = rotation_x(40 * kDeg);
  EXPECT_NEAR(angle_error_deg(a, b).item<double>(), 30.0, 1e-9);
  EXPECT_NEAR(angle_error_deg(a, a).item<double>(), 0.0, 1e-6);
}

TEST(Jerk, IsSixTimesTheCubicCoefficient) {
  // x(t) = 2·t³ m, t = frame/fps: the third difference is exactly 6·2·h³, jerk = 12 m/s³.
  const double fps = 30;
  const auto t = at::arange(10, at::kDouble) / fps;
  auto pos = at::zeros({10, 1, 3}, at::kDouble);
  pos.select(2, 0).select(1, 0).copy_(2 * t.pow(3));
  const auto j = jerk(pos, fps);
  ASSERT_EQ(j.sizes(), (at::IntArrayRef{7, 1}));
  EXPECT_TRUE(at::allclose(j, at::full({7, 1}, 12.0, at::kDouble), 1e-7, 1e-7)) << j;
  EXPECT_EQ(jerk(pos.narrow(0, 0, 3), fps).size(0), 0);
}

TEST(WindowTranslationError, MeasuresDriftPerWindow) {
  // Prediction drifts 0.1 m/s along x, GT stands still: every 1-s window errs 10 cm.
  const int64_t frames = 75;
  auto p = at::zeros({frames, 3}, at::kDouble);
  p.select(1, 0).copy_(at::arange(frames, at::kDouble) * (0.1 / 30));
  const auto g = at::zeros({frames, 3}, at::kDouble);
  const auto te = window_translation_error_cm(p, g, 30);
  ASSERT_EQ(te.sizes(), (at::IntArrayRef{45, 1}));
  EXPECT_TRUE(at::allclose(te, at::full({45, 1}, 10.0, at::kDouble), 1e-9, 1e-9));
  EXPECT_EQ(window_translation_error_cm(p, g, 75).size(0), 0);
}

TEST(DistancePairs, KeepsTheFirstStartOfEachEnd) {
  // d = 0, .5, 1, 1.25, 2, 2.25; w = 1: (0,2); start 1 reaches 1 at frame 4; start 2 also ends
  // at 4 (dropped); start 3 at 5; start 4 never.
  const auto d = at::tensor({0.0, 0.5, 1.0, 1.25, 2.0, 2.25}, at::kDouble);
  const auto pairs = distance_pairs(d, 1.0);
  const std::vector<std::pair<int64_t, int64_t>> expected = {{0, 2}, {1, 4}, {3, 5}};
  EXPECT_EQ(pairs, expected);
  EXPECT_TRUE(distance_pairs(d, 3.0).empty());
}

TEST(PathLength, AccumulatesStepLengths) {
  const auto g =
      at::tensor({0.0, 0.0, 0.0, 3.0, 4.0, 0.0, 3.0, 4.0, 1.0}, at::kDouble).view({3, 3});
  EXPECT_TRUE(at::allclose(path_length(g), at::tensor({0.0, 5.0, 6.0}, at::kDouble)));
}

TEST(CumulativeTranslationError, IsTheScaleErrorTimesTheDistance) {
  // GT walks 1.5 m/s along a straight line, the prediction 10 % too far: every pair errs
  // 0.1·Δd, normalised to w -> 0.1·w m.
  const int64_t frames = 200;
  auto g = at::zeros({frames, 3}, at::kDouble);
  g.select(1, 2).copy_(at::arange(frames, at::kDouble) * (1.5 / 30));
  const auto p = g * 1.1;
  for (const double w : {1.0, 3.0, 7.0}) {
    const auto r = cumulative_translation_error(p, g, w);
    EXPECT_GT(r.pairs, 0);
    EXPECT_NEAR(r.error_m, 0.1 * w, 1e-9) << "w = " << w;
  }
  // 200 frames cover 9.95 m: no pair for 10 m.
  const auto none = cumulative_translation_error(p, g, 10.0);
  EXPECT_EQ(none.pairs, 0);
  EXPECT_TRUE(std::isnan(none.error_m));
}

TEST(FootPlausibility, SkatingCountsContactPairsAndPenetrationTheLowestFoot) {
  // Heights above the floor (m) and x positions per frame at 30 fps. Left: always within 5 cm
  // (frame 2 is 2 cm below the floor), 1 cm per frame -> 3 pairs at 0.01·30·100 = 30 cm/s. Right:
  // in contact at frames 1 and 2 only, 2 cm between them -> one pair at 60 cm/s; its fast moves out
  // of contact do not count. Mean (3·30 + 60)/4 = 37.5, unbiased std sqrt(675/3) = 15.
  const double floor = 1.0;
  const double left_y[] = {0.01, 0.01, -0.02, 0.01}, left_x[] = {0, 0.01, 0.02, 0.03};
  const double right_y[] = {0.2, 0.04, 0.04, 0.2}, right_x[] = {0, 0, 0.02, 0.5};
  auto feet = at::zeros({4, 2, 3}, at::kDouble);
  for (int t = 0; t < 4; ++t) {
    feet[t][0][0] = left_x[t];
    feet[t][0][1] = floor + left_y[t];
    feet[t][1][0] = right_x[t];
    feet[t][1][1] = floor + right_y[t];
    feet[t][1][2] = 0.3;  // a constant z costs nothing
  }
  const auto r = foot_plausibility(feet, floor, 30, 0.05, 0.001);
  EXPECT_NEAR(r.skating_cm_s.mean, 37.5, 1e-9);
  EXPECT_NEAR(r.skating_cm_s.std, 15.0, 1e-9);
  // Depth per frame: 2 cm at frame 2 only -> mean 0.5 cm, 25 % of the frames.
  EXPECT_NEAR(r.penetration_cm.mean, 0.5, 1e-9);
  EXPECT_NEAR(r.penetration_frames_pct.mean, 25.0, 1e-9);
  // Without a floor the lowest foot (2 cm lower) is the floor: nothing penetrates, and the right
  // foot's frames 1 and 2 (now 6 cm above it) leave contact: only the left's 30 cm/s remain.
  const auto own = foot_plausibility(feet, kNaN, 30, 0.05, 0.001);
  EXPECT_NEAR(own.penetration_cm.mean, 0.0, 1e-12);
  EXPECT_NEAR(own.penetration_frames_pct.mean, 0.0, 1e-12);
  EXPECT_NEAR(own.skating_cm_s.mean, 30.0, 1e-9);
  // No foot near the floor: skating undefined.
  const auto high = foot_plausibility(feet, floor - 1, 30, 0.05, 0.001);
  EXPECT_TRUE(std::isnan(high.skating_cm_s.mean));
}

class EvaluateItem : public ::testing::Test {
 protected:
  std::shared_ptr<const body::BodyModel> body_ = body::testing::make_test_body();
};

TEST_F(EvaluateItem, RotatedKneeGivesKnownAngleAndPositionErrors) {
  // Prediction bends the left knee (joint 4) by 30° about x. Local error: 30° at joint 4 only.
  // Global error: joint 4 and its (ignored, hence rigid) descendants 7 and 10: 3·30°.
  // Position error: chord 2·sin(15°) times the bone lengths perpendicular to x:
  // |j7 − j4| = 0.37, |j10 − j4| = |(0, −0.43, 0.1)| = sqrt(0.1949).
  const int64_t frames = 5;
  auto pose_p = identity_pose(frames);
  pose_p.select(1, 4).copy_(rotation_x(30 * kDeg).expand({frames, 3, 3}));
  const auto pose_t = identity_pose(frames);
  const auto tran = at::zeros({frames, 3}, at::kDouble);
  const auto e = evaluate_item(*body_, pose_p, tran, pose_t, tran, MetricOptions());
  EXPECT_NEAR(e.lae_deg.mean, 30.0 / 24, 1e-6);
  EXPECT_NEAR(e.gae_deg.mean, 90.0 / 24, 1e-6);
  const double chord = 2 * std::sin(15 * kDeg);
  const double je = chord * (0.37 + std::sqrt(0.1949)) / 24;
  EXPECT_NEAR(e.je_m.mean, je, 1e-6);
  EXPECT_NEAR(e.je_m.std, 0.0, 1e-9);  // the same error every frame
  // Each test-body vertex is rigid to its joint and offset along x, the rotation axis: the 48
  // vertices err exactly as their 24 joints.
  EXPECT_NEAR(e.ve_m.mean, je, 1e-6);
  // Mask [1, 2, 16, 17] (D5): joint 4 is outside, so the masked rows are 0.
  EXPECT_NEAR(e.mlae_deg.mean, 0.0, 1e-6);
  EXPECT_NEAR(e.mgae_deg.mean, 0.0, 1e-6);
  EXPECT_NEAR(e.root_orientation_deg.mean, 0.0, 1e-6);
  EXPECT_EQ(e.frames, frames);
}

TEST_F(EvaluateItem, VertexErrorIsChunkedExactly) {
  // Angles vary per frame so the std is non-zero; chunks of 2 frames must give the same mean and
  // std as the joints (each vertex errs as its joint, see above).
  const int64_t frames = 7;
  auto pose_p = identity_pose(frames);
  for (int64_t f = 0; f < frames; ++f)
    pose_p.select(1, 4)[f].copy_(rotation_x((10.0 + 7 * f) * kDeg));
  const auto pose_t = identity_pose(frames);
  const auto tran = at::zeros({frames, 3}, at::kDouble);
  MetricOptions options;
  options.chunk_frames = 2;
  const auto e = evaluate_item(*body_, pose_p, tran, pose_t, tran, options);
  EXPECT_GT(e.je_m.std, 1e-3);
  EXPECT_NEAR(e.ve_m.mean, e.je_m.mean, 1e-9);
  EXPECT_NEAR(e.ve_m.std, e.je_m.std, 1e-9);
}

TEST_F(EvaluateItem, ConstantTranslationOffsetCostsNothing) {
  const int64_t frames = 40;
  const auto pose = identity_pose(frames);
  auto tran_t = at::zeros({frames, 3}, at::kDouble);
  tran_t.select(1, 0).copy_(at::arange(frames, at::kDouble) * 0.05);
  const auto tran_p = tran_t + at::tensor({1.0, 2.0, 3.0}, at::kDouble);
  const auto e = evaluate_item(*body_, pose, tran_p, pose, tran_t, MetricOptions());
  EXPECT_NEAR(e.je_m.mean, 0.0, 1e-9);
  EXPECT_NEAR(e.ve_m.mean, 0.0, 1e-9);
  EXPECT_NEAR(e.te_cm.mean, 0.0, 1e-9);
  ASSERT_EQ(e.cumulative.size(), 7u);
  EXPECT_NEAR(e.cumulative[0].error_m, 0.0, 1e-9);  // 1.95 m travelled: pairs for 1 m only
  EXPECT_TRUE(std::isnan(e.cumulative[1].error_m));
}

TEST_F(EvaluateItem, RootOrientationIsMeasuredBeforeTheReset) {
  // D9: a 45° root error shows only in the added metric; the root-relative metrics ignore it.
  const int64_t frames = 4;
  auto pose_p = identity_pose(frames);
  pose_p.select(1, 0).copy_(
      core::axis_angle_to_matrix(at::tensor({0.0, 45 * kDeg, 0.0}, at::kDouble))
          .expand({frames, 3, 3}));
  const auto pose_t = identity_pose(frames);
  const auto tran = at::zeros({frames, 3}, at::kDouble);
  const auto e = evaluate_item(*body_, pose_p, tran, pose_t, tran, no_vertices());
  EXPECT_NEAR(e.root_orientation_deg.mean, 45.0, 1e-6);
  EXPECT_NEAR(e.gae_deg.mean, 0.0, 1e-6);
  EXPECT_NEAR(e.je_m.mean, 0.0, 1e-9);
}

TEST_F(EvaluateItem, CompatMaskSeesTheRightKnee) {
  // D5: right knee (5) by 30°. Default mask [1, 2, 16, 17]: 0; compat [2, 5, 16, 20]: 30/4 for
  // both masked angle rows (joint 5's descendants 8, 11 are outside both masks).
  const int64_t frames = 3;
  auto pose_p = identity_pose(frames);
  pose_p.select(1, 5).copy_(rotation_x(30 * kDeg).expand({frames, 3, 3}));
  const auto pose_t = identity_pose(frames);
  const auto tran = at::zeros({frames, 3}, at::kDouble);
  auto fixed = no_vertices();
  auto original = MetricOptions::for_mode(true);
  original.vertices = false;
  const auto a = evaluate_item(*body_, pose_p, tran, pose_t, tran, fixed);
  const auto b = evaluate_item(*body_, pose_p, tran, pose_t, tran, original);
  EXPECT_NEAR(a.mgae_deg.mean, 0.0, 1e-6);
  EXPECT_NEAR(b.mgae_deg.mean, 7.5, 1e-6);
  EXPECT_NEAR(b.mlae_deg.mean, 7.5, 1e-6);
  const auto& keys = reported_metrics(true);
  EXPECT_NEAR(reported_values(b, true, true)[index_of(keys, "sip_deg")].mean, 7.5, 1e-6);
  EXPECT_NEAR(reported_values(a, false, true)[index_of(reported_metrics(false), "sip_deg")].mean,
              0.0, 1e-6);
}

TEST_F(EvaluateItem, JitterWithTranslationDiffersBetweenModes) {
  // Still pose, translation x = 2·t³: jerk 12 m/s³ at every joint with translation, 0 without.
  // D7: default "jitter" is the pose-only value, compat's the with-translation one.
  const int64_t frames = 12;
  const auto pose = identity_pose(frames);
  auto tran_p = at::zeros({frames, 3}, at::kDouble);
  tran_p.select(1, 0).copy_(2 * (at::arange(frames, at::kDouble) / 30).pow(3));
  const auto tran_t = at::zeros({frames, 3}, at::kDouble);
  const auto e = evaluate_item(*body_, pose, tran_p, pose, tran_t, no_vertices());
  EXPECT_NEAR(e.jkp_m_s3.mean, 12.0, 1e-6);
  EXPECT_NEAR(e.jkp_pose_m_s3.mean, 0.0, 1e-6);
  const auto& fixed = reported_metrics(false);
  const auto& original = reported_metrics(true);
  const auto vf = reported_values(e, false, true);
  const auto vo = reported_values(e, true, true);
  EXPECT_NEAR(vf[index_of(fixed, "jitter_m_s3")].mean, 0.0, 1e-6);
  EXPECT_NEAR(vf[index_of(fixed, "jitter_pose_100m_s3")].mean, 0.0, 1e-6);
  EXPECT_NEAR(vf[index_of(fixed, "jitter_with_translation_100m_s3")].mean, 0.12, 1e-8);
  EXPECT_NEAR(vo[index_of(original, "jitter_100m_s3")].mean, 0.12, 1e-8);
  EXPECT_NEAR(vo[index_of(original, "jitter_m_s3")].mean, 12.0, 1e-6);
}

TEST_F(EvaluateItem, TranslationErrorOverWindows) {
  // Prediction drifts 0.1 m/s: 10 cm per 1-s window, 20 cm per 2-s window; 75 frames have no
  // 3-s window.
  const int64_t frames = 75;
  const auto pose = identity_pose(frames);
  auto tran_p = at::zeros({frames, 3}, at::kDouble);
  tran_p.select(1, 0).copy_(at::arange(frames, at::kDouble) * (0.1 / 30));
  const auto tran_t = at::zeros({frames, 3}, at::kDouble);
  const auto e = evaluate_item(*body_, pose, tran_p, pose, tran_t, no_vertices());
  EXPECT_NEAR(e.te_cm.mean, 10.0, 1e-9);
  EXPECT_NEAR(e.te_by_window_cm[0].mean, 10.0, 1e-9);
  EXPECT_NEAR(e.te_by_window_cm[1].mean, 20.0, 1e-9);
  EXPECT_TRUE(std::isnan(e.te_by_window_cm[2].mean));
  EXPECT_NEAR(e.je_m.mean, 0.0, 1e-9);  // root alignment removes the drift
}

TEST_F(EvaluateItem, TranslationMetricsAreNotApplicableWithoutGroundTruthTranslation) {
  // D8: default reports translation metrics as n/a (NaN) on data without GT translation;
  // compat reports them as the original.
  const int64_t frames = 40;
  const auto pose = identity_pose(frames);
  auto tran_p = at::zeros({frames, 3}, at::kDouble);
  tran_p.select(1, 0).copy_(at::arange(frames, at::kDouble) * (0.1 / 30));
  const auto e = evaluate_item(*body_, pose, tran_p, pose, at::zeros({frames, 3}, at::kDouble),
                               MetricOptions());
  for (const bool compat : {false, true}) {
    const auto& metrics = reported_metrics(compat);
    const auto values = reported_values(e, compat, /*has_translation=*/false);
    for (size_t i = 0; i < metrics.size(); ++i) {
      const bool na = !compat && metrics[i].needs_translation;
      EXPECT_EQ(std::isnan(values[i].mean), na) << metrics[i].key << " compat " << compat;
    }
    EXPECT_NEAR(values[index_of(metrics, "mpjpe_cm")].mean, 0.0, 1e-9);
  }
  EXPECT_NEAR(
      reported_values(e, true, false)[index_of(reported_metrics(true), "translation_error_cm")]
          .mean,
      10.0, 1e-9);
}

TEST_F(EvaluateItem, MaskedAngularErrorRowFollowsD6) {
  // Right hip (2) by 30° under the compat mask [2, 5, 16, 20]: the local row sees joint 2 only
  // (30/4), the global row joint 2 and its descendant 5 (60/4).
  const int64_t frames = 3;
  auto pose_p = identity_pose(frames);
  pose_p.select(1, 2).copy_(rotation_x(30 * kDeg).expand({frames, 3, 3}));
  const auto pose_t = identity_pose(frames);
  const auto tran = at::zeros({frames, 3}, at::kDouble);
  auto options = MetricOptions::for_mode(true);
  options.vertices = false;
  const auto e = evaluate_item(*body_, pose_p, tran, pose_t, tran, options);
  EXPECT_NEAR(e.mlae_deg.mean, 7.5, 1e-6);   // joint 2 only
  EXPECT_NEAR(e.mgae_deg.mean, 15.0, 1e-6);  // joints 2 and 5
  // Compat prints row 9 as "Masked Angular Error"; the default prints row 8.
  EXPECT_NEAR(
      reported_values(e, true, true)[index_of(reported_metrics(true), "masked_angular_error_deg")]
          .mean,
      15.0, 1e-6);
  EXPECT_NEAR(
      reported_values(e, false, true)[index_of(reported_metrics(false), "masked_angular_error_deg")]
          .mean,
      7.5, 1e-6);
}

TEST_F(EvaluateItem, RejectsMismatchedLengths) {
  const auto pose = identity_pose(5);
  const auto tran = at::zeros({5, 3}, at::kDouble);
  try {
    evaluate_item(*body_, identity_pose(4), tran, pose, tran, MetricOptions());
    FAIL() << "expected an error";
  } catch (const Error& err) {
    EXPECT_EQ(err.kind(), Error::Kind::kBadInput);
    EXPECT_NE(std::string(err.what()).find("predicted pose"), std::string::npos) << err.what();
  }
}

TEST_F(EvaluateItem, PlausibilityMeasuresThePredictedFeetInTheWorld) {
  // GT stands still on the floor; the prediction has the same pose but slides 1 cm per frame in x
  // (30 cm/s at 30 fps) and sits 3 cm lower. The root-aligned errors do not see either (the root
  // alignment removes constant and sliding offsets); skating and penetration do.
  const int64_t frames = 10;
  const auto pose = identity_pose(frames);
  const auto rest = body::rest_shape(*body_, at::Tensor()).joints.to(at::kDouble);
  const double foot_y = std::min(rest[10][1].item<double>(), rest[11][1].item<double>());
  auto tran_p = at::zeros({frames, 3}, at::kDouble);
  tran_p.select(1, 0).copy_(at::arange(frames, at::kDouble) * 0.01);
  tran_p.select(1, 1).fill_(-0.03);
  const auto tran_t = at::zeros({frames, 3}, at::kDouble);
  MetricOptions options = no_vertices();
  options.floor_y = foot_y;
  const auto e = evaluate_item(*body_, pose, tran_p, pose, tran_t, options);
  EXPECT_NEAR(e.je_m.mean, 0.0, 1e-9);
  EXPECT_NEAR(e.plausibility.skating_cm_s.mean, 30.0, 1e-6);
  EXPECT_NEAR(e.plausibility.penetration_cm.mean, 3.0, 1e-6);
  EXPECT_NEAR(e.plausibility.penetration_frames_pct.mean, 100.0, 1e-9);
  EXPECT_NEAR(e.gt_plausibility.skating_cm_s.mean, 0.0, 1e-9);
  EXPECT_NEAR(e.gt_plausibility.penetration_cm.mean, 0.0, 1e-9);
  // The root orientation counts (the raw pose, not the evaluator's root reset): a predicted root
  // turned 180° about z puts the feet above the root, far off the floor: no contact, no skating.
  auto flipped = pose.clone();
  flipped.select(1, 0).copy_(
      core::axis_angle_to_matrix(at::tensor({0.0, 0.0, core::kPi}, at::kDouble))
          .expand({frames, 3, 3}));
  const auto f = evaluate_item(*body_, flipped, tran_p, pose, tran_t, options);
  EXPECT_TRUE(std::isnan(f.plausibility.skating_cm_s.mean));
  EXPECT_NEAR(f.plausibility.penetration_cm.mean, 0.0, 1e-9);
  // Reported in both modes, also without GT translation (they measure the prediction alone).
  for (const bool compat : {false, true}) {
    const auto& metrics = reported_metrics(compat);
    const auto values = reported_values(e, compat, /*has_translation=*/false);
    const int skating = index_of(metrics, "foot_skating_cm_s");
    EXPECT_TRUE(metrics[static_cast<size_t>(skating)].in_table);
    EXPECT_NEAR(values[static_cast<size_t>(skating)].mean, 30.0, 1e-6);
    EXPECT_NEAR(values[static_cast<size_t>(index_of(metrics, "ground_penetration_cm"))].mean, 3.0,
                1e-6);
    EXPECT_NEAR(
        values[static_cast<size_t>(index_of(metrics, "ground_penetration_frames_pct"))].mean, 100.0,
        1e-9);
    EXPECT_NEAR(values[static_cast<size_t>(index_of(metrics, "gt_foot_skating_cm_s"))].mean, 0.0,
                1e-9);
  }
}

TEST(MetricOptions, RejectsBadValues) {
  MetricOptions o;
  o.fps = 0;
  EXPECT_THROW(o.validate(), Error);
  o = MetricOptions();
  o.joint_mask = {24};
  EXPECT_THROW(o.validate(), Error);
  o = MetricOptions();
  o.distances_m = {-1};
  EXPECT_THROW(o.validate(), Error);
  o = MetricOptions();
  o.contact_height_m = 0;
  EXPECT_THROW(o.validate(), Error);
  o = MetricOptions();
  o.penetration_tolerance_m = -0.1;
  EXPECT_THROW(o.validate(), Error);
  o = MetricOptions();
  o.floor_y = INFINITY;
  EXPECT_THROW(o.validate(), Error);
  EXPECT_NO_THROW(MetricOptions::for_mode(true).validate());
}

}  // namespace
}  // namespace mp::eval
