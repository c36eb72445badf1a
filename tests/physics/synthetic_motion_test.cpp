// Generated motions of the effect check and the benchmark: frame count, floor contact, validation.
#include "physics/synthetic_motion.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "physics/test_character.h"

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

TEST(SyntheticRestJoints, StandsOnTheFloorAtMinus093) {
  const RestJoints rest = synthetic_rest_joints();
  EXPECT_EQ(rest.row(0), Eigen::RowVector3d::Zero());
  EXPECT_DOUBLE_EQ(rest.col(1).minCoeff(), -0.93);  // the feet (10, 11)
}

}  // namespace
}  // namespace mp::physics
