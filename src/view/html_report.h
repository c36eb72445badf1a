// `eval --html`: report.html beside eval's report files (the per-combo table of every reported
// metric, the SVG plots, links into the viewer at the worst items) and the viewer folder
// `view/` with those items. Which items: WorstItems, fed by eval::EvalOptions::on_item.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>
#include <vector>

#include "view/viewer.h"

namespace mp::eval {
struct EvalReport;
struct ItemResult;
}  // namespace mp::eval
namespace mp::infer {
struct Prediction;
}

namespace mp::view {

// The `per_combo` items with the largest value of one reported metric in each combo, with their
// predictions (only those are kept, so memory stays bounded by per_combo × combos sequences).
class WorstItems {
 public:
  // metric_key: a key of eval::reported_metrics(compat) ("mpjpe_cm"); per_combo >= 1.
  WorstItems(int per_combo, std::string metric_key, bool compat);
  // Matches eval::EvalOptions::on_item. Items whose metric is NaN are not kept.
  void add(const eval::ItemResult& item, const infer::Prediction& prediction);

  struct Kept {
    int64_t sequence = 0;
    std::string sequence_name;
    int combo = 0;
    double value = 0;                     // the metric
    at::Tensor pose, tran, contact_prob;  // [T,24,3,3], [T,3], [T,2]
  };
  // Worst first over all combos.
  std::vector<Kept> items() const;
  const std::string& metric_key() const { return metric_key_; }

 private:
  int per_combo_;
  std::string metric_key_;
  bool compat_;
  size_t metric_index_ = 0;
  std::vector<std::vector<Kept>> by_combo_;
};

struct HtmlReportOptions {
  ViewerOptions viewer;    // web_dir, mesh; fps and sensor set are taken from the dataset
  std::string body_model;  // as eval's --body-model ("" = built-in)
};

struct HtmlReportSummary {
  std::string report_html;  // <out_dir>/report.html
  ViewerSummary viewer;     // <out_dir>/view
};

// Reads the kept items' ground truth from report.dataset_path, writes <out_dir>/view (viewer.h)
// and then <out_dir>/report.html (atomically; the view folder replaced as write_viewer does).
HtmlReportSummary write_html_report(const eval::EvalReport& report, const WorstItems& worst,
                                    const HtmlReportOptions& options, const std::string& out_dir);

// The page itself, for tests: links point at `view/index.html#item=<id>` of the kept items,
// `item_ids[i]` being the viewer id of worst.items()[i].
std::string report_html(const eval::EvalReport& report, const std::vector<WorstItems::Kept>& worst,
                        const std::string& metric_key, const std::vector<std::string>& item_ids);

}  // namespace mp::view
