// Training-step benchmark and its synthetic dataset.
#include "bench/train/bench_train.h"

#include <torch/torch.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "body/body_model.h"
#include "core/constants.h"
#include "core/error.h"
#include "core/json.h"
#include "core/process.h"
#include "core/rotations.h"
#include "core/runtime.h"
#include "data/synthesis.h"
#include "data/training_data.h"
#include "io/dataset_file.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "train/detail/module_step.h"
#include "train/detail/run_setup.h"
#include "train/distributed.h"
#include "train/train_options.h"

namespace mp::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

void synchronize(const c10::Device& device) {
  if (device.is_cuda()) torch::cuda::synchronize(device.index() < 0 ? -1 : device.index());
}

double elapsed_ms(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Two sequences × 12 combos × m windows of exactly `frames` frames, repeated to `count` items:
// every batch is full and has equal lengths (the Rnn fast path, as real 125-frame windows are
// except the last).
struct BenchData {
  BenchData(const std::string& path, const data::TrainingDataOptions& options)
      : data({path}, options) {}
  data::TrainingData data;
  std::vector<data::WindowItem> items;
};
std::unique_ptr<BenchData> bench_dataset(const TrainBenchmarkOptions& options,
                                         const std::string& dir, int64_t count) {
  const int64_t combos = 12;
  const int64_t windows = (options.batch_size + 2 * combos - 1) / (2 * combos);
  write_synthetic_training_dataset(dir + "/bench.h5", 2, windows * options.frames, options.seed);
  data::TrainingDataOptions data_options;
  data_options.window = options.frames;
  data_options.val_fraction = 0;
  auto out = std::make_unique<BenchData>(dir + "/bench.h5", data_options);
  while (static_cast<int64_t>(out->items.size()) < count) {
    out->items.insert(out->items.end(), out->data.train_items().begin(),
                      out->data.train_items().end());
  }
  return out;
}

// The method's step settings of module m (noise as trained), FK loss on `rest` joints.
train::detail::StepSettings bench_settings(train::ModuleKind m, const at::Tensor& rest) {
  train::detail::StepSettings settings;
  settings.module = m;
  settings.rest_joints = rest;
  settings.noise_std = train::default_module_options(m).noise_std;
  return settings;
}

struct TempDir {
  std::string dir;
  explicit TempDir(const std::string& name)
      : dir((fs::temp_directory_path() / (name + std::to_string(::getpid()))).string()) {
    fs::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

}  // namespace

void TrainBenchmarkOptions::validate() const {
  MP_CHECK_INPUT(batch_size >= 1,
                 "bench: --batch-size " + std::to_string(batch_size) + ": must be >= 1");
  MP_CHECK_INPUT(frames >= 4, "bench: --frames " + std::to_string(frames) + ": must be >= 4");
  MP_CHECK_INPUT(repetitions >= 1,
                 "bench: --repetitions " + std::to_string(repetitions) + ": must be >= 1");
  train::parse_modules(modules);
}

void write_synthetic_training_dataset(const std::string& path, int64_t sequences, int64_t frames,
                                      uint64_t seed, bool has_translation) {
  MP_CHECK(sequences >= 1 && frames >= 1, "synthetic dataset size");
  const auto body = body::BodyModel::builtin();
  io::DatasetAttributes attributes;
  attributes.source = "synthetic";
  attributes.body_model_sha256 = body->sha256();
  attributes.has_translation = has_translation;
  io::DatasetWriter writer(path, attributes);
  auto generator = at::make_generator<at::CPUGeneratorImpl>(seed);
  const auto uniform = [&](std::vector<int64_t> sizes, double low, double high) {
    return at::empty(sizes, at::kFloat).uniform_(low, high, generator);
  };
  const auto t = torch::arange(frames, torch::kFloat).reshape({frames, 1, 1});
  for (int64_t s = 0; s < sequences; ++s) {
    // Smooth rotations: per joint and axis a sinusoid of 0.2-1 Hz (at 30 fps), up to 0.5 rad.
    const auto amplitude = uniform({1, 24, 3}, -0.5, 0.5);
    const auto omega = uniform({1, 24, 3}, 2 * core::kPi * 0.2 / 30, 2 * core::kPi * 1.0 / 30);
    const auto phase = uniform({1, 24, 3}, 0, 2 * core::kPi);
    const auto pose = core::axis_angle_to_matrix(amplitude * torch::sin(omega * t + phase));
    auto tran = torch::cumsum(uniform({frames, 3}, -0.02, 0.03), 0);
    if (!has_translation) tran.zero_();
    const auto acc = uniform({frames, 5, 3}, -5, 5);
    const auto ori = core::axis_angle_to_matrix(uniform({1, 5, 3}, -1, 1) *
                                                torch::sin(0.1 * t + uniform({1, 5, 3}, 0, 3)));
    writer.append(
        data::posed_record(*body, "synthetic_" + std::to_string(s), pose, tran, acc, ori));
  }
  writer.close();
}

BenchmarkReport benchmark_train(const TrainBenchmarkOptions& options) {
  options.validate();
  const auto device = train::detail::resolve_device(options.device, "bench --device");
  // The same memory and thread policy as train().
  core::keep_freed_memory();
  const core::TrainingThreads training_threads;
  const auto modules = train::parse_modules(options.modules);
  const TempDir temp("mobileposer-bench-train-");
  const std::string& dir = temp.dir;
  const auto data = bench_dataset(options, dir, options.batch_size * (options.repetitions + 1));
  const auto& items = data->items;
  torch::manual_seed(options.seed);
  models::MobilePoserNet net;
  net->to(device);
  const auto rest = body::rest_shape(*body::BodyModel::builtin(), at::Tensor()).joints.to(device);
  const std::string shape =
      std::to_string(options.batch_size) + "×" + std::to_string(options.frames);

  BenchmarkReport report;
  report.title = "bench train";
  std::vector<double> poser_ms;
  for (const auto m : modules) {
    const auto defaults = train::default_module_options(m);
    const auto settings = bench_settings(m, rest);
    auto& module = train::detail::module_of(*net, m);
    module.train();
    auto optimizer = train::detail::make_optimizer(module, defaults);
    // The trainer's step: prefetched batch, copy to the device, forward, loss, backward,
    // clipping, optimizer step.
    data::BatchLoader loader(data->data, items, options.batch_size, /*shuffle=*/true,
                             /*drop_last=*/true, options.seed);
    BenchmarkFigure figure{std::string(train::module_name(m)) + " training step, " + shape,
                           std::string(train::module_name(m)) + "_samples_per_s",
                           "samples/s",
                           {},
                           ""};
    for (int rep = 0; rep <= options.repetitions; ++rep) {
      synchronize(device);
      const auto start = Clock::now();
      const auto batch = train::detail::batch_to_device(*loader.next(), device);
      optimizer->zero_grad();
      const auto loss = train::detail::module_loss(*net, settings, batch, /*add_noise=*/true);
      loss.total.backward();
      torch::nn::utils::clip_grad_norm_(module.parameters(), defaults.grad_clip_norm);
      optimizer->step();
      synchronize(device);
      const double ms = elapsed_ms(start);
      if (rep == 0) continue;  // warm-up
      figure.samples.push_back(static_cast<double>(options.batch_size) / (ms / 1000));
      if (m == train::ModuleKind::kPoser) poser_ms.push_back(ms);
    }
    report.figures.push_back(figure);
  }

  // The Poser's LSTM alone (the largest module, 2,712,928 parameters, §5.3) on the same batch:
  // input [B,T,256] with gradient, as Linear1 produces it in the step.
  {
    auto& lstm = net->pose->pose->rnn;
    lstm->train();
    BenchmarkFigure bare{
        "poser bare LSTM forward + backward, " + shape, "poser_bare_lstm_ms", "ms", {}, ""};
    for (int rep = 0; rep <= options.repetitions; ++rep) {
      const auto x = torch::randn({options.batch_size, options.frames, lstm->options.input_size()},
                                  torch::TensorOptions().device(device).requires_grad(true));
      lstm->zero_grad();
      synchronize(device);
      const auto start = Clock::now();
      const auto out = std::get<0>(lstm->forward(x));
      out.sum().backward();
      synchronize(device);
      const double ms = elapsed_ms(start);
      if (rep > 0) bare.samples.push_back(ms);
    }
    if (!poser_ms.empty()) {
      BenchmarkFigure step{"poser full training step, " + shape, "poser_step_ms", "ms", poser_ms,
                           ""};
      BenchmarkFigure overhead{
          "poser step overhead over bare LSTM (data, losses, FK loss, optimizer)",
          "poser_overhead_percent",
          "%",
          {},
          "<= 30"};
      for (size_t i = 0; i < poser_ms.size() && i < bare.samples.size(); ++i) {
        overhead.samples.push_back(100.0 * (poser_ms[i] / bare.samples[i] - 1));
      }
      report.figures.push_back(step);
      report.figures.push_back(bare);
      report.figures.push_back(overhead);
    } else {
      report.figures.push_back(bare);
    }
  }
  std::string reference_note =
      "original's path not run (needs " + options.python + " with torch and --reference)";
  if (!options.reference_script.empty() &&
      core::program_succeeds({options.python, "-c", "import torch"})) {
    const std::string out = dir + "/reference.json";
    if (core::run_program(
            {options.python, options.reference_script, "--batch-size",
             std::to_string(options.batch_size), "--frames", std::to_string(options.frames),
             "--threads", std::to_string(core::configured_threads())},
            {out, "/dev/null"}) == 0) {
      // A reference that printed something else costs its figures, not the whole benchmark.
      core::Json result;
      try {
        result = core::read_json_file(out);
      } catch (const Error& e) {
        reference_note = std::string("original's path: output not used: ") + e.what();
      }
      const auto number = [&](const std::string& key) {
        const auto it = result.find(key);
        return it != result.end() && it->is_number() ? it->get<double>() : std::nan("");
      };
      const double packed = number("packed_forward_ms") + number("packed_backward_ms");
      const double unpacked = number("unpacked_forward_ms") + number("unpacked_backward_ms");
      if (std::isfinite(packed) && std::isfinite(unpacked)) {
        report.figures.push_back(
            {"original's path: poser LSTM forward + backward on a "
             "PackedSequence (PyTorch), " +
                 shape,
             "original_packed_lstm_ms",
             "ms",
             {packed},
             ""});
        report.figures.push_back({"the same PyTorch LSTM without packing, " + shape,
                                  "original_unpacked_lstm_ms",
                                  "ms",
                                  {unpacked},
                                  ""});
        if (!poser_ms.empty()) {
          BenchmarkFigure speedup{
              "speed-up: our full poser step vs the original's packed LSTM alone",
              "poser_speedup_vs_original",
              "x",
              {},
              ">= 10"};
          for (double ms : poser_ms) speedup.samples.push_back(packed / ms);
          report.figures.push_back(speedup);
        }
        reference_note = "original's path: bench/reference/original_lstm_step.py, run once";
      }
    }
  }
  report.machine = core::machine_description() + ", device " + device.str();
  report.notes =
      "batch of " + shape +
      " equal-length windows (synthetic data, built-in body), one warm-up step, " +
      std::to_string(options.repetitions) +
      " timed steps per module; each step = prefetched batch, forward, loss, backward, gradient "
      "clipping (norm 1), Adam/AdamW step; " +
      reference_note;
  return report;
}

void run_train_benchmark_worker(const TrainBenchmarkOptions& options,
                                const train::DistributedOptions& distributed,
                                const std::string& result_path) {
  options.validate();
  core::keep_freed_memory();
  const core::TrainingThreads training_threads;
  train::ProcessGroup group(distributed);
  const int rank = group.rank(), world = group.size();
  const TempDir temp("mobileposer-bench-train-rank" + std::to_string(rank) + "-");
  const auto data =
      bench_dataset(options, temp.dir, options.batch_size * (options.repetitions + 1));
  torch::manual_seed(options.seed);
  models::MobilePoserNet net;
  const auto rest = body::rest_shape(*body::BodyModel::builtin(), at::Tensor()).joints;
  std::ostringstream out;
  for (const auto m : train::parse_modules(options.modules)) {
    const auto defaults = train::default_module_options(m);
    const auto settings = bench_settings(m, rest);
    auto& module = train::detail::module_of(*net, m);
    module.train();
    auto optimizer = train::detail::make_optimizer(module, defaults);
    train::GradientReducer reducer(group, module.parameters(), distributed.bucket_mb);
    // The trainer's split: each global batch of batch_size windows cut into the ranks' slices.
    std::vector<std::vector<data::WindowItem>> local;
    for (const auto& global :
         data::batch_groups(data->items, options.batch_size, true, true, options.seed)) {
      local.push_back(train::rank_slice(global, rank, world));
    }
    local.resize(static_cast<size_t>(options.repetitions) + 1);
    data::BatchLoader loader(data->data, local);
    for (int rep = 0; rep <= options.repetitions; ++rep) {
      group.barrier("the step start");  // all ranks start the timed step together
      const auto start = Clock::now();
      const auto batch = *loader.next();
      optimizer->zero_grad();
      reducer.begin_step();
      const auto loss = train::detail::module_loss(*net, settings, batch, /*add_noise=*/true);
      (loss.total * (static_cast<double>(batch.size()) / static_cast<double>(options.batch_size)))
          .backward();
      reducer.finish_step();
      torch::nn::utils::clip_grad_norm_(module.parameters(), defaults.grad_clip_norm);
      optimizer->step();
      const double ms = elapsed_ms(start);
      if (rep > 0) {
        out << train::module_name(m) << " " << ms << " " << reducer.last_wait_s() * 1000 << " "
            << reducer.num_buckets() << "\n";
      }
    }
  }
  // The whole net's gradient as one blocking all-reduce: the communication volume of a step
  // when nothing overlaps.
  int64_t parameters = 0;
  for (const auto& p : net->parameters()) parameters += p.numel();
  std::vector<at::Tensor> flat{torch::zeros({parameters})};
  for (int rep = 0; rep <= options.repetitions; ++rep) {
    group.barrier("the all-reduce start");
    const auto start = Clock::now();
    group.all_reduce_sum(flat, "the all-reduce benchmark");
    const double ms = elapsed_ms(start);
    if (rep > 0) out << "allreduce " << ms << " " << parameters << "\n";
  }
  group.barrier("the end of the benchmark");
  if (rank == 0) {
    std::ofstream file(result_path);
    file << out.str();
  }
}

BenchmarkReport benchmark_train_distributed(const TrainBenchmarkOptions& options,
                                            const std::vector<int>& nprocs,
                                            const std::vector<std::string>& arguments) {
  options.validate();
  MP_CHECK_INPUT(!nprocs.empty(), "bench: --nproc: no process count given");
  for (const int n : nprocs) {
    MP_CHECK_INPUT(n >= 1 && options.batch_size >= n,
                   "bench: --nproc " + std::to_string(n) + ": must be in [1, --batch-size]");
  }
  const TempDir temp("mobileposer-bench-nproc-");
  BenchmarkReport report;
  report.title = "bench train --nproc";
  const std::string shape =
      std::to_string(options.batch_size) + "×" + std::to_string(options.frames);
  int64_t parameters = 0;
  for (const int n : nprocs) {
    const std::string result = temp.dir + "/result-" + std::to_string(n) + ".txt";
    train::DistributedOptions launch;
    launch.nproc = n;
    const int threads = std::max(1, core::configured_threads() / n);
    std::vector<std::string> args = arguments;
    args.push_back("--threads");
    args.push_back(std::to_string(threads));
    const int code = train::launch_workers(launch, args, {"MP_BENCH_RESULT=" + result});
    MP_CHECK(code == 0, "bench: the workers of --nproc " + std::to_string(n) + " failed (exit " +
                            std::to_string(code) + ")");
    std::map<std::string, std::array<BenchmarkFigure, 3>> rows;
    std::vector<std::string> order;
    BenchmarkFigure allreduce;
    std::ifstream in(result);
    for (std::string line; std::getline(in, line);) {
      std::istringstream fields(line);
      std::string name;
      double a = 0, b = 0;
      fields >> name >> a >> b;
      const std::string tag = std::to_string(n) + " proc × " + std::to_string(threads) + " thr";
      const std::string key = "nproc" + std::to_string(n) + "_";
      if (name == "allreduce") {
        parameters = static_cast<int64_t>(b);
        allreduce.name = tag + ": all-reduce of the whole net's gradient (" +
                         std::to_string(parameters) + " float32, blocking)";
        allreduce.key = key + "allreduce_ms";
        allreduce.unit = "ms";
        allreduce.samples.push_back(a);
        continue;
      }
      if (!rows.count(name)) {
        order.push_back(name);
        auto& r = rows[name];
        r[0] = {tag + ": " + name + " step, " + shape + " global",
                key + name + "_samples_per_s",
                "samples/s",
                {},
                ""};
        r[1] = {tag + ": " + name + " all-reduce wait after backward",
                key + name + "_allreduce_wait_ms",
                "ms",
                {},
                ""};
        r[2] = {tag + ": " + name + " all-reduce wait share of the step",
                key + name + "_allreduce_share_percent",
                "%",
                {},
                ""};
      }
      auto& r = rows[name];
      r[0].samples.push_back(static_cast<double>(options.batch_size) / (a / 1000));
      r[1].samples.push_back(b);
      r[2].samples.push_back(100 * b / a);
    }
    MP_CHECK(!order.empty(), "bench: no results from the workers of --nproc " + std::to_string(n));
    for (const auto& name : order) {
      for (auto& f : rows[name]) report.figures.push_back(f);
    }
    if (n > 1) report.figures.push_back(allreduce);
  }
  report.machine = core::machine_description();
  report.notes = "global batch of " + shape +
                 " equal-length windows split over the processes (threads = cores / processes), "
                 "one warm-up step, " +
                 std::to_string(options.repetitions) +
                 " timed steps; a step = forward, loss, backward with the bucketed gradient "
                 "all-reduce (Gloo over 127.0.0.1) overlapping it, clipping, Adam; the wait is "
                 "the communication left after backward";
  return report;
}

}  // namespace mp::bench
