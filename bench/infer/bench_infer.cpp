// Inference benchmark and its targets (docs/style.md §9).
#include "bench/infer/bench_infer.h"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <string>

#include "core/error.h"
#include "core/runtime.h"
#include "infer/detail/lstm_kernel.h"
#include "infer/model.h"
#include "infer/offline.h"
#include "infer/streaming.h"
#include "models/mobileposer_net.h"

namespace mp::bench {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// CPU time of the calling thread, ms: on a shared machine wall time includes the time other
// processes held the core, CPU time does not (with 1 thread it is the work itself).
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

double percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  const auto index =
      static_cast<size_t>(std::min<double>(values.size() - 1, q * (values.size() - 1) + 0.5));
  return values[index];
}

// Per-frame latencies of `frames` steps of a fresh stream (after `warmup` untimed steps); the
// calling thread's CPU time per frame goes to *cpu_ms when given.
std::vector<double> stream_latencies(const infer::StreamingPipeline& pipeline,
                                     const at::Tensor& imu, int frames,
                                     std::vector<double>* cpu_ms = nullptr) {
  infer::StreamState state(pipeline);
  const int warmup = pipeline.warmup_calls() + 2;
  for (int t = 0; t < warmup; ++t) infer::step(pipeline, state, imu[t % imu.size(0)]);
  std::vector<double> out;
  out.reserve(frames);
  for (int t = 0; t < frames; ++t) {
    const auto frame = imu[(warmup + t) % imu.size(0)];
    const double cpu_start = thread_cpu_ms();
    const auto start = Clock::now();
    infer::step(pipeline, state, frame);
    out.push_back(ms_since(start));
    if (cpu_ms) cpu_ms->push_back(thread_cpu_ms() - cpu_start);
  }
  return out;
}

}  // namespace

void InferBenchmarkOptions::validate() const {
  MP_CHECK_INPUT(repetitions >= 1,
                 "bench infer: repetitions = " + std::to_string(repetitions) + ": must be >= 1");
  MP_CHECK_INPUT(offline_frames >= 1, "bench infer: offline_frames = " +
                                          std::to_string(offline_frames) + ": must be >= 1");
  MP_CHECK_INPUT(stream_frames >= 10, "bench infer: stream_frames = " +
                                          std::to_string(stream_frames) + ": must be >= 10");
  MP_CHECK_INPUT(reference_frames >= 0, "bench infer: reference_frames = " +
                                            std::to_string(reference_frames) + ": must be >= 0");
  MP_CHECK_INPUT(!threads.empty(), "bench infer: threads: expected at least one thread count");
  for (int t : threads)
    MP_CHECK_INPUT(t >= 1, "bench infer: threads = " + std::to_string(t) + ": must be >= 1");
}

BenchmarkReport benchmark_infer(const InferBenchmarkOptions& options) {
  options.validate();
  c10::NoGradGuard no_grad;
  const int restore_threads = core::configured_threads();
  at::manual_seed(42);
  const auto model = infer::random_model();
  // Inputs shaped like real ones: masked slots are zero (combo lw_rp), values of unit scale.
  auto imu = at::randn({std::max(options.offline_frames, options.stream_frames + 64), 60}) * 0.5;
  const double floor_y = -0.9;

  BenchmarkReport report;
  report.title = "bench infer";
  for (int threads : options.threads) {
    core::configure_threads(threads);
    const std::string t = std::to_string(threads);
    const std::string tk = t + (threads == 1 ? "_thread" : "_threads");
    const std::string tl = t + (threads == 1 ? " thread" : " threads");

    BenchmarkFigure offline{"offline, " + tl + " (frames/s)",
                            "offline_" + tk + "_frames_per_s",
                            "frames/s",
                            {},
                            ">= 3000"};
    const auto sequence = imu.narrow(0, 0, options.offline_frames);
    infer::predict_offline(
        model.net, sequence.narrow(0, 0, std::min<int64_t>(64, sequence.size(0))), floor_y, {});
    BenchmarkFigure offline_cpu{"offline, 1 thread, per second of CPU time (frames/s)",
                                "offline_cpu_frames_per_s",
                                "frames/s",
                                {},
                                ">= 3000"};
    for (int r = 0; r < options.repetitions; ++r) {
      const double cpu_start = thread_cpu_ms();
      const auto start = Clock::now();
      infer::predict_offline(model.net, sequence, floor_y, {});
      offline.samples.push_back(options.offline_frames / (ms_since(start) / 1000));
      offline_cpu.samples.push_back(options.offline_frames /
                                    ((thread_cpu_ms() - cpu_start) / 1000));
    }

    infer::StreamingOptions window_options;
    const infer::StreamingPipeline window(model, floor_y, window_options);
    infer::StreamingOptions low_options;
    low_options.low_latency = true;
    const infer::StreamingPipeline low(model, floor_y, low_options);
    BenchmarkFigure window_median{"window mode (46 frames, exact), median, " + tl,
                                  "window_" + tk + "_ms_median",
                                  "ms",
                                  {},
                                  threads >= 2 ? "<= 16.7" : "original: 52"};
    BenchmarkFigure window_p99{"window mode (46 frames, exact), p99, " + tl,
                               "window_" + tk + "_ms_p99",
                               "ms",
                               {},
                               threads >= 2 ? "" : "original: 73"};
    BenchmarkFigure low_median{"low-latency mode (stateful), median, " + tl,
                               "low_latency_" + tk + "_ms_median",
                               "ms",
                               {},
                               "<= 3"};
    BenchmarkFigure low_p99{
        "low-latency mode (stateful), p99, " + tl, "low_latency_" + tk + "_ms_p99", "ms", {}, ""};
    BenchmarkFigure window_cpu{"window mode, CPU time per frame, median, 1 thread",
                               "window_cpu_ms_median",
                               "ms",
                               {},
                               "<= 16.7"};
    BenchmarkFigure low_cpu{"low-latency mode, CPU time per frame, median, 1 thread",
                            "low_latency_cpu_ms_median",
                            "ms",
                            {},
                            "<= 3"};
    stream_latencies(window, imu, 10);
    stream_latencies(low, imu, 10);
    for (int r = 0; r < options.repetitions; ++r) {
      std::vector<double> window_cpu_ms, low_cpu_ms;
      const auto w = stream_latencies(window, imu, options.stream_frames, &window_cpu_ms);
      window_median.samples.push_back(percentile(w, 0.5));
      window_p99.samples.push_back(percentile(w, 0.99));
      window_cpu.samples.push_back(percentile(window_cpu_ms, 0.5));
      const auto l = stream_latencies(low, imu, options.stream_frames, &low_cpu_ms);
      low_median.samples.push_back(percentile(l, 0.5));
      low_p99.samples.push_back(percentile(l, 0.99));
      low_cpu.samples.push_back(percentile(low_cpu_ms, 0.5));
    }
    report.figures.insert(report.figures.end(),
                          {offline, window_median, window_p99, low_median, low_p99});
    // CPU time is the work itself only with one thread (with two, the caller's share).
    if (threads == 1)
      report.figures.insert(report.figures.end(), {offline_cpu, window_cpu, low_cpu});

    if (options.reference_frames > 0 && threads == options.threads.front()) {
      infer::StreamingOptions reference_options;
      reference_options.optimized = false;
      const infer::StreamingPipeline reference(model, floor_y, reference_options);
      BenchmarkFigure ref{
          "window mode, straightforward (full LibTorch net per window), median, " + tl,
          "window_reference_" + tk + "_ms_median",
          "ms",
          {},
          ""};
      for (int r = 0; r < options.repetitions; ++r) {
        ref.samples.push_back(percentile(
            stream_latencies(reference, imu, std::max(10, options.reference_frames)), 0.5));
      }
      report.figures.push_back(ref);
    }
  }
  core::configure_threads(restore_threads);
  report.machine = core::machine_description();
  report.notes =
      std::string("Random weights; input ") + std::to_string(options.offline_frames) +
      " frames offline, " + std::to_string(options.stream_frames) +
      " streamed frames per repetition. Window mode: default §8.2 semantics (46-frame "
      "window, bidirectional LSTMs re-run from zero state on every window, per-frame "
      "terms cached). Low-latency mode: one carried step per frame, no window. Kernels: " +
      (infer::detail::uses_avx512() ? "AVX-512 products, AVX2 cells"
                                    : (infer::detail::uses_avx2() ? "AVX2/FMA" : "portable")) +
      ". Wall-clock figures include time other processes held the cores; the CPU-time "
      "rows do not.";
  return report;
}

}  // namespace mp::bench
