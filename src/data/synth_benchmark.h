// `mobileposer bench synth`: synthesized output frames per second on the generated motion
// library, end to end (npz read, conversion, synthesis, HDF5 write) and compute only.
#pragma once

#include <string>
#include <vector>

#include "core/benchmark.h"

namespace mp::data {

struct SynthBenchmarkOptions {
  int repetitions = 5;           // timed runs per figure, after one warm-up; >= 1
  std::vector<int> jobs = {1, 2};  // worker counts to measure
  double duration_scale = 1;     // scales the motion library (about 4 min of motion at 1)
  std::string work_dir;          // scratch folder; empty = a fresh folder under /tmp
  // bench/reference/original_synth.py: the original algorithm in PyTorch, timed on the same
  // input for the "≥ 20× the original" comparison; empty or no python3-torch = skipped.
  std::string reference_script;
  std::string python = "/usr/bin/python3";
  void validate() const;
};

core::BenchmarkReport benchmark_synth(const SynthBenchmarkOptions& options);

}  // namespace mp::data
