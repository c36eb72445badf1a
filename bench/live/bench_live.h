// `mobileposer bench live`: packet-in -> pose-out latency of the whole live path on loopback
// (UDP receive, parsing, resampling, calibration, the streaming pipeline, JSON out), window and
// low-latency mode, on a randomly initialised network (timing does not depend on the weights).
#pragma once

#include "bench/report.h"

namespace mp::bench {

struct LiveBenchmarkOptions {
  int repetitions = 5;  // timed repetitions per mode after one warm-up; >= 1
  int frames = 60;      // 30 Hz ticks sent per repetition, in real time (2 s); >= 10
  void validate() const;
};

BenchmarkReport benchmark_live(const LiveBenchmarkOptions& options);

}  // namespace mp::bench
