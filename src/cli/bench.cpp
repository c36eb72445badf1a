// `mobileposer bench <what>`: performance figures as a table (or --json).
#include <cstdlib>
#include <iostream>

#include "bench/data/bench_synth.h"
#include "bench/export/bench_export.h"
#include "bench/infer/bench_infer.h"
#include "bench/live/bench_live.h"
#include "bench/physics/bench_physics.h"
#include "bench/train/bench_train.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "core/error.h"
#include "core/resources.h"
#include "core/runtime.h"
#include "train/distributed.h"

namespace mp::cli {

int run_bench(int argc, char** argv) {
  auto options = make_options(
      "bench",
      "Print performance figures: mean ± sd over repetitions after a warm-up,\n"
      "with the machine and thread count. WHAT: synth, train, infer, physics, live, export.");
  options.add_options()("what", "what to measure: synth, train, infer, physics, live, export",
                        cxxopts::value<std::string>())(
      "json", "print one JSON object whose keys carry their units")(
      "repetitions", "timed repetitions per figure", cxxopts::value<int>()->default_value("5"))(
      "batch-size", "train: windows per step", cxxopts::value<int64_t>()->default_value("256"))(
      "frames", "train: frames per window", cxxopts::value<int64_t>()->default_value("125"))(
      "module", "train: modules to time (all, poser, joints, foot_contact, velocity)",
      cxxopts::value<std::vector<std::string>>()->default_value("all"))(
      "reference",
      "train: also time the original's PackedSequence LSTM path once in PyTorch (minutes on CPU)")(
      "device", "train: cpu, cuda or cuda:N (default: cuda when available)",
      cxxopts::value<std::string>()->default_value("auto"))(
      "nproc",
      "train: data-parallel step with these process counts, e.g. 1,2 (global batch "
      "--batch-size split over them; default: off)",
      cxxopts::value<std::vector<int>>())("files",
                                          "synth: AMASS-layout files in the generated corpus",
                                          cxxopts::value<int>()->default_value("500"))(
      "reference-every", "synth: time the original algorithm on every K-th file (1 = all)",
      cxxopts::value<int>()->default_value("4"))("half",
                                                 "export: also time the float16-weight models")(
      "calls", "export: timed calls (windows or steps) per repetition",
      cxxopts::value<int>()->default_value("50"));
  options.parse_positional({"what"});
  options.positional_help("WHAT");
  cxxopts::ParseResult result;
  if (!parse(options, argc, argv, "mobileposer bench synth --json", result)) return 0;
  apply_common(result);
  if (!result.count("what"))
    throw Error::bad_input(
        "bench: say what to measure (synth, train, infer, physics, live, export); see 'mobileposer "
        "bench --help'");
  const std::string what = result["what"].as<std::string>();
  bench::BenchmarkReport report;
  if (what == "synth") {
    bench::SynthBenchmarkOptions opts;
    opts.repetitions = result["repetitions"].as<int>();
    opts.files = result["files"].as<int>();
    opts.reference_every = result["reference-every"].as<int>();
    opts.reference_script = core::find_resource("bench/reference/original_synth.py");
    report = bench::benchmark_synth(opts);
  } else if (what == "physics") {
    bench::PhysicsBenchmarkOptions opts;
    opts.repetitions = result["repetitions"].as<int>();
    report = bench::benchmark_physics(opts);
  } else if (what == "train") {
    bench::TrainBenchmarkOptions opts;
    opts.repetitions = result["repetitions"].as<int>();
    opts.batch_size = result["batch-size"].as<int64_t>();
    opts.frames = result["frames"].as<int64_t>();
    opts.device = result["device"].as<std::string>();
    opts.modules = result["module"].as<std::vector<std::string>>();
    if (result.count("reference"))
      opts.reference_script = core::find_resource("bench/reference/original_lstm_step.py");
    if (result.count("nproc")) {
      train::DistributedOptions dist;
      dist.apply_environment();
      const char* result_path = std::getenv("MP_BENCH_RESULT");
      if (dist.worker && result_path) {  // one of the processes started below
        bench::run_train_benchmark_worker(opts, dist, result_path);
        return 0;
      }
      report = bench::benchmark_train_distributed(opts, result["nproc"].as<std::vector<int>>(),
                                                  std::vector<std::string>(argv, argv + argc));
    } else {
      report = bench::benchmark_train(opts);
    }
  } else if (what == "infer") {
    bench::InferBenchmarkOptions opts;
    opts.repetitions = result["repetitions"].as<int>();
    report = bench::benchmark_infer(opts);
  } else if (what == "export") {
    bench::ExportBenchmarkOptions opts;
    opts.repetitions = result["repetitions"].as<int>();
    opts.calls = result["calls"].as<int>();
    opts.half = result.count("half") > 0;
    opts.onnx_runtime_script = core::find_resource("web/tools/run_onnx.mjs");
    report = bench::benchmark_export(opts);
  } else if (what == "live") {
    bench::LiveBenchmarkOptions opts;
    opts.repetitions = result["repetitions"].as<int>();
    report = bench::benchmark_live(opts);
  } else {
    throw Error::bad_input("bench: unknown benchmark '" + what +
                           "' (known: synth, train, infer, physics, live, export)");
  }
  std::cout << (result.count("json") ? report.json() : report.markdown());
  return 0;
}

}  // namespace mp::cli
