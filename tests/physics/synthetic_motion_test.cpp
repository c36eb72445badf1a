// Generated motions of the effect check and the benchmark: frame count, floor contact, validation.
#include "physics/synthetic_motion.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "body/builtin_skeleton.h"
#include "core/error.h"
#include "physics/physics_fixtures.h"

namespace mp::physics {
namespace {

using testing::test_character;

TEST(SyntheticMotion, StartsOnTheFloorWithContactLabels) {
  SyntheticMotionOptions options;
  options.kind = SyntheticMotionKind::kStepping;
  options.frames = 40;
  const SyntheticMotion motion = synthetic_motion(test_character(), options);
  ASSERT_EQ(motion.input.size(), 40u);
  EXPECT_GT(motion.input[0].contact_logits.minCoeff(), 0);  // both feet down at t = 0
  bool lifted = false;
  for (const auto& in : motion.input) lifted = lifted || in.contact_logits.minCoeff() < 0;
  EXPECT_TRUE(lifted);
  options.frames = 3;
  EXPECT_THROW(synthetic_motion(test_character(), options), Error);
}

TEST(SyntheticMotion, StandingKeepsBothFeetDownAndTranslationZero) {
  const SyntheticMotion motion = synthetic_motion(test_character(), SyntheticMotionOptions());
  ASSERT_EQ(motion.input.size(), 150u);
  for (size_t f = 0; f < motion.input.size(); ++f) {
    EXPECT_GT(motion.input[f].contact_logits.minCoeff(), 0) << "frame " << f;
    EXPECT_EQ(motion.translation[f], Eigen::Vector3d::Zero());
  }
}

TEST(BuiltinRestJoints, AreTheBuiltInBodysJointsWithTheFeetLowest) {
  const RestJoints rest = builtin_rest_joints();
  const auto& body_joints = body::builtin_rest_joints();
  for (int j = 0; j < kNumSmplJoints; ++j) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(rest(j, a), body_joints[static_cast<size_t>(j)][static_cast<size_t>(a)]);
    }
  }
  EXPECT_EQ(rest.row(0), Eigen::RowVector3d::Zero());
  // The foot joints (10, 11) are the lowest, mirror images, about 0.94 m below the root.
  EXPECT_EQ(rest.col(1).minCoeff(), std::min(rest(10, 1), rest(11, 1)));
  EXPECT_NEAR(rest(10, 1), rest(11, 1), 1e-6);
  EXPECT_NEAR(rest(10, 0), -rest(11, 0), 1e-6);
  EXPECT_NEAR(rest(10, 1), -0.94, 0.02);
  // Left at +x, arms along ±x (T-pose).
  EXPECT_GT(rest(16, 0), 0.1);
  EXPECT_LT(rest(17, 0), -0.1);
}

}  // namespace
}  // namespace mp::physics
