// Exported models in a real ONNX Runtime (onnxruntime-node) against LibTorch and against what
// infer computes: one recurrent block (pins the LSTM gate conversion), the offline pipeline and
// the low-latency step, fp32 (<= 1e-4) and fp16 weights (<= 1e-2 rotations, <= 1 cm joints and
// translation). Skipped, saying why, when node or web/node_modules is missing.
#include <ATen/ATen.h>
#include <c10/core/GradMode.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "export/detail/network_graph.h"
#include "export/export_fixtures.h"
#include "export/export_job.h"
#include "export/onnx_model.h"
#include "export/onnx_runtime.h"
#include "infer/offline.h"
#include "infer/streaming.h"
#include "models/mobileposer_net.h"
#include "models/rnn.h"

namespace mp::exporting {
namespace {
namespace fs = std::filesystem;
using testing::masked_imu;
using testing::max_diff;
using testing::named;

void write(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

class OnnxRuntimeCheck : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = ::testing::TempDir() + "/onnx_runtime_check";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    model_ = testing::seeded_model();
  }
  static void TearDownTestSuite() { model_ = {}; }

  // Exports, runs in ONNX Runtime on imu [T,60] and returns the frame outputs.
  NamedTensors run(ExportMode mode, bool half, const at::Tensor& imu, double floor_y,
                   const infer::LoadedModel& model = model_) {
    OnnxModelOptions o;
    o.mode = mode;
    o.half = half;
    o.floor_y = floor_y;
    const std::string path = dir_ + "/" + (mode == ExportMode::kStep ? "step" : "offline") +
                             (half ? "_fp16" : "") + ".onnx";
    write(path, build_onnx_model(model.net, o).bytes);
    return run_exported(runtime_, path, model.net, mode, imu);
  }

  const OnnxRuntime runtime_{testing::run_onnx_script()};
  static std::string dir_;
  static infer::LoadedModel model_;
};
std::string OnnxRuntimeCheck::dir_;
infer::LoadedModel OnnxRuntimeCheck::model_;

TEST_F(OnnxRuntimeCheck, OneLstmBlockMatchesLibTorch) {
  MP_REQUIRE_ONNX_RUNTIME(runtime_);
  c10::NoGradGuard no_grad;
  for (bool bidirectional : {false, true}) {
    at::manual_seed(3);
    models::RnnOptions o;
    o.n_in = 5;
    o.n_out = 3;
    o.hidden = 8;
    o.bidirectional = bidirectional;
    models::Rnn rnn(o);
    rnn->eval();
    const auto x = at::randn({7, 1, 5});
    const std::string path = dir_ + "/block.onnx";
    write(path, detail::rnn_block_model(rnn, default_opset()));
    OnnxRuntimeRequest request;
    request.model = path;
    request.inputs = {{"x", x}};
    const auto y = named(runtime_.run(request).outputs, "y");
    const auto expected = rnn->forward(x.transpose(0, 1)).output.transpose(0, 1);
    EXPECT_LT(max_diff(y, expected), 1e-5) << (bidirectional ? "bidirectional" : "forward");
  }
}

TEST_F(OnnxRuntimeCheck, OfflineModelMatchesLibTorchAndInfer) {
  MP_REQUIRE_ONNX_RUNTIME(runtime_);
  const auto imu = masked_imu(40);
  // A floor at the root height makes the floor rule of §7 act on many frames (random weights put
  // the feet near the root).
  const double floor_y = 0.0;
  const auto found = run(ExportMode::kOffline, false, imu, floor_y);
  const auto expected = libtorch_reference(model_.net, imu, ExportMode::kOffline, floor_y);
  for (const auto& [name, value] : expected)
    EXPECT_LT(max_diff(named(found, name), value), 1e-4) << name;
  const auto without_floor = libtorch_reference(model_.net, imu, ExportMode::kOffline, -100.0);
  EXPECT_GT(max_diff(named(without_floor, "tran"), named(expected, "tran")), 1e-3)
      << "the floor rule did not act; the test would not see it";
  // What infer writes (our kernels; contact_prob = sigmoid of its logits).
  const auto p = infer::predict_offline(model_.net, imu, floor_y, {});
  EXPECT_LT(max_diff(named(found, "pose_local"), p.pose_local), 1e-4);
  EXPECT_LT(max_diff(named(found, "joints"), p.joints), 1e-4);
  EXPECT_LT(max_diff(named(found, "contact_prob"), at::sigmoid(p.contact_logits)), 1e-4);
  EXPECT_LT(max_diff(named(found, "tran"), p.tran), 1e-4);
}

TEST_F(OnnxRuntimeCheck, OfflineModelRunsOneFrame) {
  MP_REQUIRE_ONNX_RUNTIME(runtime_);
  const auto imu = masked_imu(1, 5);
  const auto found = run(ExportMode::kOffline, false, imu, -0.9);
  const auto expected = libtorch_reference(model_.net, imu, ExportMode::kOffline, -0.9);
  for (const auto& [name, value] : expected)
    EXPECT_LT(max_diff(named(found, name), value), 1e-4) << name;
}

TEST_F(OnnxRuntimeCheck, StepModelMatchesLibTorchAndInfersLowLatencyStream) {
  MP_REQUIRE_ONNX_RUNTIME(runtime_);
  const auto imu = masked_imu(12, 13);
  const double floor_y = 0.0;
  const auto found = run(ExportMode::kStep, false, imu, floor_y);
  const auto expected = libtorch_reference(model_.net, imu, ExportMode::kStep, floor_y);
  for (const auto& [name, value] : expected)
    EXPECT_LT(max_diff(named(found, name), value), 1e-4) << name;
  infer::StreamingOptions options;
  options.low_latency = true;
  const infer::StreamingPipeline pipeline(model_, floor_y, options);
  infer::StreamState state(pipeline);
  const auto p = infer::stack_outputs(infer::run_stream(pipeline, state, imu));
  EXPECT_LT(max_diff(named(found, "pose_local"), p.pose_local), 1e-4);
  EXPECT_LT(max_diff(named(found, "joints"), p.joints), 1e-4);
  EXPECT_LT(max_diff(named(found, "contact_prob"), at::sigmoid(p.contact_logits)), 1e-4);
  EXPECT_LT(max_diff(named(found, "tran"), p.tran), 1e-4);
  // The carried state matters: the step differs from the offline (bidirectional) result.
  const auto offline = libtorch_reference(model_.net, imu, ExportMode::kOffline, floor_y);
  EXPECT_GT(max_diff(named(found, "joints"), named(offline, "joints")), 1e-3);
}

TEST_F(OnnxRuntimeCheck, HalfWeightsStayWithinTheirTolerance) {
  MP_REQUIRE_ONNX_RUNTIME(runtime_);
  const auto imu = masked_imu(30, 17);
  // A trained Poser outputs r6d columns of about unit length; a randomly initialised one about
  // 0.05, where Gram–Schmidt magnifies any rounding twentyfold. The identity r6d added to its
  // output bias gives the random net a trained net's conditioning (the other outputs unchanged).
  const auto model = testing::seeded_model();
  {
    c10::NoGradGuard no_grad;
    model.net->pose->pose->linear2->bias.add_(
        at::tensor({1.f, 0.f, 0.f, 0.f, 1.f, 0.f}).repeat({16}));
  }
  for (auto mode : {ExportMode::kOffline, ExportMode::kStep}) {
    const auto found = run(mode, true, imu, 0.0, model);
    const auto expected = libtorch_reference(model.net, imu, mode, 0.0);
    EXPECT_LT(max_diff(named(found, "pose_local"), named(expected, "pose_local")), 1e-2);
    EXPECT_LT(max_diff(named(found, "contact_prob"), named(expected, "contact_prob")), 1e-2);
    EXPECT_LT(max_diff(named(found, "joints"), named(expected, "joints")), 0.01);  // 1 cm
    EXPECT_LT(max_diff(named(found, "tran"), named(expected, "tran")), 0.01);
    // ... and the weights really are rounded: not the float32 numbers.
    EXPECT_GT(max_diff(named(found, "joints"), named(expected, "joints")), 1e-6);
  }
}

}  // namespace
}  // namespace mp::exporting
