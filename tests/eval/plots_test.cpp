// SVG plots of a hand-made EvalReport: one bar per group and metric, one line per group, and a
// note instead of lines where translation is n/a.
#include "eval/plots.h"

#include <gtest/gtest.h>

#include <string>

#include "eval/eval_fixtures.h"

namespace mp::eval {
namespace {

using testing::count;
using testing::make_report;

TEST(ReportSvg, DrawsBarsAndLines) {
  const auto r = make_report(true);
  const auto bars = svg_combo_errors(r);
  EXPECT_EQ(bars.rfind("<svg", 0), 0u);
  EXPECT_NE(bars.find("</svg>"), std::string::npos);
  EXPECT_EQ(count(bars, "<rect x="), 2u * 3u);  // 2 metrics × (2 combos + mean)
  const auto distance = svg_translation_vs_distance(r);
  EXPECT_EQ(count(distance, "<polyline"), 3u);
  EXPECT_NE(distance.find("distance travelled (m)"), std::string::npos);
  const auto na = svg_translation_vs_distance(make_report(false));
  EXPECT_EQ(count(na, "<polyline"), 0u);
  EXPECT_NE(na.find("n/a"), std::string::npos);
}

}  // namespace
}  // namespace mp::eval
