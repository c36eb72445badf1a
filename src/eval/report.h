// Evaluation reports: markdown and CSV tables, metrics.json, per-item CSV, and the report folder
// with the SVG plots of plots.h. The numbers come from evaluate.h.
#pragma once

#include <string>
#include <vector>

#include "eval/evaluate.h"

namespace mp::eval {

// Markdown: a heading with dataset, mode and counts; the table rows = combos then "mean",
// columns = the in_table metrics (mean over items, units in the header, "n/a" where not
// applicable); the cumulative translation error table (1..7 m); the skipped items.
std::string report_markdown(const EvalReport& report);
// CSV: one row per combo and "mean": every reported metric's mean and std, the cumulative and
// windowed translation errors; empty cells for n/a.
std::string report_csv(const EvalReport& report);
// One row per evaluated item (sequence, combo, frames, every reported metric's mean).
std::string items_csv(const EvalReport& report);
// {"combos": {"<name>": {"mpjre_deg": …, …, "cumulative_translation_error_cm": [e1 … e7],
// "std": {…}, "items": n}, …}, "mean": {…}, "frames": …, "sequences": …, …}; null for n/a.
std::string report_json(const EvalReport& report);

// Writes metrics.md, metrics.csv, metrics.json, items.csv, combo_errors.svg,
// translation_vs_distance.svg and translation_vs_time.svg into `out_dir` (created if missing),
// each via core::AtomicFile. Returns the paths written, in that order.
std::vector<std::string> write_report(const EvalReport& report, const std::string& out_dir);

}  // namespace mp::eval
