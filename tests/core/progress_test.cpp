// Duration formatting and counting of the progress reporter.
#include "core/progress.h"

#include <gtest/gtest.h>

namespace mp::core {
namespace {

TEST(FormatDuration, UsesSecondsMinutesHours) {
  EXPECT_EQ(format_duration(3.24), "3.2s");
  EXPECT_EQ(format_duration(80), "1m20s");
  EXPECT_EQ(format_duration(2 * 3600 + 5 * 60), "2h05m");
  EXPECT_EQ(format_duration(-1), "?");
}

TEST(Progress, CountsAdvances) {
  set_progress_mode(ProgressMode::kNever);
  Progress progress("test", 10, "items");
  progress.advance(3);
  progress.advance();
  EXPECT_EQ(progress.count(), 4);
  set_progress_mode(ProgressMode::kAuto);
}

}  // namespace
}  // namespace mp::core
