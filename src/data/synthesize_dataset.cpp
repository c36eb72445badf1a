// The synth job: discovery, a worker pool, ordered writing and the summary.
#include "data/synthesize_dataset.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "body/body_model.h"
#include "core/config.h"
#include "core/error.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/runtime.h"
#include "data/amass.h"
#include "data/detail/synth_file_hook.h"
#include "data/sensor_set.h"
#include "data/synthesis.h"
#include "io/dataset_file.h"

namespace mp::data {
namespace fs = std::filesystem;

namespace detail {

SynthFileHook& synth_file_hook() {
  static SynthFileHook hook;
  return hook;
}

}  // namespace detail

void SynthOptions::validate() const {
  MP_CHECK_INPUT(!amass_dir.empty(), "synth: --amass is required");
  MP_CHECK_INPUT(!out.empty(), "synth: --out is required");
  MP_CHECK_INPUT(fps > 0 && fps <= 1000,
                 "synth.fps = " + std::to_string(fps) + ": must be in (0, 1000]");
  MP_CHECK_INPUT(jobs >= 0, "synth.jobs = " + std::to_string(jobs) + ": must be >= 0");
  MP_CHECK_INPUT(min_frames >= 1,
                 "synth.min_frames = " + std::to_string(min_frames) + ": must be >= 1");
  compression_level(compression);
  MP_CHECK_INPUT(!patterns.empty(), "synth.patterns: must not be empty");
  sensor_set(sensors);
  MP_CHECK_INPUT(shard_count >= 1 && shard_index >= 0 && shard_index < shard_count,
                 "synth: --shard " + std::to_string(shard_index) + "/" +
                     std::to_string(shard_count) + ": expected I/N with 0 <= I < N");
}

std::vector<std::string> shard_files(const std::vector<std::string>& files, int index, int count) {
  const auto n = static_cast<int64_t>(files.size());
  const int64_t begin = n * index / count, end = n * (index + 1) / count;
  return {files.begin() + begin, files.begin() + end};
}

SynthOptions SynthOptions::from_config(const core::Config& config) {
  SynthOptions d;
  config.check_known_keys("synth", {"fps", "sensors", "jobs", "compat", "min_frames", "exclude",
                                    "patterns", "compression", "body_model"});
  d.fps = config.get_double("synth.fps", d.fps);
  d.sensors = config.get_string("synth.sensors", d.sensors);
  d.jobs = static_cast<int>(config.get_int("synth.jobs", d.jobs));
  d.compat = config.get_bool("synth.compat", d.compat);
  d.min_frames = static_cast<int>(config.get_int("synth.min_frames", d.min_frames));
  d.exclude = config.get_string_list("synth.exclude", d.exclude);
  d.patterns = config.get_string_list("synth.patterns", d.patterns);
  d.compression = config.get_string("synth.compression", d.compression);
  d.body_model = config.get_string("synth.body_model", d.body_model);
  return d;
}

// fast = level 1, which DatasetWriter deflates with zlib's run-length strategy.
int compression_level(const std::string& compression) {
  if (compression == "none") return 0;
  if (compression == "fast") return 1;
  if (compression == "small") return 6;
  throw Error::bad_input("synth.compression = " + compression + ": expected none, fast or small");
}

io::DatasetAttributes synth_attributes(double fps, const SensorSet& sensors,
                                       const body::BodyModel& model,
                                       const std::string& body_model_path) {
  io::DatasetAttributes attributes;
  attributes.fps = fps;
  attributes.source = "amass";
  attributes.has_translation = true;
  attributes.sensor_set = sensors.name;
  attributes.body_model_sha256 = model.sha256();
  attributes.body_model = model.is_builtin() ? "builtin" : body_model_path;
  return attributes;
}

std::vector<std::string> find_motion_files(const std::string& root,
                                           const std::vector<std::string>& patterns) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw Error::bad_input(root + ": not a folder");
  std::vector<std::string> files;
  for (auto it = fs::recursive_directory_iterator(
           root, fs::directory_options::follow_directory_symlink, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) break;
    if (!it->is_regular_file(ec)) continue;
    const std::string name = it->path().filename().string();
    for (const auto& pattern : patterns) {
      if (name.size() >= pattern.size() &&
          name.compare(name.size() - pattern.size(), pattern.size(), pattern) == 0) {
        files.push_back(fs::relative(it->path(), root, ec).generic_string());
        break;
      }
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

namespace {

// kBad: the file is bad input (kBadInput), skipped and counted. kFault: anything else (a failed
// check, bad_alloc, a LibTorch error), which is not the file's fault and stops the run.
enum class Outcome { kRecord, kShort, kRate, kBad, kFault };

struct FileResult {
  Outcome outcome = Outcome::kBad;
  io::SequenceRecord record;
  std::string reason;
  ResampleKind kind = ResampleKind::kDecimate;
  int64_t step = 1;
  int producer = 0;  // the worker that made it, and frees it
};

FileResult process_file(const std::string& root, const std::string& relative,
                        const body::BodyModel& model, const SensorSet& sensors,
                        const SynthOptions& options) {
  FileResult result;
  const std::string path = (fs::path(root) / relative).string();
  AmassMotion motion;
  try {
    motion = read_amass_npz(path);
  } catch (const Error& e) {
    if (e.kind() != Error::Kind::kBadInput) throw;
    result.outcome = Outcome::kBad;
    result.reason = e.what();
    return result;
  }
  AmassConversionOptions conversion;
  conversion.target_fps = options.fps;
  conversion.compat = options.compat;
  ResampleInfo plan;
  try {
    plan = plan_resampling(motion.mocap_framerate, conversion);
  } catch (const Error& e) {
    if (e.kind() != Error::Kind::kBadInput) throw;
    result.outcome = Outcome::kRate;
    result.reason = Error(e).with_file(path).what();
    return result;
  }
  const auto sequence = convert_amass(motion, conversion);
  result.kind = plan.kind;
  result.step = plan.step;
  if (sequence.local_rot.size(0) < options.min_frames) {
    result.outcome = Outcome::kShort;
    result.reason = path + ": " + std::to_string(sequence.local_rot.size(0)) + " frames at " +
                    std::to_string(static_cast<int>(options.fps)) + " fps (minimum " +
                    std::to_string(options.min_frames) + ")";
    return result;
  }
  result.record = synthesize_sequence(model, sensors, sequence, relative);
  result.outcome = Outcome::kRecord;
  return result;
}

bool excluded(const std::string& relative, const SynthOptions& options) {
  if (options.compat) return false;
  const std::string top = relative.substr(0, relative.find('/'));
  if (top == relative) return false;  // files directly in the root belong to no sub-dataset
  return std::find(options.exclude.begin(), options.exclude.end(), top) != options.exclude.end();
}

}  // namespace

SynthSummary synthesize_dataset(const SynthOptions& options) {
  options.validate();
  const auto started = std::chrono::steady_clock::now();
  SynthSummary summary;
  summary.out = options.out;
  summary.fps = options.fps;
  const auto& sensors = sensor_set(options.sensors);
  const auto model = body::BodyModel::load(options.body_model);
  sensor_vertices(*model, sensors);  // fails early if the model lacks the sites

  auto all_files = find_motion_files(options.amass_dir, options.patterns);
  summary.files_found = static_cast<int64_t>(all_files.size());
  std::vector<std::string> files;
  for (const auto& f : all_files) {
    if (excluded(f, options)) {
      ++summary.excluded;
    } else {
      files.push_back(f);
    }
  }
  if (summary.excluded > 0) {
    core::log_info("synth: left out " + std::to_string(summary.excluded) +
                   " files of excluded sub-datasets (test sets; use --compat or synth.exclude = [] "
                   "to include)");
  }
  if (options.shard_count > 1) {
    const auto all = files.size();
    files = shard_files(files, options.shard_index, options.shard_count);
    core::log_info("synth: part " + std::to_string(options.shard_index) + "/" +
                   std::to_string(options.shard_count) + ": " + std::to_string(files.size()) +
                   " of " + std::to_string(all) + " files");
    MP_CHECK_INPUT(!files.empty(),
                   options.amass_dir + ": --shard " + std::to_string(options.shard_index) + "/" +
                       std::to_string(options.shard_count) + ": this part has no files (only " +
                       std::to_string(all) + " in all)");
  }
  if (files.empty()) {
    std::string patterns;
    for (const auto& p : options.patterns) patterns += (patterns.empty() ? "*" : ", *") + p;
    throw Error::bad_input(options.amass_dir + ": no motion files (" + patterns + ") found");
  }

  if (model->is_builtin()) {
    core::log_info(
        "synth: no --body-model given: using the built-in body (not SMPL; results differ from "
        "SMPL-based data)");
  }
  const auto attributes = synth_attributes(options.fps, sensors, *model, options.body_model);
  summary.body_model = attributes.body_model;
  io::DatasetWriterOptions writer_options;
  writer_options.compression_level = compression_level(options.compression);
  writer_options.resume = options.resume;
  io::DatasetWriter writer(options.out, attributes, writer_options);

  std::vector<std::string> todo;
  {
    const std::set<std::string> done(writer.names().begin(), writer.names().end());
    for (const auto& f : files) {
      if (done.count(f)) {
        ++summary.files_resumed;
      } else {
        todo.push_back(f);
      }
    }
    if (summary.files_resumed > 0) {
      core::log_info("synth: --resume: " + std::to_string(summary.files_resumed) +
                     " files already done");
    }
  }

  const int jobs = std::max(1, options.jobs > 0 ? options.jobs : core::hardware_threads());
  // Parallelism across files, not inside ops, also for one job: a worker's ops are small, and an
  // intra-op team of 2 spent 55 % of `synth --jobs 1`'s CPU time spinning in libgomp between them
  // (perf, 500 files). Set before the workers start: each thread takes its OpenMP thread count from
  // this setting on its first parallel op.
  const int saved_threads = at::get_num_threads();
  at::set_num_threads(1);

  core::Progress progress("synth", static_cast<int64_t>(todo.size()), "files");
  int64_t new_frames = 0;
  // Results are written in file order by whichever worker holds the next one: no thread only
  // writes, so `--jobs N` keeps N cores busy and no more (a writing thread beside one worker made
  // `--jobs 1` use 1.2 cores and two workers contend with a third thread for two cores).
  auto write_result = [&](size_t index, FileResult& result) {
    ++summary.files_read;
    switch (result.outcome) {
      case Outcome::kRecord:
        writer.append(result.record);
        new_frames += result.record.frames();
        (result.kind == ResampleKind::kResample ? summary.resampled : summary.decimated)++;
        break;
      case Outcome::kShort:
        ++summary.skipped_short;
        summary.skipped.emplace_back(todo[index], "too short: " + result.reason);
        break;
      case Outcome::kRate:
        ++summary.skipped_rate;
        core::log_warning("skipped " + result.reason);
        summary.skipped.emplace_back(todo[index], result.reason);
        break;
      case Outcome::kBad:
        ++summary.skipped_bad;
        core::log_warning("skipped " + result.reason);
        summary.skipped.emplace_back(todo[index], result.reason);
        break;
      case Outcome::kFault:
        throw Error::internal(result.reason);
    }
    progress.set_note(
        std::to_string(new_frames) + " frames, " +
        std::to_string(static_cast<int64_t>(new_frames / std::max(progress.elapsed_s(), 1e-9))) +
        " frames/s");
    progress.advance();
  };

  std::mutex mutex;  // guards everything below up to `failure`
  std::condition_variable space_cv;
  std::map<size_t, FileResult> ready;  // finished, waiting for their turn to be written
  size_t next_index = 0, next_to_write = 0;
  bool writing = false, stop = false;
  std::exception_ptr failure;
  // Written results go back to the worker that made them, to be freed there: glibc's malloc
  // takes the owning arena's lock to free another thread's memory, and those frees were half of
  // the time the workers of `synth --jobs 2` waited (perf sched_switch: _int_free on a futex).
  std::vector<std::vector<FileResult>> spent(static_cast<size_t>(jobs));
  const size_t window = static_cast<size_t>(2 * jobs + 2);  // bounded memory: pending results

  // With the lock held: keeps the first failure and stops every worker.
  auto fail = [&](std::exception_ptr error) {
    if (!failure) failure = std::move(error);
    stop = true;
    space_cv.notify_all();
  };

  // Writes ready results in order while the next one is there; one thread at a time.
  auto drain = [&](std::unique_lock<std::mutex>& lock) {
    if (writing) return;
    writing = true;
    while (!stop && ready.count(next_to_write) != 0) {
      const size_t index = next_to_write;
      FileResult result = std::move(ready[index]);
      ready.erase(index);
      lock.unlock();
      try {
        write_result(index, result);
      } catch (...) {
        lock.lock();
        fail(std::current_exception());
        break;
      }
      lock.lock();
      spent[static_cast<size_t>(result.producer)].push_back(std::move(result));
      next_to_write = index + 1;
      space_cv.notify_all();
    }
    writing = false;
    space_cv.notify_all();
  };

  auto worker = [&](int id) {
    for (;;) {
      std::vector<FileResult> mine;  // freed on this thread, outside the lock
      {
        std::lock_guard<std::mutex> lock(mutex);
        mine.swap(spent[static_cast<size_t>(id)]);
      }
      mine.clear();
      // Chunks the writer queued are compressed by whichever worker gets there first.
      while (writer.compress_pending_chunk()) {
      }
      size_t index = 0;
      {
        std::unique_lock<std::mutex> lock(mutex);
        if (stop || next_index >= todo.size()) return;
        index = next_index++;
        space_cv.wait(lock, [&] { return stop || index < next_to_write + window; });
        if (stop) return;
      }
      FileResult result;
      const std::string path = (fs::path(options.amass_dir) / todo[index]).string();
      try {
        if (detail::synth_file_hook()) detail::synth_file_hook()(todo[index]);
        result = process_file(options.amass_dir, todo[index], *model, sensors, options);
      } catch (const Error& e) {
        result.outcome = e.kind() == Error::Kind::kBadInput ? Outcome::kBad : Outcome::kFault;
        result.reason = e.with_file(path).what();
      } catch (const std::exception& e) {
        result.outcome = Outcome::kFault;
        result.reason = path + ": " + e.what();
      } catch (...) {
        result.outcome = Outcome::kFault;
        result.reason = path + ": unknown exception";
      }
      result.producer = id;
      std::unique_lock<std::mutex> lock(mutex);
      ready.emplace(index, std::move(result));
      drain(lock);
    }
  };
  auto run_worker = [&](int id) {
    try {
      worker(id);
    } catch (...) {  // outside a file (compressing a chunk, bad_alloc): stops the run too
      std::lock_guard<std::mutex> lock(mutex);
      fail(std::current_exception());
    }
  };
  {
    // The calling thread is one of the workers.
    std::vector<std::thread> threads;
    for (int id = 1; id < jobs; ++id) threads.emplace_back(run_worker, id);
    run_worker(0);
    for (auto& t : threads) t.join();
  }
  at::set_num_threads(saved_threads);
  if (failure) std::rethrow_exception(failure);
  MP_CHECK(next_to_write == todo.size(),
           "synth: " + std::to_string(todo.size() - next_to_write) + " results were not written");
  progress.finish();

  summary.sequences = writer.num_sequences();
  summary.frames = writer.num_frames();
  if (summary.sequences == 0) {
    throw Error::bad_input(options.amass_dir + ": no usable sequences (" +
                           std::to_string(summary.files_read) +
                           " files read, all skipped); nothing written");
  }
  writer.close();
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return summary;
}

}  // namespace mp::data
