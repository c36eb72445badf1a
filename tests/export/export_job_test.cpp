// The export job (export_job.h): writes a checked model atomically, reports what it wrote, gives
// the numbers `infer` writes for the same dataset, and rejects bad input without leaving a file.
#include "export/export_job.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "export/export_fixtures.h"
#include "infer/infer_job.h"
#include "infer/inputs.h"
#include "io/dataset_file.h"
#include "io/npz.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "support/datasets.h"

namespace mp::exporting {
namespace {
namespace fs = std::filesystem;
using testing::max_diff;
using testing::named;

class ExportJob : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = ::testing::TempDir() + "/export_job";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const auto model = testing::seeded_model(5);
    models::save_weights(*model.net, dir_ + "/model.pth");
    std::ofstream(dir_ + "/not_a_model.pth") << "hello\n";
  }

  ExportOptions options(const std::string& out) const {
    ExportOptions o;
    o.weights = dir_ + "/model.pth";
    o.out = dir_ + "/" + out;
    o.onnx_runtime_script = testing::run_onnx_script();
    o.check_frames = 20;
    return o;
  }

  static void expect_bad_input(const ExportOptions& o, const std::string& fragment) {
    try {
      export_model(o);
      ADD_FAILURE() << "accepted: " << fragment;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kBadInput) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(o.out));
    EXPECT_FALSE(fs::exists(o.out + ".tmp"));
  }

  static std::string dir_;
};
std::string ExportJob::dir_;

TEST_F(ExportJob, WritesTheModelAndReportsTheCheck) {
  for (const char* mode : {"offline", "step"}) {
    auto o = options(std::string(mode) + ".onnx");
    o.mode = mode;
    const auto summary = export_model(o);
    EXPECT_TRUE(fs::exists(o.out));
    EXPECT_FALSE(fs::exists(o.out + ".tmp"));
    EXPECT_EQ(summary.file_bytes, fs::file_size(o.out));
    EXPECT_EQ(summary.opset, default_opset());
    EXPECT_EQ(summary.parameters, models::count_parameters(*infer::random_model().net));
    EXPECT_EQ(summary.outputs[0].name, "pose_local");
    const OnnxRuntime runtime(o.onnx_runtime_script);
    if (!runtime.available()) {
      EXPECT_NE(summary.check_note.find("not checked"), std::string::npos);
      continue;
    }
    ASSERT_EQ(summary.differences.size(), 4u) << summary.check_note;
    for (const auto& d : summary.differences) EXPECT_LE(d.max_abs, 1e-4) << mode << " " << d.name;
  }
}

TEST_F(ExportJob, GivesTheNumbersInferWritesForADataset) {
  const OnnxRuntime runtime(testing::run_onnx_script());
  MP_REQUIRE_ONNX_RUNTIME(runtime);
  mp::testing::write_dataset(dir_ + "/test.h5", mp::testing::random_imu_record("a.npz", 25, 2));
  infer::InferOptions infer_options;
  infer_options.weights = dir_ + "/model.pth";
  infer_options.input.data = dir_ + "/test.h5";
  infer_options.input.combo = "lw_rp";
  infer_options.out = dir_ + "/pred.npz";
  infer::run_infer(infer_options);
  const io::NpzReader npz(dir_ + "/pred.npz");

  auto o = options("offline_for_infer.onnx");
  o.onnx_runtime_script.clear();  // no check needed here
  export_model(o);
  const auto model = infer::load_model(o.weights);
  const auto imu = infer::load_inputs(infer_options.input).sequences.at(0).imu;
  const auto found = run_exported(runtime, o.out, model.net, ExportMode::kOffline, imu);
  for (const char* name : {"pose_local", "joints", "contact_prob", "tran"}) {
    EXPECT_LT(max_diff(named(found, name), npz.float_tensor(name)), 1e-4) << name;
  }
}

TEST_F(ExportJob, SaysWhenTheCheckIsSkipped) {
  auto o = options("unchecked.onnx");
  o.onnx_runtime_script = dir_ + "/missing/run_onnx.mjs";
  const auto summary = export_model(o);
  EXPECT_TRUE(summary.differences.empty());
  EXPECT_NE(summary.check_note.find("not checked"), std::string::npos) << summary.check_note;
  EXPECT_TRUE(fs::exists(o.out));
}

TEST_F(ExportJob, RejectsAFileThatIsNotAModel) {
  auto o = options("bad_weights.onnx");
  o.weights = dir_ + "/not_a_model.pth";
  expect_bad_input(o, "not_a_model.pth");
}

TEST_F(ExportJob, RejectsAnUnknownMode) {
  auto o = options("bad_mode.onnx");
  o.mode = "window";
  expect_bad_input(o, "--mode = window: expected offline or step");
}

TEST_F(ExportJob, RejectsAnUnwritableOutput) {
  auto o = options("x.onnx");
  o.out = dir_ + "/no_such_folder/model.onnx";
  expect_bad_input(o, "no_such_folder");
}

TEST_F(ExportJob, RejectsAnOpsetOutOfRange) {
  auto o = options("bad_opset.onnx");
  o.opset = 99;
  expect_bad_input(o, "opset = 99");
}

}  // namespace
}  // namespace mp::exporting
