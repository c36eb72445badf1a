// The HTML report: which items are kept for the viewer, and the page (every table metric of
// eval::reported_metrics as a column, the plots, links into the viewer).
#include "view/html_report.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/error.h"
#include "eval/evaluate.h"
#include "eval/metrics.h"
#include "infer/offline.h"

namespace mp::view {
namespace {

eval::ItemResult item_with_mpjpe(int64_t sequence, int combo, double mpjpe_m) {
  eval::ItemResult r;
  r.sequence = sequence;
  r.sequence_name = "seq" + std::to_string(sequence) + ".npz";
  r.combo = combo;
  r.errors.frames = 4;
  r.errors.je_m = {mpjpe_m, 0.01};
  r.errors.gae_deg = {10, 1};
  return r;
}

infer::Prediction prediction(int64_t frames) {
  infer::Prediction p;
  p.pose_local = at::eye(3).expand({frames, 24, 3, 3}).contiguous();
  p.tran = at::zeros({frames, 3});
  p.contact_logits = at::zeros({frames, 2});
  return p;
}

TEST(WorstItems, KeepsTheLargestPerComboWorstFirst) {
  WorstItems worst(2, "mpjpe_cm", false);
  const double values[][3] = {{0, 0, 0.10}, {1, 0, 0.30}, {2, 0, 0.20},
                              {3, 0, 0.05}, {0, 1, 0.50}, {1, 1, 0.01}};
  for (const auto& v : values) {
    worst.add(item_with_mpjpe(static_cast<int64_t>(v[0]), static_cast<int>(v[1]), v[2]),
              prediction(4));
  }
  const auto kept = worst.items();
  ASSERT_EQ(kept.size(), 4u);
  // mpjpe_cm = 100 · je_m: combo 1 seq 0 (50), combo 0 seq 1 (30), seq 2 (20), combo 1 seq 1 (1).
  EXPECT_EQ(kept[0].combo, 1);
  EXPECT_EQ(kept[0].sequence, 0);
  EXPECT_NEAR(kept[0].value, 50, 1e-9);
  EXPECT_EQ(kept[1].sequence, 1);
  EXPECT_EQ(kept[2].sequence, 2);
  EXPECT_EQ(kept[3].combo, 1);
  EXPECT_EQ(kept[3].sequence, 1);
  EXPECT_TRUE(at::allclose(kept[0].contact_prob, at::full({4, 2}, 0.5)));  // sigmoid(0)
}

TEST(WorstItems, RejectsAnUnknownMetric) {
  EXPECT_THROW(WorstItems(1, "no_such_metric", false), Error);
  EXPECT_THROW(WorstItems(0, "mpjpe_cm", false), Error);
}

TEST(ReportHtml, HasEveryTableMetricThePlotsAndViewerLinks) {
  eval::EvalReport report;
  report.dataset_path = "data/test<1>.h5";
  report.weights_path = "model.pth";
  report.combos = {"lw_rp"};
  report.distances_m = {1, 2};
  report.time_windows_s = {1};
  report.items = {item_with_mpjpe(0, 0, 0.25)};
  const std::vector<const eval::ItemErrors*> all = {&report.items[0].errors};
  report.per_combo = {eval::summarize("lw_rp", all, false, true)};
  report.mean = eval::summarize("mean", all, false, true);
  WorstItems worst(1, "mpjpe_cm", false);
  worst.add(report.items[0], prediction(4));
  const auto html = report_html(report, worst.items(), "mpjpe_cm", {"item_0"});
  for (const auto& m : eval::reported_metrics(false)) {
    if (!m.in_table) continue;
    EXPECT_NE(html.find("data-key=\"" + m.key + "\""), std::string::npos) << m.key;
  }
  EXPECT_NE(html.find("<td>25.00</td>"), std::string::npos);  // MPJPE 0.25 m in cm
  EXPECT_NE(html.find("href=\"view/index.html#item=item_0\""), std::string::npos);
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("data/test&lt;1&gt;.h5"), std::string::npos);  // escaped
  // Nothing fetched from the network (the SVG namespace URI is a name, never fetched).
  EXPECT_EQ(html.find("src="), std::string::npos);
  EXPECT_EQ(html.find("https:"), std::string::npos);
}

}  // namespace
}  // namespace mp::view
