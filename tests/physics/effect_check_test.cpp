// Effect check: on generated motions with noise on the network outputs the
// refinement lowers jitter and does not raise foot-floor penetration; golden values of the metrics.
#include "physics/effect_check.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "physics/physics_fixtures.h"
#include "physics/synthetic_motion.h"

namespace mp::physics {
namespace {

using testing::test_character;

PhysicsEffect run_effect(SyntheticMotionKind kind) {
  SyntheticMotionOptions options;
  options.kind = kind;
  options.frames = 120;
  const SyntheticMotion motion = synthetic_motion(test_character(), options);
  const PhysicsOptimizer optimizer(test_character(), OptimizerOptions());
  return evaluate_physics_effect(optimizer, motion.input, motion.translation, &motion.clean_pose);
}

void print_effect(const char* name, const PhysicsEffect& e) {
  std::printf(
      "%s: jitter %.0f -> %.0f m/s^3 (%+.0f%%), penetration mean %.2f -> %.2f mm, max %.1f -> %.1f "
      "mm, "
      "pose change %.2f deg, pose error %.2f -> %.2f deg\n",
      name, e.before.jitter_mps3, e.after.jitter_mps3, 100 * e.jitter_change,
      1e3 * e.before.penetration_mean_m, 1e3 * e.after.penetration_mean_m,
      1e3 * e.before.penetration_max_m, 1e3 * e.after.penetration_max_m, e.pose_change_deg,
      e.pose_error_before_deg, e.pose_error_after_deg);
}

TEST(PhysicsEffect, ReducesJitterWithoutRaisingPenetrationWhenStanding) {
  const PhysicsEffect e = run_effect(SyntheticMotionKind::kStanding);
  print_effect("standing", e);
  EXPECT_LT(e.jitter_change, -0.3);  // the PIP paper: about −30%
  EXPECT_LE(e.after.penetration_mean_m, e.before.penetration_mean_m);
  EXPECT_LE(e.after.penetration_max_m, e.before.penetration_max_m);
  EXPECT_LT(e.pose_error_after_deg, e.pose_error_before_deg);  // noise is filtered, not added
  EXPECT_EQ(e.stats.qp_fallbacks, 0);
  EXPECT_EQ(e.stats.passed_through, 0);
}

TEST(PhysicsEffect, ReducesJitterWithoutRaisingPenetrationWhenStepping) {
  const PhysicsEffect e = run_effect(SyntheticMotionKind::kStepping);
  print_effect("stepping", e);
  EXPECT_LT(e.jitter_change, -0.3);
  EXPECT_LE(e.after.penetration_mean_m, e.before.penetration_mean_m);
  EXPECT_LE(e.after.penetration_max_m, e.before.penetration_max_m);
  EXPECT_LT(e.pose_error_after_deg, e.pose_error_before_deg);
  EXPECT_EQ(e.stats.qp_fallbacks, 0);
}

TEST(MotionQuality, JitterOfCubicTranslationIsSixTimesItsCoefficient) {
  // Root path z = a·t³ with the rest pose: every joint has jerk 6a, so jitter = 6a exactly
  // (p[t+3] − 3p[t+2] + 3p[t+1] − p[t] = 6a·h³ for step h, times fps³ = h⁻³).
  const double a = 0.5, fps = 30;
  std::vector<Pose> poses(10);
  std::vector<Eigen::Vector3d> translations(10);
  for (size_t f = 0; f < poses.size(); ++f) {
    poses[f].fill(Eigen::Matrix3d::Identity());
    const double t = static_cast<double>(f) / fps;
    translations[f] = Eigen::Vector3d(0, 0, a * t * t * t);
  }
  const MotionQuality q =
      measure_motion_quality(test_character(), poses, translations, fps, testing::test_foot_y());
  EXPECT_NEAR(q.jitter_mps3, 6 * a, 1e-9);
  EXPECT_EQ(q.penetration_mean_m, 0);
}

TEST(MotionQuality, PenetrationIsFootDepthBelowFloor) {
  // Rest pose lowered by 4 cm, then 2 cm: with the floor at the rest foot height, the feet are 4
  // and 2 cm below it.
  std::vector<Pose> poses(2);
  for (auto& p : poses) p.fill(Eigen::Matrix3d::Identity());
  const std::vector<Eigen::Vector3d> translations{Eigen::Vector3d(0, -0.04, 0),
                                                  Eigen::Vector3d(0, -0.02, 0)};
  const MotionQuality q =
      measure_motion_quality(test_character(), poses, translations, 30, testing::test_foot_y());
  EXPECT_NEAR(q.penetration_mean_m, 0.03, 1e-12);
  EXPECT_NEAR(q.penetration_max_m, 0.04, 1e-12);
  EXPECT_EQ(q.jitter_mps3, 0);  // fewer than 4 frames
}

}  // namespace
}  // namespace mp::physics
