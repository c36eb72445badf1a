// `mobileposer bench infer`: offline throughput and streaming per-frame latency (window mode and
// low-latency mode) for 1 and 2 threads, on a randomly initialised network (timing does not
// depend on the weights). Targets: offline >= 3,000 frames/s, window mode <= 16.7 ms
// per frame with 2 threads, low latency <= 3 ms per frame; the original's online call takes about
// 52 ms median (73 ms p99) on one core of the development machine.
#pragma once

#include <vector>

#include "bench/report.h"

namespace mp::bench {

struct InferBenchmarkOptions {
  int repetitions = 5;                // timed repetitions per figure after one warm-up; >= 1
  int offline_frames = 3000;          // frames of the offline sequence; >= 1
  int stream_frames = 120;            // streamed frames per repetition (latency percentiles); >= 10
  std::vector<int> threads = {1, 2};  // thread counts measured; each >= 1
  // Frames per repetition of the straightforward window path (the full LibTorch network on every
  // 46-frame window, our equivalent of the original's call); 0 skips it. >= 0.
  int reference_frames = 10;
  void validate() const;
};

BenchmarkReport benchmark_infer(const InferBenchmarkOptions& options);

}  // namespace mp::bench
