// Combo switching (D19): the active slots decide the combo; untrained sets pause.
#include "live/combo_tracker.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace mp::live {
namespace {

std::array<bool, 5> slots(std::initializer_list<int> on) {
  std::array<bool, 5> a{};
  for (int s : on) a[s] = true;
  return a;
}

TEST(ComboTracker, FollowsTheActiveSlots) {
  ComboTracker t;
  EXPECT_TRUE(t.update(slots({0, 3})));
  ASSERT_TRUE(t.combo());
  EXPECT_EQ(t.combo()->name, "lw_rp");
  EXPECT_FALSE(t.update(slots({0, 3})));
  EXPECT_TRUE(t.update(slots({0, 3, 4})));  // earbuds join
  EXPECT_EQ(t.combo()->name, "lw_rp_h");
  EXPECT_TRUE(t.update(slots({3})));  // the watch and earbuds leave
  EXPECT_EQ(t.combo()->name, "rp");
}

TEST(ComboTracker, PausesOnASetThatIsNotTrained) {
  ComboTracker t;
  EXPECT_TRUE(t.update(slots({0, 1})));  // two watches, no phone
  EXPECT_FALSE(t.combo());
  EXPECT_EQ(t.reason(), "slots lw_rw are not a trained combo");
  EXPECT_TRUE(t.update(slots({})));
  EXPECT_EQ(t.reason(), "no device");
  EXPECT_TRUE(t.update(slots({1, 2})));
  EXPECT_EQ(t.combo()->name, "rw_lp");
}

TEST(ComboTracker, FixedComboRunsOnlyWhileItsSlotsDeliver) {
  ComboTracker t("lw_rp");
  t.update(slots({0, 3, 4}));  // extra earbuds ignored
  ASSERT_TRUE(t.combo());
  EXPECT_EQ(t.combo()->name, "lw_rp");
  EXPECT_TRUE(t.update(slots({3, 4})));
  EXPECT_FALSE(t.combo());
  EXPECT_EQ(t.reason(), "combo lw_rp needs lw");
  EXPECT_THROW(ComboTracker("lw_rw"), Error);
}

}  // namespace
}  // namespace mp::live
