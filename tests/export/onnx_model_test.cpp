// The ONNX graph without a runtime: gate-order conversion, names and shapes of inputs and
// outputs, parameter count, float16 storage, opset range (onnx_model.h).
#include "export/onnx_model.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <onnx/onnx_pb.h>

#include <algorithm>

#include "core/error.h"
#include "export/detail/network_graph.h"
#include "export/export_fixtures.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"

namespace mp::exporting {
namespace {

using testing::seeded_model;

std::vector<std::string> names(const std::vector<TensorInfo>& infos) {
  std::vector<std::string> out;
  for (const auto& i : infos) out.push_back(i.name);
  return out;
}

TEST(GateOrder, MapsLibTorchIfgoToOnnxIofc) {
  // Rows of block k hold the value k: LibTorch i=0, f=1, g=2, o=3 -> ONNX i, o, f, c(=g).
  const int64_t H = 3;
  const auto w =
      at::arange(4, at::kFloat).repeat_interleave(H).unsqueeze(1).expand({4 * H, 2}).contiguous();
  const auto converted = detail::to_onnx_gate_order(w);
  const std::vector<float> expected = {0, 3, 1, 2};
  for (int64_t block = 0; block < 4; ++block) {
    EXPECT_TRUE((converted.narrow(0, block * H, H) == expected[block]).all().item<bool>()) << block;
  }
  const auto bias = detail::to_onnx_gate_order(at::arange(4, at::kFloat).repeat_interleave(H));
  EXPECT_EQ(bias[H].item<float>(), 3);
}

TEST(OnnxModel, OfflineModelHasTheDocumentedInterface) {
  const auto model = seeded_model();
  OnnxModelOptions o;
  o.floor_y = -0.9;
  const auto built = build_onnx_model(model.net, o);
  EXPECT_EQ(built.opset, default_opset());
  EXPECT_EQ(built.parameters, models::count_parameters(*model.net));
  ASSERT_EQ(built.inputs.size(), 1u);
  EXPECT_EQ(built.inputs[0].name, "imu");
  EXPECT_EQ(built.inputs[0].dims, (std::vector<std::string>{"1", "T", "60"}));
  EXPECT_EQ(names(built.outputs),
            (std::vector<std::string>{"pose_local", "joints", "contact_prob", "tran"}));
  EXPECT_EQ(built.outputs[0].dims, (std::vector<std::string>{"T", "24", "3", "3"}));
  EXPECT_EQ(built.outputs[3].dims, (std::vector<std::string>{"T", "3"}));
  onnx::ModelProto parsed;
  ASSERT_TRUE(parsed.ParseFromString(built.bytes));
  int lstms = 0, scans = 0;
  for (const auto& node : parsed.graph().node()) {
    lstms += node.op_type() == "LSTM";
    scans += node.op_type() == "Scan";
  }
  EXPECT_EQ(lstms, 8);  // 4 networks × 2 layers, ONNX's own LSTM operator
  EXPECT_EQ(scans, 1);  // the floor rule of the translation fusion
}

TEST(OnnxModel, StepModelCarriesTheDocumentedState) {
  const auto model = seeded_model();
  OnnxModelOptions o;
  o.mode = ExportMode::kStep;
  const auto built = build_onnx_model(model.net, o);
  const std::vector<std::string> state = {
      "joints_h",   "joints_c",   "pose_h",    "pose_c",         "contact_h",         "contact_c",
      "velocity_h", "velocity_c", "tran_root", "tran_last_feet", "tran_has_last_feet"};
  auto inputs = state;
  inputs.insert(inputs.begin(), "imu");
  EXPECT_EQ(names(built.inputs), inputs);
  EXPECT_EQ(built.inputs[0].dims, (std::vector<std::string>{"1", "60"}));
  EXPECT_EQ(built.inputs[5].dims, (std::vector<std::string>{"2", "1", "64"}));  // contact_h
  std::vector<std::string> outputs = {"pose_local", "joints", "contact_prob", "tran"};
  for (const auto& s : state) outputs.push_back(s + "_next");
  EXPECT_EQ(names(built.outputs), outputs);
  const auto initial = initial_step_state(model.net);
  ASSERT_EQ(initial.size(), state.size());
  for (size_t i = 0; i < state.size(); ++i) {
    EXPECT_EQ(initial[i].first, state[i]);
    EXPECT_EQ(initial[i].second.abs().sum().item<double>(), 0.0);
    std::vector<std::string> dims;
    for (int64_t d : initial[i].second.sizes()) dims.push_back(std::to_string(d));
    EXPECT_EQ(dims, built.inputs[i + 1].dims) << state[i];
  }
}

TEST(OnnxModel, HalfStoresWeightsAsFloat16) {
  const auto model = seeded_model();
  OnnxModelOptions o;
  const auto full = build_onnx_model(model.net, o);
  o.half = true;
  const auto half = build_onnx_model(model.net, o);
  EXPECT_EQ(half.parameters, full.parameters);
  EXPECT_LT(static_cast<double>(half.bytes.size()), 0.55 * static_cast<double>(full.bytes.size()));
  onnx::ModelProto parsed;
  ASSERT_TRUE(parsed.ParseFromString(half.bytes));
  int64_t fp16 = 0;
  for (const auto& t : parsed.graph().initializer()) {
    if (t.data_type() == onnx::TensorProto::FLOAT16) {
      int64_t n = 1;
      for (int64_t d : t.dims()) n *= d;
      fp16 += n;
    }
  }
  EXPECT_EQ(fp16, full.parameters);
  // Inputs and outputs stay float32.
  EXPECT_EQ(parsed.graph().input(0).type().tensor_type().elem_type(), onnx::TensorProto::FLOAT);
  EXPECT_EQ(parsed.graph().output(0).type().tensor_type().elem_type(), onnx::TensorProto::FLOAT);
}

TEST(OnnxModel, DefaultOpsetIsTheHighestBothSidesSupport) {
  EXPECT_EQ(onnx_library_max_opset(), 17);  // ONNX 1.12 (Debian's libonnx-dev)
  EXPECT_EQ(default_opset(), std::min(onnx_library_max_opset(), kOnnxRuntimeMaxOpset));
}

TEST(OnnxModel, WritesTheRequestedOpsetAndRejectsOthers) {
  const auto model = seeded_model();
  OnnxModelOptions o;
  o.opset = kMinOpset;
  const auto built = build_onnx_model(model.net, o);
  onnx::ModelProto parsed;
  ASSERT_TRUE(parsed.ParseFromString(built.bytes));
  EXPECT_EQ(parsed.opset_import(0).version(), kMinOpset);
  for (int bad : {kMinOpset - 1, onnx_library_max_opset() + 1}) {
    o.opset = bad;
    try {
      build_onnx_model(model.net, o);
      ADD_FAILURE() << "opset " << bad << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
      EXPECT_NE(std::string(e.what()).find("opset = " + std::to_string(bad)), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace mp::exporting
