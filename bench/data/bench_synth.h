// `mobileposer bench synth`: synthesized output frames per second on a corpus laid out as real
// AMASS files (generated into a temp folder), end to end (npz read, conversion, synthesis,
// compressed HDF5 write) per job count and compression, compute only, and the original
// algorithm on the same files in the same run.
#pragma once

#include <string>
#include <vector>

#include "bench/report.h"

namespace mp::bench {

struct SynthBenchmarkOptions {
  int repetitions = 5;             // timed runs per figure, after one warm-up; >= 1
  std::vector<int> jobs = {1, 2};  // worker counts to measure (default compression)
  // Corpus: this many *_poses.npz files of 1.5-6.5 s (mean 4 s), half at 120 Hz and half at
  // 60 Hz, with AMASS's unused members (dmpls, some with marker data), cut from the generated
  // motion library. >= 1.
  int files = 500;
  std::string work_dir;  // scratch folder; empty = a fresh folder under /tmp, removed after
  // bench/reference/original_synth.py: the original algorithm in PyTorch, timed on every
  // `reference_every`-th file of the same corpus (its cost is per frame); empty script or no
  // python3-torch = skipped.
  std::string reference_script;
  int reference_every = 4;  // >= 1; 1 = the whole corpus
  std::string python = "/usr/bin/python3";
  void validate() const;
};

BenchmarkReport benchmark_synth(const SynthBenchmarkOptions& options);

struct BenchmarkCorpusSummary {
  int64_t files = 0;
  int64_t source_frames = 0;
  double duration_s = 0;
};

// Writes the corpus described at SynthBenchmarkOptions::files under `dir` (sub-datasets
// CMU, KIT, BMLmovi, HDM05 / subject / <clip>_<i>_poses.npz), deterministic in `files`.
BenchmarkCorpusSummary write_benchmark_corpus(const std::string& dir, int files);

}  // namespace mp::bench
