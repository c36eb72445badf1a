// Reports from a hand-made EvalReport: metrics.json structure and values, n/a as null, markdown
// and CSV tables, SVG plots, files written atomically.
#include "eval/report.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "eval/json_check.h"

namespace mp::eval {
namespace {

namespace fs = std::filesystem;

size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

ItemErrors item(double angle_deg, double te_cm) {
  ItemErrors e;
  e.frames = 40;
  e.gae_deg = {angle_deg, 1};
  e.je_m = {0.05, 0.01};
  e.te_cm = {te_cm, 0.5};
  for (int k = 0; k < 7; ++k)
    e.cumulative.push_back({k < 3 ? 0.01 * (k + 1) : kNaN, k < 3 ? 4 : 0});
  for (int k = 0; k < 10; ++k) e.te_by_window_cm.push_back({k == 0 ? te_cm : kNaN, kNaN});
  return e;
}

EvalReport make_report(bool has_translation) {
  EvalReport r;
  r.dataset_path = "data.h5";
  r.weights_path = "w.pth";
  r.body_model = "builtin";
  r.has_translation = has_translation;
  r.combos = {"lw_rp", "rp"};
  r.distances_m = {1, 2, 3, 4, 5, 6, 7};
  r.time_windows_s = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  r.sequences = 1;
  r.frames = 40;
  r.items.push_back({0, "seq0.npz", 0, item(10, 4)});
  r.items.push_back({0, "seq0.npz", 1, item(20, 8)});
  r.skipped.push_back({1, "seq1.npz", "rp", "IMU input not finite (all 40 frames)"});
  r.per_combo.push_back(summarize("lw_rp", {&r.items[0].errors}, false, has_translation));
  r.per_combo.push_back(summarize("rp", {&r.items[1].errors}, false, has_translation));
  r.mean = summarize("mean", {&r.items[0].errors, &r.items[1].errors}, false, has_translation);
  if (!has_translation) r.not_applicable = {"translation_error_cm"};
  return r;
}

TEST(ReportJson, HasTheDocumentedStructure) {
  const auto r = make_report(true);
  const std::string json = report_json(r);
  std::string error;
  EXPECT_TRUE(testing_json::json_valid(json, &error)) << error << "\n" << json;
  EXPECT_NE(json.find("\"combos\": {"), std::string::npos);
  EXPECT_NE(json.find("\"lw_rp\": {"), std::string::npos);
  EXPECT_NE(json.find("\"rp\": {"), std::string::npos);
  EXPECT_NE(json.find("\"mean\": {"), std::string::npos);
  EXPECT_NE(json.find("\"frames\": 40"), std::string::npos);
  EXPECT_NE(json.find("\"sequences\": 1"), std::string::npos);
  // Mean over the two items: MPJRE (10 + 20) / 2, MPJPE 0.05 m = 5 cm.
  EXPECT_NE(json.find("\"mpjre_deg\": 15,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"mpjpe_cm\": 5,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"translation_error_cm\": 6,"), std::string::npos) << json;
  // Cumulative: 1, 2, 3 cm, then null where no item had pairs.
  EXPECT_NE(json.find("\"cumulative_translation_error_cm\": [1, 2, 3, null, null, null, null]"),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("\"reason\": \"IMU input not finite (all 40 frames)\""), std::string::npos);
  for (const char* key : {"\"mpjve_cm\"", "\"jitter_m_s3\"", "\"sip_deg\"",
                          "\"root_orientation_error_deg\"", "\"jitter_pose_100m_s3\""}) {
    EXPECT_EQ(count(json, key), 3u * 3u) << key;  // 3 groups: value, std and count
  }
}

TEST(ReportJson, WritesNullForNotApplicableTranslationMetrics) {
  const auto r = make_report(false);
  const std::string json = report_json(r);
  EXPECT_TRUE(testing_json::json_valid(json));
  EXPECT_NE(json.find("\"translation_error_cm\": null,"), std::string::npos) << json;
  EXPECT_NE(
      json.find("\"cumulative_translation_error_cm\": [null, null, null, null, null, null, null]"),
      std::string::npos);
  EXPECT_NE(json.find("\"not_applicable\": [\"translation_error_cm\"]"), std::string::npos);
  EXPECT_NE(json.find("\"has_translation\": false"), std::string::npos);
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
  std::ifstream in(dir + "/metrics.json");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_TRUE(testing_json::json_valid(text.str()));
}

}  // namespace
}  // namespace mp::eval
