// Physics benchmark: per-frame step() times over a generated motion.
#include "bench/physics/bench_physics.h"

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/runtime.h"
#include "physics/sequence.h"
#include "physics/synthetic_motion.h"

namespace mp::bench {

void PhysicsBenchmarkOptions::validate() const {
  MP_CHECK_INPUT(repetitions >= 1, "bench physics: repetitions must be >= 1");
  MP_CHECK_INPUT(frames >= 4, "bench physics: frames must be >= 4");
}

BenchmarkReport benchmark_physics(const PhysicsBenchmarkOptions& options) {
  options.validate();
  const physics::PhysicsOptimizer optimizer(
      physics::build_character_model(physics::builtin_rest_joints(), physics::kSmplParents,
                                     physics::CharacterOptions{}),
      physics::OptimizerOptions{});
  physics::SyntheticMotionOptions motion_options;
  motion_options.kind = physics::SyntheticMotionKind::kStepping;
  motion_options.frames = options.frames;
  const auto motion = physics::synthetic_motion(optimizer.model(), motion_options);
  BenchmarkFigure median{"optimizer step, median frame", "step_ms_median", "ms", {}, "<= 0.5"};
  BenchmarkFigure p99{"optimizer step, p99 frame", "step_ms_p99", "ms", {}, ""};
  BenchmarkFigure rate{"frames per second", "frames_per_s", "frames/s", {}, ""};
  // Offline (optimize_sequence): the causal pass and the backward one, per input frame.
  BenchmarkFigure offline{
      "offline refinement (both passes), mean per frame", "offline_ms_per_frame", "ms", {}, ""};
  // Streaming (FixedLagSmoother): per frame the causal step and the backward pass over the last
  // online_lag_frames frames.
  const int lag = optimizer.options().online_lag_frames;
  BenchmarkFigure online{
      "online with the fixed-lag smoother (1 + " + std::to_string(lag) + " steps), median frame",
      "online_ms_median",
      "ms",
      {},
      "<= 0.5"};
  for (int rep = 0; rep <= options.repetitions; ++rep) {
    physics::PhysicsState state(optimizer);
    std::vector<double> ms;
    const auto start = std::chrono::steady_clock::now();
    for (const auto& input : motion.input) {
      const auto t0 = std::chrono::steady_clock::now();
      optimizer.step(state, input);
      ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (rep == 0) continue;  // warm-up
    std::sort(ms.begin(), ms.end());
    median.samples.push_back(ms[ms.size() / 2]);
    p99.samples.push_back(ms[std::min(ms.size() - 1, static_cast<size_t>(0.99 * ms.size()))]);
    rate.samples.push_back(static_cast<double>(ms.size()) / seconds);
    const auto offline_start = std::chrono::steady_clock::now();
    physics::optimize_sequence(optimizer, motion.input);
    offline.samples.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - offline_start)
            .count() /
        static_cast<double>(motion.input.size()));
    physics::FixedLagSmoother smoother(optimizer);
    std::vector<double> online_ms;
    for (const auto& input : motion.input) {
      const auto t0 = std::chrono::steady_clock::now();
      smoother.step(input);
      online_ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(online_ms.begin(), online_ms.end());
    online.samples.push_back(online_ms[online_ms.size() / 2]);
  }
  BenchmarkReport report;
  report.title = "bench physics";
  report.machine = core::machine_description() + " (the optimizer itself is single-threaded)";
  report.figures = {median, p99, rate, offline, online};
  report.notes = "input: " + std::to_string(options.frames) +
                 " frames of a generated stepping-in-place motion with pose noise 0.03 rad and "
                 "velocity noise 0.1 m/s "
                 "(physics::synthetic_motion), 30 fps, default options";
  return report;
}

}  // namespace mp::bench
