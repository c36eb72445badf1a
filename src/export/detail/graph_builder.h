// A thin helper over ONNX's own protobuf classes (libonnx-dev): nodes with unique output names,
// initializers from tensors (float32, or float16 with a Cast back to float32 for --half), typed
// graph inputs and outputs. The MobilePoser graph itself is onnx_model.cpp's.
#pragma once

#include <ATen/core/Tensor.h>
#include <onnx/onnx_pb.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace mp::exporting::detail {

onnx::AttributeProto attr_int(const std::string& name, int64_t value);
onnx::AttributeProto attr_ints(const std::string& name, const std::vector<int64_t>& values);
onnx::AttributeProto attr_float(const std::string& name, float value);
onnx::AttributeProto attr_string(const std::string& name, const std::string& value);
onnx::AttributeProto attr_graph(const std::string& name, const onnx::GraphProto& graph);

// Dimensions of a graph input / output: a number, or a symbolic name such as "T".
using Dims = std::vector<std::string>;

class GraphBuilder {
 public:
  // `counter` is shared by a graph and its subgraphs so that every name is unique in the model.
  GraphBuilder(onnx::GraphProto* graph, std::shared_ptr<int64_t> counter, bool half_weights);

  // Adds a node; returns its outputs (named "<hint>_<n>", or `names` when given).
  std::vector<std::string> nodes(const std::string& op, const std::vector<std::string>& inputs,
                                 int outputs,
                                 const std::vector<onnx::AttributeProto>& attributes = {},
                                 const std::vector<std::string>& names = {});
  std::string node(const std::string& op, const std::vector<std::string>& inputs,
                   const std::vector<onnx::AttributeProto>& attributes = {},
                   const std::string& name = "");

  // Network weight (float32 tensor): stored float32, or float16 + Cast to float32 when
  // half_weights. Counts toward parameters().
  std::string weight(const std::string& name, const at::Tensor& value);
  // Constants kept at full precision: float32 / float64 / int64 tensors as given, named
  // "<hint>_<n>" (returned).
  std::string constant(const std::string& hint, const at::Tensor& value);
  std::string ints(const std::vector<int64_t>& values);  // 1-D int64 constant
  std::string scalar_double(double value);               // [1] float64 constant

  void input(const std::string& name, int32_t elem_type, const Dims& dims);
  void output(const std::string& name, int32_t elem_type, const Dims& dims);

  int64_t parameters() const { return parameters_; }
  onnx::GraphProto* graph() { return graph_; }
  std::shared_ptr<int64_t> counter() const { return counter_; }

 private:
  std::string fresh(const std::string& hint);
  onnx::GraphProto* graph_;
  std::shared_ptr<int64_t> counter_;
  bool half_weights_;
  int64_t parameters_ = 0;
};

}  // namespace mp::exporting::detail
