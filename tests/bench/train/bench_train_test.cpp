// `mobileposer bench train` on a tiny batch: one sample per figure, the figures' keys in order.
#include "bench/train/bench_train.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/progress.h"

namespace mp::bench {
namespace {

TEST(TrainBenchmark, ReportsSamplesPerSecondAndBareLstm) {
  core::set_progress_mode(core::ProgressMode::kNever);
  TrainBenchmarkOptions o;
  o.batch_size = 2;
  o.frames = 8;
  o.repetitions = 1;
  o.modules = {"foot_contact", "poser"};
  o.device = "cpu";
  const auto report = benchmark_train(o);
  std::vector<std::string> keys;
  for (const auto& f : report.figures) {
    keys.push_back(f.key);
    ASSERT_EQ(f.samples.size(), 1u) << f.key;
  }
  EXPECT_EQ(keys, (std::vector<std::string>{"poser_samples_per_s", "foot_contact_samples_per_s",
                                            "poser_step_ms", "poser_bare_lstm_ms",
                                            "poser_overhead_percent"}));
  EXPECT_GT(report.figures[0].samples[0], 0);
  EXPECT_NE(report.json().find("\"poser_bare_lstm_ms\""), std::string::npos);
}

}  // namespace
}  // namespace mp::bench
