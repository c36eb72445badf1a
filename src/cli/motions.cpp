// `mobileposer motions`: generated AMASS-format clips.
#include <iostream>

#include "cli/commands.h"
#include "cli/common.h"
#include "core/error.h"
#include "core/progress.h"
#include "io/table.h"
#include "motion/motions.h"

namespace mp::cli {

int run_motions(int argc, char** argv) {
  auto options = make_options(
      "motions",
      "Write a folder of generated AMASS-format clips (walking, jogging, turning, jumping,\n"
      "jumping jacks, arm waving, squats, sitting down, standing still), so that\n"
      "everything runs with no download. Layout: OUT/<sub-dataset>/<subject>/<clip>_poses.npz.");
  options.add_options()("out", "output folder", cxxopts::value<std::string>())(
      "duration-scale", "multiply every clip's duration",
      cxxopts::value<double>()->default_value("1"))(
      "fps",
      "comma-separated rates in Hz; each clip once per rate (default: each clip's own 60/100/120 "
      "Hz)",
      cxxopts::value<std::vector<double>>())("clips", "comma-separated clip names (default: all)",
                                             cxxopts::value<std::vector<std::string>>())(
      "sub-dataset", "folder name below OUT",
      cxxopts::value<std::string>()->default_value("Generated"));
  cxxopts::ParseResult result;
  if (!parse(options, argc, argv, "mobileposer motions --out motions/ --seed 1", result)) return 0;
  const auto common = apply_common(result);
  if (!result.count("out"))
    throw Error::bad_input("motions: --out is required (see 'mobileposer motions --help')");
  motion::MotionsOptions opts;
  opts.seed = common.seed;
  opts.duration_scale = result["duration-scale"].as<double>();
  set_if_given<std::vector<double>>(result, "fps", opts.fps);
  set_if_given<std::vector<std::string>>(result, "clips", opts.clips);
  opts.sub_dataset = result["sub-dataset"].as<std::string>();
  opts.validate();
  const std::string out = result["out"].as<std::string>();
  core::Progress progress("motions", 0, "clips");
  const auto summary = motion::write_motion_library(out, opts, &progress);
  progress.finish();
  print_wrote(summary.root, std::to_string(summary.clips) + " clips, " +
                                io::format_count(summary.frames) + " frames, " +
                                io::format_fixed(summary.duration_s / 60.0, 1) + " min");
  return 0;
}

}  // namespace mp::cli
