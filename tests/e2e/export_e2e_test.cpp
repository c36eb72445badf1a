// End to end through the real CLI: `export` writes an ONNX model and prints what it wrote
// (interface, opset, parameters, size, check); bad input gives one error line, exit 2 and no file.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "support/cli.h"
#include "support/errors.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::CommandResult;
using mp::testing::run_cli;

class ExportE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = ::testing::TempDir() + "/export_e2e";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    at::manual_seed(1);
    models::MobilePoserNet net;
    models::save_weights(*net, dir_ + "/model.pth");
    std::ofstream(dir_ + "/notes.pth") << "not a state dict\n";
  }
  static void expect_error(const CommandResult& r, const std::string& fragment) {
    mp::testing::expect_bad_input(r, fragment, {dir_ + "/out.onnx"});
  }
  static std::string dir_;
};
std::string ExportE2E::dir_;

TEST_F(ExportE2E, WritesAStepModelAndPrintsItsInterface) {
  const auto r = run_cli("export --weights " + dir_ + "/model.pth --out " + dir_ +
                             "/step.onnx --mode step --half --check-frames 8",
                         dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mode: step, float16 weights, opset 17, 6674994 parameters"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("inputs: imu [1,60] joints_h [2,1,256]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tran_has_last_feet_next [1,1]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("check: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + dir_ + "/step.onnx (ONNX, "), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir_ + "/step.onnx"));
}

TEST_F(ExportE2E, WritesAnOfflineModelWithoutTheCheck) {
  const auto r = run_cli("export --weights " + dir_ + "/model.pth --out " + dir_ +
                             "/offline.onnx --opset 15 --no-check",
                         dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("opset 15"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("inputs: imu [1,T,60]"), std::string::npos) << r.out;
  EXPECT_NE(
      r.out.find("outputs: pose_local [T,24,3,3] joints [T,24,3] contact_prob [T,2] tran [T,3]"),
      std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("check: not checked"), std::string::npos) << r.out;
  EXPECT_GT(fs::file_size(dir_ + "/offline.onnx"), 20'000'000u);  // 6.7 M float32 weights
}

TEST_F(ExportE2E, RejectsAFileThatIsNotAModel) {
  expect_error(run_cli("export --weights " + dir_ + "/notes.pth --out " + dir_ + "/out.onnx", dir_),
               dir_ + "/notes.pth");
}

TEST_F(ExportE2E, RejectsAnUnknownMode) {
  expect_error(
      run_cli("export --weights " + dir_ + "/model.pth --out " + dir_ + "/out.onnx --mode window",
              dir_),
      "--mode = window: expected offline or step");
}

TEST_F(ExportE2E, RejectsAnUnwritableOutput) {
  const auto r =
      run_cli("export --weights " + dir_ + "/model.pth --out " + dir_ + "/missing/out.onnx", dir_);
  expect_error(r, dir_ + "/missing");
  EXPECT_FALSE(fs::exists(dir_ + "/missing"));
}

TEST_F(ExportE2E, HelpListsEveryOptionWithItsDefault) {
  const auto r = run_cli("export --help", dir_);
  ASSERT_EQ(r.exit_code, 0);
  for (const char* option : {"--weights", "--out", "--mode", "--half", "--opset", "--body-model",
                             "--check-frames", "--no-check"}) {
    EXPECT_NE(r.out.find(option), std::string::npos) << option;
  }
  EXPECT_NE(r.out.find("(default: 17"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace mp::e2e
