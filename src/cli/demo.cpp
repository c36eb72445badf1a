// `mobileposer demo`: the main job end to end on generated data (grows with each capability).
#include <filesystem>
#include <iostream>

#include "cli/commands.h"
#include "cli/common.h"
#include "cli/summaries.h"
#include "core/atomic_file.h"
#include "core/log.h"
#include "core/progress.h"
#include "data/motions.h"
#include "data/synthesize_dataset.h"
#include "io/table.h"

namespace mp::cli {

int run_demo(int argc, char** argv) {
  auto options = make_options("demo", "Run the main job on embedded defaults: generate motions, synthesize IMU data\n"
                                      "with the built-in body and print a summary of the dataset.");
  options.add_options()
      ("out", "output folder", cxxopts::value<std::string>()->default_value("demo"))
      ("duration-scale", "scale of the generated motion library", cxxopts::value<double>()->default_value("1"));
  cxxopts::ParseResult result;
  if (!parse(options, argc, argv, "mobileposer demo --out demo/", result)) return 0;
  const auto common = apply_common(result);
  const std::string out = result["out"].as<std::string>();
  core::create_directories(out);

  core::log_info("demo: 1/3 generating motions");
  data::MotionsOptions motions;
  motions.seed = common.seed;
  motions.duration_scale = result["duration-scale"].as<double>();
  core::Progress progress("motions", 0, "clips");
  const auto library = data::write_motion_library(out + "/amass", motions, &progress);
  progress.finish();
  print_wrote(library.root, std::to_string(library.clips) + " clips, " +
                                io::format_fixed(library.duration_s / 60.0, 1) + " min");

  core::log_info("demo: 2/3 synthesizing IMU data");
  data::SynthOptions synth;
  synth.amass_dir = out + "/amass";
  synth.out = out + "/train.h5";
  synth.jobs = common.threads;
  print_synth_summary(data::synthesize_dataset(synth), std::cout);

  core::log_info("demo: 3/3 dataset summary");
  std::cout << "\n";
  print_dataset_summary(synth.out, std::cout);
  return 0;
}

}  // namespace mp::cli
