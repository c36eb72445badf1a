// `mobileposer train`: train the four modules (or some) on a dataset, or fine-tune them.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/common.h"
#include "core/progress.h"
#include "io/table.h"
#include "train/train_options.h"
#include "train/trainer.h"

namespace mp::cli {
namespace {

std::string loss_cell(double value) {
  if (!std::isfinite(value)) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.5g", value);
  return buffer;
}

void print_train_summary(const train::TrainSummary& summary, std::ostream& out) {
  io::Table table(
      {"module", "epochs", "best epoch", "best val loss", "initial val loss", "samples/s", "time"});
  for (const auto& m : summary.modules) {
    table.add_row({train::module_name(m.module), std::to_string(m.epochs),
                   std::to_string(m.best_epoch), loss_cell(m.best_val_loss),
                   loss_cell(m.initial_val_loss),
                   m.epochs_run > 0 ? io::format_fixed(m.samples_per_s, 1) : "-",
                   core::format_duration(m.seconds)});
  }
  out << "train: " << summary.sequences << " sequences, " << summary.frames << " frames, "
      << summary.train_windows << " training / " << summary.val_windows
      << " validation windows, device " << summary.device << ", "
      << core::format_duration(summary.seconds) << "\n\n"
      << table.markdown() << "\n";
  for (const auto& m : summary.modules) {
    const std::string dir = summary.out + "/" + train::module_name(m.module);
    if (!m.best_checkpoint.empty()) {
      print_wrote(m.best_checkpoint, "best " + std::string(train::module_name(m.module)) +
                                         ", epoch " + std::to_string(m.best_epoch) + ", val loss " +
                                         loss_cell(m.best_val_loss));
    }
    print_wrote(dir + "/last.pt", "resumable state after epoch " + std::to_string(m.epochs));
    print_wrote(dir + "/log.jsonl",
                "epochs 0-" + std::to_string(m.history.size()) + "; the same in log.csv");
  }
  if (!summary.model_path.empty()) {
    std::string sources;
    for (const auto& [module, path] : summary.model_sources) {
      sources += (sources.empty() ? "" : ", ") + module + " from " + path;
    }
    print_wrote(summary.model_path, sources);
    print_wrote(summary.model_json, "config, fps, sensor set, combos, sources");
  }
}

}  // namespace

int run_train(int argc, char** argv) {
  auto options = make_options(
      "train",
      "Train the MobilePoser modules (Poser, Joints, FootContact, Velocity; each on GT joint\n"
      "inputs, method.md §6) on dataset files, or fine-tune them from --init.");
  add_config_options(options);
  // clang-format off
  options.add_options()
      ("data", "dataset file(s) (.h5; repeat or comma-separate)",
       cxxopts::value<std::vector<std::string>>())
      ("out", "run folder: <out>/<module>/ checkpoints and logs, <out>/model.pth + model.json",
       cxxopts::value<std::string>())
      ("module", "all, or poser, joints, foot_contact, velocity (comma-separated) "
                 "(default: train.modules, all)",
       cxxopts::value<std::vector<std::string>>())
      ("init", "start from these weights (model.pth or a best-<epoch>.pth); for fine-tuning",
       cxxopts::value<std::string>())
      ("resume", "continue an interrupted run from <out>/<module>/last.pt")
      ("overwrite", "replace existing checkpoints of the modules trained")
      ("device", "cpu, cuda or cuda:N (default: train.device, auto = cuda when available)",
       cxxopts::value<std::string>())
      ("body-model", "SMPL-layout .npz for the Poser's FK loss (default: the built-in body)",
       cxxopts::value<std::string>());
  // clang-format on
  cxxopts::ParseResult result;
  if (!parse(options, argc, argv,
             "mobileposer train --config configs/base.toml --data train.h5 --module all --out "
             "runs/base",
             result)) {
    return 0;
  }
  const auto common = apply_common(result);
  auto opts = train::TrainOptions::from_config(common.config);
  if (result.count("data")) opts.data = result["data"].as<std::vector<std::string>>();
  if (result.count("out")) opts.out = result["out"].as<std::string>();
  if (result.count("module"))
    opts.modules = train::parse_modules(result["module"].as<std::vector<std::string>>());
  if (result.count("init")) opts.init = result["init"].as<std::string>();
  if (result.count("resume")) opts.resume = true;
  if (result.count("overwrite")) opts.overwrite = true;
  if (result.count("device")) opts.device = result["device"].as<std::string>();
  if (result.count("body-model")) opts.body_model = result["body-model"].as<std::string>();
  if (result.count("seed")) opts.seed = common.seed;
  if (common.compat) opts.compat = true;
  opts.validate();
  const auto summary = train::train(opts);
  print_train_summary(summary, std::cout);
  return 0;
}

}  // namespace mp::cli
