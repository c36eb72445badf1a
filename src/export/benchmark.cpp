// Export benchmark: ONNX Runtime vs our inference, same machine, same run (STYLE.md §9).
#include "export/benchmark.h"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>

#include <algorithm>
#include <chrono>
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

namespace mp::exporting {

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

// Splits per-call times into repetitions of `calls` and adds each repetition's median / p99.
void add_repetitions(const std::vector<double>& ms, int calls, core::BenchmarkFigure& med,
                     core::BenchmarkFigure& p99) {
  for (size_t start = 0; start + calls <= ms.size(); start += calls) {
    const std::vector<double> rep(ms.begin() + start, ms.begin() + start + calls);
    med.samples.push_back(median(rep));
    p99.samples.push_back(percentile99(rep));
  }
}

template <typename F>
std::vector<double> time_calls(int n, F&& f) {
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const auto start = Clock::now();
    f(i);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  return ms;
}

std::string write_model(const models::MobilePoserNet& net, ExportMode mode, bool half,
                        const fs::path& path) {
  OnnxModelOptions o;
  o.mode = mode;
  o.half = half;
  o.floor_y = -0.9;
  const auto model = build_onnx_model(net, o);
  std::ofstream(path, std::ios::binary).write(model.bytes.data(),
                                              static_cast<std::streamsize>(model.bytes.size()));
  return path.string();
}

}  // namespace

void ExportBenchmarkOptions::validate() const {
  MP_CHECK_INPUT(repetitions >= 1, "bench export: repetitions = " + std::to_string(repetitions) + ": must be >= 1");
  MP_CHECK_INPUT(window_frames >= 1, "bench export: window_frames = " + std::to_string(window_frames) + ": must be >= 1");
  MP_CHECK_INPUT(calls >= 5, "bench export: calls = " + std::to_string(calls) + ": must be >= 5");
}

core::BenchmarkReport benchmark_export(const ExportBenchmarkOptions& options) {
  options.validate();
  const OnnxRuntime runtime(options.onnx_runtime_script);
  MP_CHECK_INPUT(runtime.available(), "bench export: " + runtime.unavailable_reason());
  c10::NoGradGuard no_grad;
  const int restore_threads = core::configured_threads();
  core::configure_threads(1);
  at::manual_seed(42);
  const auto model = infer::random_model();
  const double floor_y = -0.9;
  const int R = options.repetitions, N = options.calls, W = options.window_frames;
  const auto imu = check_input(std::max(W, N + 16));
  const auto window = imu.narrow(0, 0, W).contiguous();

  std::string folder_pattern = (fs::temp_directory_path() / "mobileposer-bench-XXXXXX").string();
  MP_CHECK(mkdtemp(folder_pattern.data()) != nullptr, "bench export: cannot create a temp folder");
  const fs::path folder = folder_pattern;

  core::BenchmarkReport report;
  report.title = "bench export";
  auto figure = [](const std::string& name, const std::string& key) {
    return core::BenchmarkFigure{name, key, "ms", {}, ""};
  };
  const std::string w = std::to_string(W);

  // Ours: predict_offline on the window, the window-mode streaming step, the low-latency step.
  auto ours_window = figure("ours: offline on one " + w + "-frame window, median", "ours_window_ms_median");
  auto ours_window_p99 = figure("ours: offline on one " + w + "-frame window, p99", "ours_window_ms_p99");
  infer::predict_offline(model.net, window, floor_y, {});
  add_repetitions(time_calls(R * N, [&](int) { infer::predict_offline(model.net, window, floor_y, {}); }),
                  N, ours_window, ours_window_p99);

  auto ours_stream = figure("ours: window-mode streaming step (46 frames, cached), median", "ours_window_step_ms_median");
  auto ours_stream_p99 = figure("ours: window-mode streaming step, p99", "ours_window_step_ms_p99");
  infer::StreamingOptions window_options;
  const infer::StreamingPipeline window_pipeline(model, floor_y, window_options);
  infer::StreamState window_state(window_pipeline);
  for (int t = 0; t < 50; ++t) infer::step(window_pipeline, window_state, imu[t % imu.size(0)]);
  add_repetitions(time_calls(R * N, [&](int i) { infer::step(window_pipeline, window_state, imu[i % imu.size(0)]); }),
                  N, ours_stream, ours_stream_p99);

  auto ours_step = figure("ours: low-latency step, median", "ours_step_ms_median");
  auto ours_step_p99 = figure("ours: low-latency step, p99", "ours_step_ms_p99");
  infer::StreamingOptions low_options;
  low_options.low_latency = true;
  const infer::StreamingPipeline low_pipeline(model, floor_y, low_options);
  infer::StreamState low_state(low_pipeline);
  for (int t = 0; t < 10; ++t) infer::step(low_pipeline, low_state, imu[t]);
  add_repetitions(time_calls(R * N, [&](int i) { infer::step(low_pipeline, low_state, imu[i % imu.size(0)]); }),
                  N, ours_step, ours_step_p99);
  report.figures.insert(report.figures.end(), {ours_window, ours_window_p99, ours_stream,
                                               ours_stream_p99, ours_step, ours_step_p99});

  // ONNX Runtime: one session per model, timed inside the script (session.run only).
  std::vector<bool> precisions = {false};
  if (options.half) precisions.push_back(true);
  for (bool half : precisions) {
    const std::string tag = half ? " (fp16 weights)" : "";
    const std::string key = half ? "_fp16" : "";
    const auto offline_path = write_model(model.net, ExportMode::kOffline, half, folder / ("offline" + key + ".onnx"));
    const auto step_path = write_model(model.net, ExportMode::kStep, half, folder / ("step" + key + ".onnx"));
    OnnxRuntimeRequest offline_request;
    offline_request.model = offline_path;
    offline_request.inputs = {{"imu", window.unsqueeze(0)}};
    offline_request.calls = R * N;
    offline_request.warmup = 5;
    auto ort_window = figure("ONNX Runtime: offline model on one " + w + "-frame window" + tag + ", median",
                             "onnxruntime_window" + key + "_ms_median");
    auto ort_window_p99 = figure("ONNX Runtime: offline model on one " + w + "-frame window" + tag + ", p99",
                                 "onnxruntime_window" + key + "_ms_p99");
    add_repetitions(runtime.run(offline_request).ms, N, ort_window, ort_window_p99);

    OnnxRuntimeRequest step_request;
    step_request.model = step_path;
    step_request.inputs = {{"imu", imu.narrow(0, 0, N)}};
    for (const auto& s : initial_step_state(model.net)) step_request.inputs.push_back(s);
    step_request.loop_input = "imu";
    step_request.calls = R;  // each call is a loop of N steps
    step_request.warmup = 1;
    auto ort_step = figure("ONNX Runtime: step model" + tag + ", median", "onnxruntime_step" + key + "_ms_median");
    auto ort_step_p99 = figure("ONNX Runtime: step model" + tag + ", p99", "onnxruntime_step" + key + "_ms_p99");
    add_repetitions(runtime.run(step_request).ms, N, ort_step, ort_step_p99);
    report.figures.insert(report.figures.end(), {ort_window, ort_window_p99, ort_step, ort_step_p99});
  }
  std::error_code ignored;
  fs::remove_all(folder, ignored);
  core::configure_threads(restore_threads);
  report.machine = core::machine_description();
  report.notes = "One thread on both sides (LibTorch pool 1, ONNX Runtime intraOpNumThreads 1); random "
                 "weights; " + std::to_string(N) + " timed calls per repetition. ONNX Runtime 1.31.1 "
                 "(onnxruntime-node, CPU), timed around session.run inside node, excluding load and "
                 "process start. The offline model on a window is what an app without our "
                 "per-frame caching runs for window-mode streaming (one window per frame).";
  return report;
}

}  // namespace mp::exporting
