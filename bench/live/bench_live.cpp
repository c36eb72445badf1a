// Live-path latency benchmark (docs/style.md §9).
#include "bench/live/bench_live.h"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>

#include <chrono>
#include <future>
#include <thread>

#include "core/error.h"
#include "core/runtime.h"
#include "infer/model.h"
#include "infer/streaming.h"
#include "live/live_job.h"
#include "live/message_sources.h"
#include "live/sensorlogger.h"
#include "live/sockets.h"

namespace mp::bench {

namespace {

// Sends `frames` ticks of a left watch and a right phone (combo lw_rp) at 30 Hz in real time, as
// the app's UDP packets or (http) as one Sensor Logger HTTP Push message per tick.
void send_frames(int port, int frames, bool http) {
  if (port <= 0) return;
  live::UdpSender sender("127.0.0.1", "bench live");
  std::unique_ptr<live::HttpPoster> poster;
  if (http) poster = std::make_unique<live::HttpPoster>("127.0.0.1", port);
  const double unix0 = 1.7e9;
  const auto start = std::chrono::steady_clock::now();
  for (int f = 0; f < frames; ++f) {
    std::this_thread::sleep_until(start +
                                  std::chrono::microseconds(static_cast<int64_t>(f * 1e6 / 30)));
    std::vector<live::SlReading> readings;
    for (live::Device d : {live::Device::kLeftWatch, live::Device::kRightPhone}) {
      live::DevicePacket p;
      p.device = d;
      p.unix_s = unix0 + f / 30.0;
      p.sensor_s = 500 + f / 30.0;
      p.acc_g = {0.01 * std::sin(f * 0.1), 0.02, -0.01};
      const Eigen::Quaterniond q(
          Eigen::AngleAxisd(0.3 * std::sin(f * 0.05), Eigen::Vector3d::UnitY()));
      p.quat_xyzw = {q.x(), q.y(), q.z(), q.w()};
      if (!http) {
        sender.send(port, live::format_packet(p));
        continue;
      }
      const auto kind = d == live::Device::kLeftWatch ? live::SlKind::kWatch : live::SlKind::kPhone;
      for (auto& r : live::to_sensorlogger_readings(p, kind, live::SlConventionMode::kIos, 0))
        readings.push_back(std::move(r));
    }
    if (http) poster->post("/data", live::sensorlogger_message(f, "bench", "bench", readings));
  }
}

live::LiveSummary run_once(const infer::StreamingPipeline& pipeline, bool low_latency, int frames,
                           bool http = false) {
  live::LiveOptions options;
  options.listen = "127.0.0.1:0";
  if (http) {
    options.sensorlogger = "127.0.0.1:0";
    options.conventions = "ios";  // detection would hold the first readings back
  }
  options.low_latency = low_latency;
  options.idle_exit_s = 1;
  options.duration_s = frames / 30.0 + 10;
  options.session.calibration = live::Calibration{};
  for (live::Device d : {live::Device::kLeftWatch, live::Device::kRightPhone})
    options.session.calibration->devices[static_cast<int>(d)] = live::DeviceCalibration{};
  options.send = "127.0.0.1:9";  // the JSON encoding and send are part of the path measured
  std::promise<int> port;
  bool told = false;
  options.on_listening = [&](const std::vector<int>& ports) {
    told = true;
    port.set_value(ports.front());
  };
  auto future = port.get_future();
  std::thread sender([&] { send_frames(future.get(), frames, http); });
  live::LiveSummary summary;
  try {
    summary = live::run_live(options, pipeline);
  } catch (...) {
    if (!told) port.set_value(0);  // releases the sender (port 0: nothing is sent)
    sender.join();
    throw;
  }
  sender.join();
  return summary;
}

}  // namespace

void LiveBenchmarkOptions::validate() const {
  MP_CHECK_INPUT(repetitions >= 1,
                 "bench live: repetitions = " + std::to_string(repetitions) + ": must be >= 1");
  MP_CHECK_INPUT(frames >= 10,
                 "bench live: frames = " + std::to_string(frames) + ": must be >= 10");
}

BenchmarkReport benchmark_live(const LiveBenchmarkOptions& options) {
  options.validate();
  c10::NoGradGuard no_grad;
  at::manual_seed(42);
  const auto model = infer::random_model();
  BenchmarkReport report;
  report.title = "bench live";
  for (bool low : {false, true}) {
    infer::StreamingOptions streaming;
    streaming.low_latency = low;
    const infer::StreamingPipeline pipeline(model, -0.9, streaming);
    const std::string name = low ? "low-latency mode" : "window mode";
    const std::string key = low ? "low_latency" : "window";
    BenchmarkFigure median{
        name + ", packet-in -> pose-out, median", key + "_ms_median", "ms", {}, ""};
    BenchmarkFigure p99{name + ", packet-in -> pose-out, p99", key + "_ms_p99", "ms", {}, ""};
    run_once(pipeline, low, 10);  // warm-up
    for (int r = 0; r < options.repetitions; ++r) {
      const auto s = run_once(pipeline, low, options.frames);
      median.samples.push_back(s.latency_median_ms);
      p99.samples.push_back(s.latency_p99_ms);
    }
    report.figures.push_back(median);
    report.figures.push_back(p99);
    if (low) continue;
    // The same path behind Sensor Logger's HTTP Push: server thread, JSON, the adapter.
    const std::string http = "window mode, Sensor Logger HTTP post-in -> pose-out, ";
    BenchmarkFigure http_median{http + "median", "http_window_ms_median", "ms", {}, ""};
    BenchmarkFigure http_p99{http + "p99", "http_window_ms_p99", "ms", {}, ""};
    run_once(pipeline, low, 10, true);  // warm-up
    for (int r = 0; r < options.repetitions; ++r) {
      const auto s = run_once(pipeline, low, options.frames, true);
      http_median.samples.push_back(s.latency_median_ms);
      http_p99.samples.push_back(s.latency_p99_ms);
    }
    report.figures.push_back(http_median);
    report.figures.push_back(http_p99);
  }
  report.machine = core::machine_description();
  report.notes =
      "Loopback UDP on 127.0.0.1: a left watch and a right phone (combo lw_rp) at 30 Hz in real "
      "time, " +
      std::to_string(options.frames) +
      " ticks per repetition, saved identity calibration, JSON frames sent over UDP; the HTTP "
      "figures post one Sensor Logger message per tick (watch and phone readings) to live "
      "--sensorlogger on loopback instead. Latency = "
      "receive of the packet that completed a tick -> its call's frame emitted (window mode adds "
      "5 frames = 167 ms of look-ahead, low-latency mode none). Random weights.";
  return report;
}

}  // namespace mp::bench
