// End to end through the real CLI: random weights + a tiny generated dataset -> `eval` writes the
// tables, metrics.json and plots; bad input gives one error line, exit 2 and no output.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/json.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "support/cli.h"
#include "support/datasets.h"
#include "support/errors.h"
#include "support/files.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::expect_bad_input;
using mp::testing::run_cli;

class EvalE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = mp::testing::fresh_test_dir("eval_e2e");
    at::manual_seed(3);
    models::MobilePoserNet net;
    models::save_weights(*net, dir_ + "/model.pth");
    mp::testing::write_tiny_dataset(dir_ + "/test.h5", {{40, 1}, {36, 2}});
  }
  std::string dir_;
};

TEST_F(EvalE2E, WritesTablesJsonAndPlots) {
  const auto r = run_cli("eval --weights " + dir_ + "/model.pth --data " + dir_ +
                             "/test.h5 --out " + dir_ + "/report --combos lw_rp,rp --no-progress",
                         dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name :
       {"metrics.md", "metrics.csv", "metrics.json", "items.csv", "combo_errors.svg",
        "translation_vs_distance.svg", "translation_vs_time.svg"}) {
    EXPECT_NE(r.out.find("wrote " + dir_ + "/report/" + name), std::string::npos) << r.out;
    EXPECT_TRUE(fs::exists(dir_ + "/report/" + name)) << name;
  }
  EXPECT_NE(r.out.find("| lw_rp"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| mean"), std::string::npos) << r.out;
  const auto json = core::read_json_file(dir_ + "/report/metrics.json");
  std::vector<std::string> combos;
  for (const auto& [name, group] : json["combos"].items()) combos.push_back(name);
  EXPECT_EQ(combos, (std::vector<std::string>{"lw_rp", "rp"}));  // --combos restricts the set
  EXPECT_EQ(json["frames"], 76);
  EXPECT_EQ(json["sequences"], 2);
  EXPECT_EQ(json["items"], 4);  // 2 sequences × 2 combos
  EXPECT_EQ(json["online"], false);
  EXPECT_EQ(json["weights"], dir_ + "/model.pth");
  // The mean is over items; each combo has both sequences, so it is the mean of the combos.
  const auto& mean = json["mean"];
  const double lw_rp = json["combos"]["lw_rp"]["mpjre_deg"].get<double>();
  const double rp = json["combos"]["rp"]["mpjre_deg"].get<double>();
  EXPECT_GT(lw_rp, 0);
  EXPECT_NEAR(mean["mpjre_deg"].get<double>(), (lw_rp + rp) / 2, 1e-9 * (lw_rp + rp));
  EXPECT_EQ(mean["items"], 4);
  EXPECT_EQ(mean["counts"]["mpjre_deg"], 4);
  EXPECT_EQ(mean["cumulative_translation_error_cm"].size(), 7u);
}

TEST_F(EvalE2E, EvaluatesThePhysicsRefinedStreamingOutput) {
  const auto r =
      run_cli("eval --weights " + dir_ + "/model.pth --data " + dir_ + "/test.h5 --out " + dir_ +
                  "/report --combos lw_rp --online --physics --no-mesh --no-progress",
              dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mode: online + physics"), std::string::npos) << r.out;
  const auto json = core::read_json_file(dir_ + "/report/metrics.json");
  EXPECT_EQ(json["online"], true);
  EXPECT_EQ(json["physics"], true);
}

TEST_F(EvalE2E, BadInputExitsWithTwoAndWritesNothing) {
  // A folder instead of a dataset file.
  auto r = run_cli("eval --weights " + dir_ + "/model.pth --data " + dir_ + " --out " + dir_ +
                       "/out --no-progress",
                   dir_);
  expect_bad_input(r, "error: " + dir_ + ": is a folder", {dir_ + "/out"});
  // A file that is not a dataset.
  std::ofstream(dir_ + "/bad.h5") << "not hdf5";
  r = run_cli("eval --weights " + dir_ + "/model.pth --data " + dir_ + "/bad.h5 --out " + dir_ +
                  "/out --no-progress",
              dir_);
  expect_bad_input(r, dir_ + "/bad.h5", {dir_ + "/out"});
  EXPECT_EQ(r.out, "");
  // A physics option out of range: one line naming the key and its range.
  r = run_cli("eval --weights " + dir_ + "/model.pth --data " + dir_ + "/test.h5 --out " + dir_ +
                  "/out --combos lw_rp --physics --no-mesh --no-progress"
                  " --set physics.online_lag_frames=40",
              dir_);
  expect_bad_input(r,
                   "error: --set physics.online_lag_frames=40: physics.online_lag_frames = "
                   "40: must be in [0, 30] frames\n",
                   {dir_ + "/out"});
}

}  // namespace
}  // namespace mp::e2e
