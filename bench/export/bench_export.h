// `mobileposer bench export`: latency of the exported models in ONNX Runtime (onnxruntime-node,
// CPU) next to ours on the same machine in the same run: one 46-frame window through the offline
// model vs predict_offline on it and our window-mode streaming step, and one low-latency step vs
// ours. Random weights (timing does not depend on them), one thread on both sides.
#pragma once

#include <string>

#include "bench/report.h"

namespace mp::bench {

struct ExportBenchmarkOptions {
  int repetitions = 5;              // timed repetitions per figure after one warm-up; >= 1
  int window_frames = 46;           // frames per window (docs/method.md §8.2: 40 + 1 + 5); >= 1
  int calls = 50;                   // timed calls per repetition (windows, or steps); >= 5
  bool half = false;                // also time the float16-weight models
  std::string onnx_runtime_script;  // web/tools/run_onnx.mjs; required (kBadInput if unusable)
  void validate() const;
};

BenchmarkReport benchmark_export(const ExportBenchmarkOptions& options);

}  // namespace mp::bench
