// `mobileposer bench physics`: per-frame optimizer time (median, p99) on a generated stepping
// motion with noisy inputs, one thread, and the offline two-pass refinement's cost per frame.
// Target: ≤ 0.5 ms median step.
#pragma once

#include "bench/report.h"

namespace mp::bench {

struct PhysicsBenchmarkOptions {
  int repetitions = 5;  // passes over the motion after one warm-up pass; >= 1
  int frames = 300;     // frames of the generated motion; >= 4
  void validate() const;
};

BenchmarkReport benchmark_physics(const PhysicsBenchmarkOptions& options);

}  // namespace mp::bench
