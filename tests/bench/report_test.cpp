// The report of `mobileposer bench`: its JSON parses, keys carry units, a figure without samples
// is null.
#include "bench/report.h"

#include <gtest/gtest.h>

#include "core/json.h"

namespace mp::bench {
namespace {

using core::parse_json;

TEST(BenchmarkReport, JsonParsesWithUnitKeysAndNullForAFigureWithoutSamples) {
  BenchmarkReport r;
  r.title = "bench \"x\"";
  r.machine = "cpu\nline";
  r.figures.push_back({"offline", "offline_frames_per_s", "frames/s", {100, 110, 120}, ""});
  r.figures.push_back({"never ran", "missing_ms_median", "ms", {}, ""});
  const auto j = parse_json(r.json(), "bench");
  EXPECT_EQ(j["title"], "bench \"x\"");
  EXPECT_EQ(j["machine"], "cpu\nline");
  EXPECT_DOUBLE_EQ(j["offline_frames_per_s"].get<double>(), 110.0);
  EXPECT_DOUBLE_EQ(j["offline_frames_per_s_sd"].get<double>(), 10.0);
  EXPECT_TRUE(j["missing_ms_median"].is_null());
}

}  // namespace
}  // namespace mp::bench
