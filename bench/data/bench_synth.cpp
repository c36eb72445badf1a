// Synthesis benchmark: the real-layout corpus, our synth end to end per job count and
// compression, compute only, and the original algorithm (bench/reference) in the same run.
#include "bench/data/bench_synth.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "body/body_model.h"
#include "core/error.h"
#include "core/json.h"
#include "core/process.h"
#include "core/progress.h"
#include "core/runtime.h"
#include "data/amass.h"
#include "data/synthesis.h"
#include "data/synthesize_dataset.h"
#include "io/dataset_file.h"
#include "io/npz.h"
#include "motion/motions.h"

namespace mp::bench {
namespace fs = std::filesystem;

void SynthBenchmarkOptions::validate() const {
  MP_CHECK_INPUT(repetitions >= 1, "bench.repetitions must be >= 1");
  MP_CHECK_INPUT(!jobs.empty(), "bench: no job counts");
  for (int j : jobs) MP_CHECK_INPUT(j >= 1, "bench: job counts must be >= 1");
  MP_CHECK_INPUT(files >= 1, "bench.files = " + std::to_string(files) + ": must be >= 1");
  MP_CHECK_INPUT(reference_every >= 1,
                 "bench.reference_every = " + std::to_string(reference_every) + ": must be >= 1");
}

BenchmarkCorpusSummary write_benchmark_corpus(const std::string& dir, int files) {
  // Source motions at 120 Hz; 60 Hz files take every other frame, as a 60 Hz capture would.
  std::vector<data::AmassMotion> sources;
  for (auto spec : motion::default_motion_library()) {
    spec.fps = 120;
    sources.push_back(motion::generate_motion(spec, 7));
  }
  const auto library = motion::default_motion_library();
  const char* sub_datasets[] = {"CMU", "KIT", "BMLmovi", "HDM05"};
  BenchmarkCorpusSummary summary;
  for (int i = 0; i < files; ++i) {
    const size_t c = static_cast<size_t>(i) % sources.size();
    const data::AmassMotion& source = sources[c];
    const int64_t available = source.poses.size(0);
    // Durations 1.5-6.5 s spread by the golden ratio, so lengths and rates do not correlate.
    const double fraction = std::fmod(0.6180339887 * (i + 1), 1.0);
    const int64_t length = std::min<int64_t>(available, std::llround((1.5 + 5.0 * fraction) * 120));
    const int64_t start =
        (static_cast<int64_t>(i) * 997) % std::max<int64_t>(1, available - length);
    const bool at_120 = i % 2 == 0;
    const int64_t step = at_120 ? 1 : 2;
    const auto index = at::arange(start, start + length, step, at::kLong);
    const at::Tensor poses = source.poses.index_select(0, index).contiguous();
    const int64_t n = poses.size(0);
    const std::string folder =
        dir + "/" + sub_datasets[i % 4] + "/subject" + std::to_string(i / 20);
    fs::create_directories(folder);
    io::NpzWriter npz(folder + "/" + library[c].name + "_" + std::to_string(i) + "_poses.npz");
    npz.add("trans", source.trans.index_select(0, index).contiguous());
    // AMASS releases hold gender as <U4/<U6 str or |S bytes.
    const std::string gender = i % 3 == 0 ? "male" : "female";
    npz.add_string("gender", gender, i % 3 == 1);
    npz.add("mocap_framerate", at::scalar_tensor(at_120 ? 120.0 : 60.0, at::kDouble));
    npz.add("betas", (at::sin(at::arange(16, at::kDouble) + i) * 0.3).contiguous());
    npz.add("dmpls",
            (at::cos(at::arange(n * 8, at::kDouble).reshape({n, 8}) * 0.01) * 0.1).contiguous());
    npz.add("poses", poses);
    // Some sub-datasets ship their markers too: large, and never needed for synthesis.
    if (i % 6 == 5) {
      npz.add("marker_data",
              at::sin(at::arange(n * 67 * 3, at::kDouble).reshape({n, 67, 3})).contiguous());
    }
    npz.close();
    ++summary.files;
    summary.source_frames += n;
    summary.duration_s += static_cast<double>(length) / 120.0;
  }
  return summary;
}

namespace {

struct EndToEnd {
  BenchmarkFigure figure;
  int64_t frames = 0, bytes = 0;
};

// One figure per job count, measured in turns (1 job, 2 jobs, 1 job, ...) so that a slower
// stretch of a shared machine falls on every job count alike; repetition 0 warms up.
std::vector<EndToEnd> measure_end_to_end(const std::string& dir, const std::vector<int>& jobs,
                                         const std::string& compression, int repetitions) {
  std::vector<EndToEnd> results(jobs.size());
  for (size_t i = 0; i < jobs.size(); ++i) {
    results[i].figure = {
        "synth end to end (npz -> h5), " + std::to_string(jobs[i]) + " job" +
            (jobs[i] > 1 ? "s" : "") + ", compression " + compression,
        "synth_" + std::to_string(jobs[i]) + "_jobs_" + compression + "_frames_per_s",
        "frames/s",
        {},
        ""};
  }
  for (int rep = 0; rep <= repetitions; ++rep) {
    for (size_t i = 0; i < jobs.size(); ++i) {
      data::SynthOptions synth;
      synth.amass_dir = dir + "/amass";
      synth.out = dir + "/bench.h5";
      synth.jobs = jobs[i];
      synth.compression = compression;
      const auto start = std::chrono::steady_clock::now();
      const auto summary = data::synthesize_dataset(synth);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      results[i].frames = summary.frames;
      results[i].bytes = static_cast<int64_t>(fs::file_size(synth.out));
      if (rep > 0)
        results[i].figure.samples.push_back(static_cast<double>(summary.frames) / seconds);
    }
  }
  return results;
}

// Ratio of each repetition's pair of runs, which were measured one after the other.
std::vector<double> paired_ratios(const BenchmarkFigure& a, const BenchmarkFigure& b) {
  std::vector<double> ratios;
  for (size_t k = 0; k < std::min(a.samples.size(), b.samples.size()); ++k)
    ratios.push_back(a.samples[k] / b.samples[k]);
  return ratios;
}

}  // namespace

BenchmarkReport benchmark_synth(const SynthBenchmarkOptions& options) {
  options.validate();
  const std::string dir =
      options.work_dir.empty()
          ? (fs::temp_directory_path() / ("mobileposer-bench-synth-" + std::to_string(::getpid())))
                .string()
          : options.work_dir;
  fs::create_directories(dir);
  const auto corpus = write_benchmark_corpus(dir + "/amass", options.files);

  BenchmarkReport report;
  report.title = "bench synth";
  std::string stage_split;
  const auto saved_mode_threads = at::get_num_threads();

  // Compute only: conversion + synthesis of in-memory clips, one thread.
  {
    const auto model = body::BodyModel::builtin();
    const auto& sensors = data::sensor_set("mobileposer");
    std::vector<data::AmassMotion> clips;
    for (const auto& spec : motion::default_motion_library())
      clips.push_back(motion::generate_motion(spec, 0));
    at::set_num_threads(1);
    BenchmarkFigure figure{"conversion + synthesis in memory (generated library), 1 thread",
                           "compute_1_thread_frames_per_s",
                           "frames/s",
                           {},
                           ""};
    for (int rep = 0; rep <= options.repetitions; ++rep) {
      const auto start = std::chrono::steady_clock::now();
      int64_t frames = 0;
      for (const auto& clip : clips) {
        const auto seq = data::convert_amass(clip, data::AmassConversionOptions{});
        frames += data::synthesize_sequence(*model, sensors, seq, "bench").frames();
      }
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (rep > 0) figure.samples.push_back(frames / seconds);  // rep 0 is the warm-up
    }
    at::set_num_threads(saved_mode_threads);
    report.figures.push_back(figure);
  }

  // Where one job's time goes: each stage of `synth` alone over the corpus files, one thread,
  // in the order a worker runs them (writing included: the worker holding the next result writes
  // it).
  {
    const auto model = body::BodyModel::builtin();
    const auto& sensors = data::sensor_set("mobileposer");
    const auto files = data::find_motion_files(dir + "/amass", data::SynthOptions().patterns);
    at::set_num_threads(1);
    struct Stage {
      const char* short_name;
      const char* name;
      const char* key;
      std::vector<double> seconds;
    };
    Stage stages[] = {
        {"read",
         "stage: read npz (poses, trans, betas, gender, rate)",
         "stage_read_frames_per_s",
         {}},
        {"convert",
         "stage: conversion (SMPL+H -> SMPL, axis-angle -> matrices, z-up -> y-up, resampling)",
         "stage_convert_frames_per_s",
         {}},
        {"synthesize",
         "stage: synthesis (FK, sensor-vertex skinning, acceleration, contacts, joints)",
         "stage_synthesize_frames_per_s",
         {}},
        {"write", "stage: HDF5 write (no compression)", "stage_write_frames_per_s", {}}};
    int64_t frames = 0;
    const auto now = [] { return std::chrono::steady_clock::now(); };
    const auto since = [](auto start) {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    for (int rep = 0; rep <= options.repetitions; ++rep) {
      double t[4] = {0, 0, 0, 0};
      std::vector<io::SequenceRecord> records;
      frames = 0;
      for (const auto& file : files) {
        auto start = now();
        const auto motion = data::read_amass_npz(dir + "/amass/" + file);
        t[0] += since(start);
        start = now();
        const auto sequence = data::convert_amass(motion, data::AmassConversionOptions{});
        t[1] += since(start);
        start = now();
        records.push_back(data::synthesize_sequence(*model, sensors, sequence, file));
        t[2] += since(start);
        frames += records.back().frames();
      }
      const auto start = now();
      {
        io::DatasetWriterOptions writer_options;
        writer_options.compression_level = 0;
        io::DatasetWriter writer(
            dir + "/stages.h5",
            data::synth_attributes(data::SynthOptions().fps, sensors, *model, ""), writer_options);
        for (const auto& record : records) writer.append(record);
        writer.close();
      }
      t[3] = since(start);
      if (rep > 0) {  // rep 0 warms up (page cache, allocator)
        for (int i = 0; i < 4; ++i) stages[i].seconds.push_back(t[i]);
      }
    }
    at::set_num_threads(saved_mode_threads);
    double total = 0;  // s per frame, all stages
    double per_frame[4];
    for (int i = 0; i < 4; ++i) {
      BenchmarkFigure figure{stages[i].name, stages[i].key, "frames/s", {}, ""};
      for (double sec : stages[i].seconds) {
        figure.samples.push_back(static_cast<double>(frames) / sec);
      }
      per_frame[i] = 1 / figure.mean();
      total += per_frame[i];
      report.figures.push_back(figure);
    }
    stage_split = "one job's stages (share of their sum): ";
    for (int i = 0; i < 4; ++i) {
      char share[64];
      std::snprintf(share, sizeof share, "%s%s %.0f %%", i == 0 ? "" : ", ", stages[i].short_name,
                    100.0 * per_frame[i] / total);
      stage_split += share;
    }
  }

  // End to end through files, as `mobileposer synth` runs: each job count with the default
  // compression, then the other compressions at the largest job count.
  core::set_progress_mode(core::ProgressMode::kNever);
  const std::string default_compression = data::SynthOptions().compression;
  std::vector<EndToEnd> runs =
      measure_end_to_end(dir, options.jobs, default_compression, options.repetitions);
  for (size_t i = 0; i < runs.size(); ++i) {
    if (options.jobs[i] == 2) runs[i].figure.target = ">= 100x the original (below)";
  }
  const int most_jobs = options.jobs.back();
  std::vector<EndToEnd> other_compressions;
  std::vector<std::string> other_names;
  for (const char* compression : {"none", "fast", "small"}) {
    if (compression == default_compression) continue;
    other_names.push_back(compression);
    other_compressions.push_back(
        measure_end_to_end(dir, {most_jobs}, compression, options.repetitions).front());
  }
  core::set_progress_mode(core::ProgressMode::kAuto);
  for (const auto& run : runs) report.figures.push_back(run.figure);
  for (const auto& run : other_compressions) report.figures.push_back(run.figure);
  const int64_t frames = runs.front().frames;
  std::string sizes = "output file bytes per frame: " + default_compression + " " +
                      std::to_string(runs.front().bytes / std::max<int64_t>(1, frames));
  for (size_t i = 0; i < other_compressions.size(); ++i) {
    sizes += ", " + other_names[i] + " " +
             std::to_string(other_compressions[i].bytes / std::max<int64_t>(1, frames));
  }
  for (size_t i = 1; i < runs.size(); ++i) {
    report.figures.push_back({"scaling: " + std::to_string(options.jobs[i]) + " jobs / " +
                                  std::to_string(options.jobs[0]) + " job" +
                                  (options.jobs[0] > 1 ? "s" : ""),
                              "scaling_" + std::to_string(options.jobs[i]) + "_over_" +
                                  std::to_string(options.jobs[0]) + "_jobs",
                              "x", paired_ratios(runs[i].figure, runs[0].figure),
                              options.jobs[i] == 2 && options.jobs[0] == 1 ? ">= 1.6" : ""});
  }

  // The original algorithm (PyTorch, full-mesh skinning) on the same files, one thread.
  std::string reference_note =
      "reference not run (needs " + options.python + " with torch and --reference-script)";
  if (!options.reference_script.empty() && fs::exists(options.reference_script) &&
      core::program_succeeds({options.python, "-c", "import torch"})) {
    const std::string out = dir + "/reference.json";
    core::Json result;
    double fps = std::nan("");
    if (core::run_program({options.python, options.reference_script, dir + "/amass", "--threads",
                           "1", "--every", std::to_string(options.reference_every)},
                          {out, "/dev/null"}) == 0) {
      // A reference that printed something else costs its figures, not the whole benchmark.
      try {
        result = core::read_json_file(out);
        fps = core::json_number(result, "frames_per_s", out);
      } catch (const Error& e) {
        reference_note = std::string("reference output not used: ") + e.what();
      }
    }
    if (std::isfinite(fps)) {
      report.figures.push_back({"original algorithm in PyTorch (reference), 1 thread",
                                "reference_1_thread_frames_per_s",
                                "frames/s",
                                {fps},
                                ""});
      for (size_t i = 0; i < runs.size(); ++i) {
        const int jobs = options.jobs[i];
        report.figures.push_back({"speed-up: ours end to end, " + std::to_string(jobs) + " job" +
                                      (jobs > 1 ? "s" : "") + " / reference",
                                  "speedup_" + std::to_string(jobs) + "_jobs",
                                  "x",
                                  {runs[i].figure.mean() / fps},
                                  jobs == 2 ? ">= 100" : ""});
      }
      const auto reference_frames = result.find("frames");
      reference_note = "reference: bench/reference/original_synth.py on every " +
                       std::to_string(options.reference_every) + ". file (" +
                       (reference_frames != result.end() && reference_frames->is_number()
                            ? std::to_string(reference_frames->get<int64_t>())
                            : std::string("?")) +
                       " output frames), run once";
    }
  }
  report.machine = core::machine_description();
  report.notes = "input: " + std::to_string(corpus.files) + " AMASS-layout *_poses.npz files (" +
                 std::to_string(static_cast<int>(corpus.duration_s)) +
                 " s of motion, half at 120 Hz and half at 60 Hz, with dmpls and, in every 6th, "
                 "marker data), cut "
                 "from the generated motion library; " +
                 std::to_string(frames) + " output frames at 30 fps; built-in body (" +
                 std::to_string(body::BodyModel::builtin()->num_vertices()) +
                 " vertices; synthesis skins only the 5 sensor vertices, so the SMPL mesh size "
                 "does not matter); " +
                 sizes + "; " + stage_split + "; " + reference_note;
  std::error_code ec;
  if (options.work_dir.empty()) fs::remove_all(dir, ec);
  return report;
}

}  // namespace mp::bench
