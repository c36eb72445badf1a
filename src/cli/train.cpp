// `mobileposer train`: train the four modules (or some) on a dataset, or fine-tune them.
#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/common.h"
#include "cli/summaries.h"
#include "train/train_options.h"
#include "train/trainer.h"

namespace mp::cli {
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
