// `mobileposer synth`: AMASS folder -> HDF5 dataset.
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "cli/common.h"
#include "cli/summaries.h"
#include "core/error.h"
#include "data/synthesize_dataset.h"

namespace mp::cli {

int run_synth(int argc, char** argv) {
  auto options =
      make_options("synth",
                   "Synthesize IMU data (acceleration + orientation of 5 device slots) from every\n"
                   "AMASS *_poses.npz / *_stageii.npz under a folder into one HDF5 dataset.");
  add_config_options(options);
  options.add_options()("amass", "AMASS root folder (searched recursively)",
                        cxxopts::value<std::string>())(
      "body-model", "SMPL-layout body model .npz (default: the built-in body)",
      cxxopts::value<std::string>())("out", "output dataset file (.h5)",
                                     cxxopts::value<std::string>())(
      "fps", "target frame rate, Hz", cxxopts::value<double>()->default_value("30"))(
      "sensors", "sensor set: mobileposer (thigh pockets) or transpose (lower legs)",
      cxxopts::value<std::string>()->default_value("mobileposer"))(
      "jobs",
      "worker threads, each reading, synthesizing and writing files in turn (0 = one per core)",
      cxxopts::value<int>()->default_value("0"))(
      "compression",
      "output compression: none (largest file, fastest), fast (shuffle + run-length deflate), "
      "small (shuffle + deflate 6)",
      cxxopts::value<std::string>()->default_value("none"))(
      "resume", "continue an interrupted run; files already in the output are skipped")

      ("shard",
       "I/N: only part I (0-based) of N contiguous parts of the sorted file list, so N machines "
       "share the job; train --data reads the parts as one (default: 0/1, all files)",
       cxxopts::value<std::string>());
  cxxopts::ParseResult result;
  if (!parse(options, argc, argv,
             "mobileposer synth --amass ~/AMASS --body-model smpl_male.npz --out train.h5",
             result)) {
    return 0;
  }
  const auto common = apply_common(result);
  auto opts = data::SynthOptions::from_config(common.config);
  set_if_given<std::string>(result, "amass", opts.amass_dir);
  set_if_given<std::string>(result, "body-model", opts.body_model);
  set_if_given<std::string>(result, "out", opts.out);
  set_if_given<double>(result, "fps", opts.fps);
  set_if_given<std::string>(result, "sensors", opts.sensors);
  set_if_given<int>(result, "jobs", opts.jobs);
  set_if_given<std::string>(result, "compression", opts.compression);
  if (result.count("resume")) opts.resume = true;
  if (result.count("shard")) {
    const auto text = result["shard"].as<std::string>();
    const auto slash = text.find('/');
    const bool digits = slash != std::string::npos && slash > 0 && slash + 1 < text.size() &&
                        text.find_first_not_of("0123456789/") == std::string::npos &&
                        text.find('/', slash + 1) == std::string::npos && text.size() <= 12;
    if (!digits) throw Error::bad_input("synth: --shard " + text + ": expected I/N, e.g. 0/4");
    opts.shard_index = std::stoi(text.substr(0, slash));
    opts.shard_count = std::stoi(text.substr(slash + 1));
  }
  if (common.compat) opts.compat = true;
  if (opts.jobs == 0) opts.jobs = common.threads;
  const auto summary = data::synthesize_dataset(opts);
  print_synth_summary(summary, std::cout);
  return 0;
}

}  // namespace mp::cli
