// Synthesis benchmark.
#include "data/synth_benchmark.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "body/body_model.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/runtime.h"
#include "data/amass.h"
#include "data/motions.h"
#include "data/synthesis.h"
#include "data/synthesize_dataset.h"

namespace mp::data {
namespace fs = std::filesystem;

void SynthBenchmarkOptions::validate() const {
  MP_CHECK_INPUT(repetitions >= 1, "bench.repetitions must be >= 1");
  MP_CHECK_INPUT(!jobs.empty(), "bench: no job counts");
  for (int j : jobs) MP_CHECK_INPUT(j >= 1, "bench: job counts must be >= 1");
  MP_CHECK_INPUT(duration_scale > 0, "bench.duration_scale must be > 0");
}

core::BenchmarkReport benchmark_synth(const SynthBenchmarkOptions& options) {
  options.validate();
  const std::string dir = options.work_dir.empty()
                              ? (fs::temp_directory_path() / ("mobileposer-bench-synth-" + std::to_string(::getpid()))).string()
                              : options.work_dir;
  fs::create_directories(dir);
  MotionsOptions motions;
  motions.duration_scale = options.duration_scale;
  const auto library = write_motion_library(dir + "/amass", motions);

  core::BenchmarkReport report;
  report.title = "bench synth";
  const auto saved_mode_threads = at::get_num_threads();

  // Compute only: conversion + synthesis of in-memory clips, one thread.
  {
    const auto model = body::BodyModel::builtin();
    const auto& sensors = sensor_set("mobileposer");
    std::vector<AmassMotion> clips;
    for (const auto& spec : default_motion_library()) {
      auto s = spec;
      s.duration_s *= options.duration_scale;
      clips.push_back(generate_motion(s, 0));
    }
    at::set_num_threads(1);
    core::BenchmarkFigure figure{"conversion + synthesis in memory, 1 thread", "compute_1_thread_frames_per_s",
                                 "frames/s", {}, ""};
    for (int rep = 0; rep <= options.repetitions; ++rep) {
      const auto start = std::chrono::steady_clock::now();
      int64_t frames = 0;
      for (const auto& clip : clips) {
        const auto seq = convert_amass(clip, AmassConversionOptions{});
        frames += synthesize_sequence(*model, sensors, seq, "bench").frames();
      }
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (rep > 0) figure.samples.push_back(frames / seconds);  // rep 0 is the warm-up
    }
    at::set_num_threads(saved_mode_threads);
    report.figures.push_back(figure);
  }

  // End to end through files, as `mobileposer synth` runs.
  core::set_progress_mode(core::ProgressMode::kNever);
  int64_t frames = 0;
  for (int jobs : options.jobs) {
    core::BenchmarkFigure figure{"synth end to end (npz -> h5), " + std::to_string(jobs) + " job" + (jobs > 1 ? "s" : ""),
                                 "synth_" + std::to_string(jobs) + "_jobs_frames_per_s", "frames/s", {},
                                 jobs == 2 ? ">= 100000 (issue 2 target, 2 cores)" : ""};
    for (int rep = 0; rep <= options.repetitions; ++rep) {
      SynthOptions synth;
      synth.amass_dir = dir + "/amass";
      synth.out = dir + "/bench.h5";
      synth.jobs = jobs;
      const auto start = std::chrono::steady_clock::now();
      const auto summary = synthesize_dataset(synth);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      frames = summary.frames;
      if (rep > 0) figure.samples.push_back(summary.frames / seconds);
    }
    report.figures.push_back(figure);
  }
  core::set_progress_mode(core::ProgressMode::kAuto);

  // The original algorithm (PyTorch, full-mesh skinning) on the same files, one thread.
  std::string reference_note = "reference not run (needs " + options.python + " with torch and --reference-script)";
  if (!options.reference_script.empty() && fs::exists(options.reference_script) &&
      std::system((options.python + " -c 'import torch' >/dev/null 2>&1").c_str()) == 0) {
    const std::string out = dir + "/reference.json";
    const std::string command = options.python + " " + options.reference_script + " " + dir + "/amass --threads 1 >" +
                                out + " 2>/dev/null";
    if (std::system(command.c_str()) == 0) {
      std::ifstream in(out);
      std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      const auto key = text.find("\"frames_per_s\": ");
      if (key != std::string::npos) {
        const double fps = std::stod(text.substr(key + 16));
        report.figures.push_back({"original algorithm in PyTorch (reference), 1 thread",
                                  "reference_1_thread_frames_per_s", "frames/s", {fps}, ""});
        const double ours = report.figures[1].mean();
        report.figures.push_back({"speed-up: ours end to end (1 job) / reference", "speedup_1_job", "x",
                                  {ours / fps}, ">= 20 (issue 2 target)"});
        reference_note = "reference: bench/reference/original_synth.py, run once";
      }
    }
  }
  report.machine = core::machine_description();
  report.notes = "input: the generated motion library (" + std::to_string(library.clips) + " clips, " +
                 std::to_string(static_cast<int>(library.duration_s)) + " s of motion at 60/100/120 Hz, " +
                 std::to_string(frames) + " output frames at 30 fps), built-in body (" +
                 std::to_string(body::BodyModel::builtin()->num_vertices()) +
                 " vertices; synthesis skins only the 5 sensor vertices, so the SMPL mesh size does not matter); " +
                 reference_note;
  std::error_code ec;
  if (options.work_dir.empty()) fs::remove_all(dir, ec);
  return report;
}

}  // namespace mp::data
