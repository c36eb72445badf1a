// Shared fixtures of the eval tests: a hand-made EvalReport (two combos of one sequence, one skipped
// item) for the report and plot tests; `has_translation` false gives the n/a translation metrics
// of D8. The tiny evaluation datasets, shared with the e2e tests, are tests/support/datasets.h.
#pragma once

#include <string>

#include "eval/evaluate.h"
#include "eval/metrics.h"

namespace mp::eval::testing {

inline size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

inline ItemErrors item(double angle_deg, double te_cm) {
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

inline EvalReport make_report(bool has_translation) {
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

}  // namespace mp::eval::testing
