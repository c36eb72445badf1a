// Benchmark figures shared by `mobileposer bench <what>`: repetitions -> mean ± sd, printed as a
// markdown table under a machine line, or as one JSON object whose keys carry units (docs/style.md
// §9).
#pragma once

#include <string>
#include <vector>

namespace mp::bench {

struct BenchmarkFigure {
  std::string name;             // row label, e.g. "synth, 2 jobs"
  std::string key;              // JSON key with unit, e.g. "synth_2_jobs_frames_per_s"
  std::string unit;             // "frames/s", "ms"
  std::vector<double> samples;  // one per repetition
  std::string target;           // e.g. ">= 100000", printed beside the figure; may be empty
  double mean() const;
  double sd() const;  // sample standard deviation (0 for one sample)
};

struct BenchmarkReport {
  std::string title;    // "bench synth"
  std::string machine;  // core::machine_description()
  std::vector<BenchmarkFigure> figures;
  std::string notes;  // free text printed under the table
  std::string markdown() const;
  std::string json() const;
};

}  // namespace mp::bench
