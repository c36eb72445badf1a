// `mobileposer demo`: the main job end to end on generated data (grows with each capability):
// motions -> IMU synthesis -> training of the four modules -> evaluation on held-out motions (with
// the HTML report) -> a physics-refined prediction written as BVH and npz, and the browser viewer.
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/common.h"
#include "cli/summaries.h"
#include "core/atomic_file.h"
#include "core/config.h"
#include "core/error.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/resources.h"
#include "data/synthesize_dataset.h"
#include "eval/evaluate.h"
#include "eval/report.h"
#include "infer/infer_job.h"
#include "infer/model.h"
#include "io/table.h"
#include "motion/motions.h"
#include "train/train_options.h"
#include "train/trainer.h"
#include "view/html_report.h"
#include "view/view_job.h"
#include "view/viewer.h"

namespace mp::cli {
namespace {

constexpr int kSteps = 6;

void step(int k, const std::string& what) {
  core::log_info("demo: " + std::to_string(k) + "/" + std::to_string(kSteps) + " " + what);
}

// Generated clips -> synthesized dataset; returns the dataset path.
std::string make_dataset(const std::string& out, const std::string& name, uint64_t seed,
                         double duration_scale, int jobs) {
  motion::MotionsOptions motions;
  motions.seed = seed;
  motions.duration_scale = duration_scale;
  motions.sub_dataset = name == "train" ? "Generated" : "GeneratedTest";
  core::Progress progress("motions", 0, "clips");
  const auto library = motion::write_motion_library(out + "/amass_" + name, motions, &progress);
  progress.finish();
  print_wrote(library.root, std::to_string(library.clips) + " clips, " +
                                io::format_fixed(library.duration_s / 60.0, 1) + " min");
  data::SynthOptions synth;
  synth.amass_dir = out + "/amass_" + name;
  synth.out = out + "/" + name + ".h5";
  synth.jobs = jobs;
  print_synth_summary(data::synthesize_dataset(synth), std::cout);
  return synth.out;
}

}  // namespace

int run_demo(int argc, char** argv) {
  auto options = make_options(
      "demo",
      "Run the main job on generated data: motions, IMU synthesis with the built-in body, "
      "training\n"
      "of the four modules (configs/quick.toml), evaluation on held-out motions and a\n"
      "physics-refined prediction as BVH. Minutes on a laptop CPU; the models are tiny demos.");
  add_config_options(options);
  options.add_options()("out", "output folder",
                        cxxopts::value<std::string>()->default_value("demo"))(
      "duration-scale", "scale of the generated motion library",
      cxxopts::value<double>()->default_value("1"));
  cxxopts::ParseResult result;
  if (!parse(options, argc, argv, "mobileposer demo --out demo/", result)) return 0;
  const std::string out = result["out"].as<std::string>();
  const double scale = result["duration-scale"].as<double>();

  // The training recipe is configs/quick.toml unless --config names another; --set overrides.
  std::string quick;
  if (!result.count("config")) {
    quick = core::find_resource("configs/quick.toml");
    if (quick.empty()) {
      throw Error::bad_input("demo: configs/quick.toml not found in " +
                             core::describe_resource_roots() +
                             " (set MP_DATA_DIR or pass --config)");
    }
  }
  const auto common = apply_common(result, quick);
  core::create_directories(out);

  step(1, "generating training motions and synthesizing IMU data");
  const auto train_h5 = make_dataset(out, "train", common.seed, scale, common.threads);
  step(2, "generating held-out motions (another seed) and synthesizing IMU data");
  const auto test_h5 = make_dataset(out, "test", common.seed + 1, scale * 0.5, common.threads);
  std::cout << "\n";
  print_dataset_summary(train_h5, std::cout);
  print_dataset_summary(test_h5, std::cout);

  step(3, "training Poser, Joints, FootContact and Velocity");
  auto train_options = train::TrainOptions::from_config(common.config);
  train_options.data = {train_h5};
  train_options.out = out + "/run";
  train_options.overwrite = true;
  train_options.seed = common.seed;
  train_options.validate();
  const auto trained = train::train(train_options);
  print_train_summary(trained, std::cout);

  step(4, "evaluating on the held-out motions");
  auto eval_options = eval::EvalOptions::from_config(common.config);
  if (!common.config.entries().count("eval.combos"))
    eval_options.combos = {"lw_rp_h", "lw_rp", "rp"};
  eval_options.config = &common.config;
  eval_options.validate();
  // The pictures need the viewer's pages and three.js; without them the demo still runs and says
  // what is missing.
  std::string web_dir;
  try {
    web_dir = viewer_web_dir();
    view::check_web_assets(web_dir);
  } catch (const Error& e) {
    core::log_warning(std::string("demo: no HTML report or viewer: ") + e.what());
    web_dir.clear();
  }
  std::optional<view::WorstItems> worst;
  if (!web_dir.empty()) {
    worst.emplace(3, "mpjpe_cm", eval_options.compat);
    eval_options.on_item = [&worst](const eval::ItemResult& item,
                                    const infer::Prediction& prediction) {
      worst->add(item, prediction);
    };
  }
  const auto model = infer::load_model(trained.model_path);
  eval::EvalReport report;
  {
    core::Progress progress("eval", eval::count_items(test_h5, eval_options), "items");
    report = eval::evaluate(model, test_h5, eval_options, &progress);
    progress.finish();
  }
  std::cout << "\n" << eval::report_markdown(report) << "\n";
  for (const auto& path : eval::write_report(report, out + "/eval")) print_wrote(path, "");
  std::vector<std::string> pictures;
  if (worst) {
    view::HtmlReportOptions html;
    html.viewer.web_dir = web_dir;
    const auto written = view::write_html_report(report, *worst, html, out + "/eval");
    print_wrote(written.report_html,
                std::to_string(written.viewer.items) + " worst items in " + written.viewer.out);
    pictures.push_back(written.report_html);
  }

  step(5, "physics-refined predictions of the held-out motions (BVH, npz) and their viewer");
  for (const char* format : {"bvh", "npz"}) {
    infer::InferOptions infer_options;
    infer_options.weights = trained.model_path;
    infer_options.input.data = test_h5;
    infer_options.input.combo = "lw_rp";
    // The BVH holds one sequence; the npz all of them, for the viewer.
    infer_options.input.sequence = std::string(format) == "bvh" ? 0 : -1;
    infer_options.format = format;
    infer_options.out = out + "/prediction." + format;
    infer_options.physics = true;
    infer_options.physics_options = physics::OptimizerOptions::from_config(common.config);
    const auto summary = infer::run_infer(infer_options);
    print_wrote(summary.out, std::to_string(summary.sequences) + " sequences, " +
                                 std::to_string(summary.frames) + " frames, combo lw_rp, " +
                                 summary.mode);
  }
  if (!web_dir.empty()) {
    view::ViewOptions view_options;
    view_options.data = test_h5;
    view_options.pred = out + "/prediction.npz";
    view_options.out = out + "/view";
    view_options.web_dir = web_dir;
    const auto viewed = view::run_view(view_options);
    print_wrote(viewed.viewer.out + "/index.html",
                std::to_string(viewed.viewer.items) + " sequences, " +
                    std::to_string(viewed.viewer.frames) + " frames, truth beside prediction");
    pictures.push_back(viewed.viewer.out + "/index.html");
  }

  step(6, "done");
  std::cout << "\nOpen in a browser:\n";
  for (const auto& page : pictures)
    std::cout << "  file://" << std::filesystem::absolute(page).lexically_normal().string() << "\n";
  std::cout << "Next: open " << out << "/prediction.bvh in Blender, read " << out
            << "/eval/metrics.md, or train for real with configs/base.toml (docs/usage.md).\n";
  return 0;
}

}  // namespace mp::cli
