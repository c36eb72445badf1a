// Export benchmark: ONNX Runtime vs our inference, same machine, same run (docs/style.md §9).
#include "bench/export/bench_export.h"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/runtime.h"
#include "export/export_job.h"
#include "export/onnx_model.h"
#include "export/onnx_runtime.h"
#include "infer/model.h"
#include "infer/offline.h"
#include "infer/streaming.h"
#include "models/mobileposer_net.h"

namespace mp::bench {

namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double percentile99(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(0.99 * (v.size() - 1) + 0.5))];
}

// CPU time of the calling thread, ms (with one thread: the work itself, whatever else runs).
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

struct Timings {
  std::vector<double> wall_ms, cpu_ms;  // per call
};

template <typename F>
Timings time_calls(int n, F&& f) {
  Timings t;
  for (int i = 0; i < n; ++i) {
    const double cpu = thread_cpu_ms();
    const auto start = Clock::now();
    f(i);
    t.wall_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    t.cpu_ms.push_back(thread_cpu_ms() - cpu);
  }
  return t;
}

// Three figures (median, p99 wall time, median CPU time), one sample per repetition of `calls`.
void add_figures(BenchmarkReport& report, const std::string& name, const std::string& key,
                 const Timings& t, int calls) {
  BenchmarkFigure med{name + ", median", key + "_ms_median", "ms", {}, ""};
  BenchmarkFigure p99{name + ", p99", key + "_ms_p99", "ms", {}, ""};
  BenchmarkFigure cpu{name + ", CPU time, median", key + "_cpu_ms_median", "ms", {}, ""};
  for (size_t start = 0; start + calls <= t.wall_ms.size(); start += calls) {
    const std::vector<double> wall(t.wall_ms.begin() + start, t.wall_ms.begin() + start + calls);
    const std::vector<double> used(t.cpu_ms.begin() + start, t.cpu_ms.begin() + start + calls);
    med.samples.push_back(median(wall));
    p99.samples.push_back(percentile99(wall));
    cpu.samples.push_back(median(used));
  }
  report.figures.insert(report.figures.end(), {med, p99, cpu});
}

std::string write_model(const models::MobilePoserNet& net, exporting::ExportMode mode, bool half,
                        const fs::path& path) {
  exporting::OnnxModelOptions o;
  o.mode = mode;
  o.half = half;
  o.floor_y = -0.9;
  const auto model = exporting::build_onnx_model(net, o);
  std::ofstream(path, std::ios::binary)
      .write(model.bytes.data(), static_cast<std::streamsize>(model.bytes.size()));
  return path.string();
}

}  // namespace

void ExportBenchmarkOptions::validate() const {
  MP_CHECK_INPUT(repetitions >= 1,
                 "bench export: repetitions = " + std::to_string(repetitions) + ": must be >= 1");
  MP_CHECK_INPUT(window_frames >= 1, "bench export: window_frames = " +
                                         std::to_string(window_frames) + ": must be >= 1");
  MP_CHECK_INPUT(calls >= 5, "bench export: calls = " + std::to_string(calls) + ": must be >= 5");
}

BenchmarkReport benchmark_export(const ExportBenchmarkOptions& options) {
  options.validate();
  const exporting::OnnxRuntime runtime(options.onnx_runtime_script);
  MP_CHECK_INPUT(runtime.available(), "bench export: " + runtime.unavailable_reason());
  c10::NoGradGuard no_grad;
  const int restore_threads = core::configured_threads();
  core::configure_threads(1);
  at::manual_seed(42);
  const auto model = infer::random_model();
  const double floor_y = -0.9;
  const int R = options.repetitions, N = options.calls, W = options.window_frames;
  const auto imu = exporting::check_input(std::max(W, N + 16));
  const auto window = imu.narrow(0, 0, W).contiguous();

  std::string folder_pattern = (fs::temp_directory_path() / "mobileposer-bench-XXXXXX").string();
  MP_CHECK(mkdtemp(folder_pattern.data()) != nullptr, "bench export: cannot create a temp folder");
  const fs::path folder = folder_pattern;

  BenchmarkReport report;
  report.title = "bench export";
  const std::string w = std::to_string(W);

  // Ours: predict_offline on the window, the window-mode streaming step, the low-latency step.
  infer::predict_offline(model.net, window, floor_y, {});
  add_figures(
      report, "ours: offline on one " + w + "-frame window", "ours_window",
      time_calls(R * N, [&](int) { infer::predict_offline(model.net, window, floor_y, {}); }), N);
  infer::StreamingOptions window_options;
  const infer::StreamingPipeline window_pipeline(model, floor_y, window_options);
  infer::StreamState window_state(window_pipeline);
  for (int t = 0; t < 50; ++t) infer::step(window_pipeline, window_state, imu[t % imu.size(0)]);
  add_figures(
      report, "ours: window-mode streaming step (46-frame window, cached terms)",
      "ours_window_step",
      time_calls(R * N,
                 [&](int i) { infer::step(window_pipeline, window_state, imu[i % imu.size(0)]); }),
      N);
  infer::StreamingOptions low_options;
  low_options.low_latency = true;
  const infer::StreamingPipeline low_pipeline(model, floor_y, low_options);
  infer::StreamState low_state(low_pipeline);
  for (int t = 0; t < 10; ++t) infer::step(low_pipeline, low_state, imu[t]);
  add_figures(
      report, "ours: low-latency step", "ours_step",
      time_calls(R * N, [&](int i) { infer::step(low_pipeline, low_state, imu[i % imu.size(0)]); }),
      N);

  // ONNX Runtime: one session per model, timed inside the script (session.run only).
  std::vector<bool> precisions = {false};
  if (options.half) precisions.push_back(true);
  for (bool half : precisions) {
    const std::string tag = half ? " (fp16 weights)" : "";
    const std::string key = half ? "_fp16" : "";
    const auto offline_path = write_model(model.net, exporting::ExportMode::kOffline, half,
                                          folder / ("offline" + key + ".onnx"));
    const auto step_path = write_model(model.net, exporting::ExportMode::kStep, half,
                                       folder / ("step" + key + ".onnx"));
    exporting::OnnxRuntimeRequest offline_request;
    offline_request.model = offline_path;
    offline_request.inputs = {{"imu", window.unsqueeze(0)}};
    offline_request.calls = R * N;
    offline_request.warmup = 5;
    const auto offline_run = runtime.run(offline_request);
    add_figures(report, "ONNX Runtime: offline model on one " + w + "-frame window" + tag,
                "onnxruntime_window" + key, {offline_run.ms, offline_run.cpu_ms}, N);

    exporting::OnnxRuntimeRequest step_request;
    step_request.model = step_path;
    step_request.inputs = {{"imu", imu.narrow(0, 0, N)}};
    for (const auto& s : exporting::initial_step_state(model.net)) step_request.inputs.push_back(s);
    step_request.loop_input = "imu";
    step_request.calls = R;  // each call is a loop of N steps
    step_request.warmup = 1;
    const auto step_run = runtime.run(step_request);
    add_figures(report, "ONNX Runtime: step model" + tag, "onnxruntime_step" + key,
                {step_run.ms, step_run.cpu_ms}, N);
  }
  report.machine = core::machine_description();  // while the one-thread setting holds
  std::error_code ignored;
  fs::remove_all(folder, ignored);
  core::configure_threads(restore_threads);
  report.notes =
      "One thread on both sides (LibTorch pool 1, ONNX Runtime intraOpNumThreads 1); random "
      "weights; " +
      std::to_string(N) +
      " timed calls per repetition. ONNX Runtime 1.31.1 "
      "(onnxruntime-node, CPU), timed around session.run inside node, excluding load and "
      "process start. CPU time: our calling thread, the node process; unlike wall time it "
      "leaves out time other processes held the cores. The offline model on a window is what an "
      "app without our "
      "per-frame caching runs for window-mode streaming (one window per frame).";
  return report;
}

}  // namespace mp::bench
