// End to end through the real CLI: random weights + a tiny generated dataset -> `eval` writes the
// tables, metrics.json and plots; bad input gives one error line, exit 2 and no output.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "e2e/cli_runner.h"
#include "eval/eval_fixture.h"
#include "eval/json_check.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "support/files.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;

class EvalE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing_support::fresh_test_dir("eval_e2e");
    at::manual_seed(3);
    models::MobilePoserNet net;
    models::save_weights(*net, dir_ + "/model.pth");
    eval_testing::write_tiny_dataset(dir_ + "/test.h5", {{40, 1}, {36, 2}});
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
  const std::string json = read_text(dir_ + "/report/metrics.json");
  std::string error;
  EXPECT_TRUE(testing_json::json_valid(json, &error)) << error;
  EXPECT_NE(json.find("\"lw_rp\": {"), std::string::npos);
  EXPECT_NE(json.find("\"rp\": {"), std::string::npos);
  EXPECT_EQ(json.find("\"lw_rp_h\""), std::string::npos);  // --combos restricts the set
  EXPECT_NE(json.find("\"mean\": {"), std::string::npos);
  EXPECT_NE(json.find("\"frames\": 76"), std::string::npos);
  EXPECT_NE(json.find("\"sequences\": 2"), std::string::npos);
  EXPECT_NE(json.find("\"mpjre_deg\": "), std::string::npos);
  EXPECT_NE(json.find("\"cumulative_translation_error_cm\": ["), std::string::npos);
}

TEST_F(EvalE2E, EvaluatesThePhysicsRefinedStreamingOutput) {
  const auto r =
      run_cli("eval --weights " + dir_ + "/model.pth --data " + dir_ + "/test.h5 --out " + dir_ +
                  "/report --combos lw_rp --online --physics --no-mesh --no-progress",
              dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mode: online + physics"), std::string::npos) << r.out;
  const std::string json = read_text(dir_ + "/report/metrics.json");
  EXPECT_NE(json.find("\"online\": true"), std::string::npos) << json;
  EXPECT_NE(json.find("\"physics\": true"), std::string::npos) << json;
}

TEST_F(EvalE2E, BadInputExitsWithTwoAndWritesNothing) {
  // A folder instead of a dataset file.
  auto r = run_cli("eval --weights " + dir_ + "/model.pth --data " + dir_ + " --out " + dir_ +
                       "/out --no-progress",
                   dir_);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("error: " + dir_ + ": is a folder"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ + "/out"));
  // A file that is not a dataset.
  std::ofstream(dir_ + "/bad.h5") << "not hdf5";
  r = run_cli("eval --weights " + dir_ + "/model.pth --data " + dir_ + "/bad.h5 --out " + dir_ +
                  "/out --no-progress",
              dir_);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(dir_ + "/bad.h5"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_FALSE(fs::exists(dir_ + "/out"));
}

}  // namespace
}  // namespace mp::e2e
