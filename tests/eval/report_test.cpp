// Reports from a hand-made EvalReport: metrics.json structure and values, n/a as null, markdown
// and CSV tables, files written atomically.
#include "eval/report.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/json.h"
#include "eval/eval_fixtures.h"

namespace mp::eval {
namespace {

using testing::count;
using testing::make_report;

namespace fs = std::filesystem;

TEST(ReportJson, HasTheDocumentedStructureAndValues) {
  const auto r = make_report(true);
  const auto json = core::parse_json(report_json(r), "metrics.json");
  const std::vector<std::string> top = {
      "combos",         "mean",        "frames",          "sequences", "items",   "skipped",
      "not_applicable", "distances_m", "time_windows_s",  "dataset",   "source",  "weights",
      "body_model",     "fps",         "has_translation", "online",    "physics", "compat"};
  std::vector<std::string> keys;
  for (const auto& [key, value] : json.items()) keys.push_back(key);
  EXPECT_EQ(keys, top);
  ASSERT_EQ(json["combos"].size(), 2u);
  EXPECT_TRUE(json["combos"].contains("lw_rp"));
  EXPECT_TRUE(json["combos"].contains("rp"));
  EXPECT_EQ(json["frames"], 40);
  EXPECT_EQ(json["sequences"], 1);
  EXPECT_EQ(json["items"], 2);
  EXPECT_EQ(json["dataset"], "data.h5");
  EXPECT_EQ(json["weights"], "w.pth");
  EXPECT_EQ(json["body_model"], "builtin");
  EXPECT_DOUBLE_EQ(json["fps"].get<double>(), 30);
  EXPECT_EQ(json["has_translation"], true);
  EXPECT_EQ(json["online"], false);
  EXPECT_EQ(json["distances_m"], core::Json(r.distances_m));
  EXPECT_EQ(json["time_windows_s"].size(), 10u);
  EXPECT_TRUE(json["not_applicable"].is_array() && json["not_applicable"].empty());
  ASSERT_EQ(json["skipped"].size(), 1u);
  EXPECT_EQ(json["skipped"][0]["sequence"], "seq1.npz");
  EXPECT_EQ(json["skipped"][0]["combo"], "rp");
  EXPECT_EQ(json["skipped"][0]["reason"], "IMU input not finite (all 40 frames)");

  // Mean over the two items: MPJRE (10 + 20) / 2, MPJPE 0.05 m = 5 cm, TE (4 + 8) / 2.
  const auto& mean = json["mean"];
  EXPECT_DOUBLE_EQ(mean["mpjre_deg"].get<double>(), 15);
  EXPECT_DOUBLE_EQ(mean["mpjpe_cm"].get<double>(), 5);
  EXPECT_DOUBLE_EQ(mean["translation_error_cm"].get<double>(), 6);
  EXPECT_DOUBLE_EQ(mean["std"]["mpjre_deg"].get<double>(), 1);  // mean of the items' std
  EXPECT_EQ(mean["counts"]["mpjre_deg"], 2);
  EXPECT_EQ(mean["items"], 2);
  EXPECT_DOUBLE_EQ(json["combos"]["rp"]["mpjre_deg"].get<double>(), 20);
  EXPECT_EQ(json["combos"]["rp"]["items"], 1);
  // Cumulative: 1, 2, 3 cm, then null where no item had pairs.
  const auto& cumulative = mean["cumulative_translation_error_cm"];
  ASSERT_EQ(cumulative.size(), 7u);
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(cumulative[k].get<double>(), k + 1.0);
  for (int k = 3; k < 7; ++k) EXPECT_TRUE(cumulative[k].is_null()) << k;
  const auto& by_time = mean["translation_error_vs_time_cm"];
  ASSERT_EQ(by_time.size(), 10u);
  EXPECT_DOUBLE_EQ(by_time[0].get<double>(), 6);
  EXPECT_TRUE(by_time[9].is_null());
  // Every reported metric in each group's value, std and count.
  for (const auto& metric : reported_metrics(false)) {
    for (const auto* group : {&json["combos"]["lw_rp"], &json["combos"]["rp"], &mean}) {
      EXPECT_TRUE(group->contains(metric.key)) << metric.key;
      EXPECT_TRUE((*group)["std"].contains(metric.key)) << metric.key;
      EXPECT_TRUE((*group)["counts"][metric.key].is_number_integer()) << metric.key;
    }
  }
}

TEST(ReportJson, WritesNullForNotApplicableTranslationMetrics) {
  const auto r = make_report(false);
  const auto json = core::parse_json(report_json(r), "metrics.json");
  EXPECT_TRUE(json["mean"]["translation_error_cm"].is_null());
  EXPECT_TRUE(json["mean"]["std"]["translation_error_cm"].is_null());
  EXPECT_EQ(json["mean"]["counts"]["translation_error_cm"], 0);
  EXPECT_DOUBLE_EQ(json["mean"]["mpjre_deg"].get<double>(), 15);  // the rest stays
  const auto& cumulative = json["mean"]["cumulative_translation_error_cm"];
  ASSERT_EQ(cumulative.size(), 7u);
  for (const auto& v : cumulative) EXPECT_TRUE(v.is_null());
  EXPECT_EQ(json["not_applicable"], core::Json::array({"translation_error_cm"}));
  EXPECT_EQ(json["has_translation"], false);
}

TEST(ReportJson, WritesInfinityAsNullAndEscapesNames) {
  auto r = make_report(true);
  r.mean.values[0].mean = std::numeric_limits<double>::infinity();
  r.dataset_path = "dir \"q\"\\data\n.h5";
  const auto json = core::parse_json(report_json(r), "metrics.json");
  EXPECT_TRUE(json["mean"][reported_metrics(false)[0].key].is_null());
  EXPECT_EQ(json["dataset"], r.dataset_path);
}

TEST(ReportMarkdown, HasOneRowPerComboPlusMeanWithUnits) {
  const auto r = make_report(false);
  const std::string md = report_markdown(r);
  EXPECT_NE(md.find("| combo"), std::string::npos);
  EXPECT_NE(md.find("MPJRE (deg)"), std::string::npos);
  EXPECT_NE(md.find("MPJPE (cm)"), std::string::npos);
  EXPECT_NE(md.find("| mean"), std::string::npos);
  EXPECT_NE(md.find("| lw_rp"), std::string::npos);
  EXPECT_NE(md.find("15.00"), std::string::npos);
  EXPECT_NE(md.find("n/a"), std::string::npos);
  EXPECT_NE(md.find("7 m"), std::string::npos);
  EXPECT_NE(md.find("seq1.npz (rp): IMU input not finite"), std::string::npos);
}

TEST(ReportCsv, HasMeanAndStdColumns) {
  const std::string csv = report_csv(make_report(true));
  std::istringstream in(csv);
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  EXPECT_EQ(header.rfind("combo,items,mpjre_deg,mpjre_deg_std,mpjpe_cm", 0), 0u) << header;
  EXPECT_EQ(first.rfind("lw_rp,1,10,1,5,1,", 0), 0u) << first;
  EXPECT_NE(header.find("cumulative_translation_error_7m_cm"), std::string::npos);
  EXPECT_EQ(count(csv, "\n"), 4u);  // header, 2 combos, mean
}

TEST(WriteReport, WritesAllFilesIntoANewFolder) {
  const std::string dir = ::testing::TempDir() + "/eval_report_test/nested/out";
  fs::remove_all(::testing::TempDir() + "/eval_report_test");
  const auto written = write_report(make_report(true), dir);
  ASSERT_EQ(written.size(), 7u);
  EXPECT_EQ(written[2], dir + "/metrics.json");
  for (const auto& path : written) EXPECT_TRUE(fs::exists(path)) << path;
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_NE(entry.path().extension(), ".tmp") << entry.path();
  }
  const auto json = core::read_json_file(dir + "/metrics.json");
  EXPECT_DOUBLE_EQ(json["mean"]["mpjre_deg"].get<double>(), 15);
}

}  // namespace
}  // namespace mp::eval
