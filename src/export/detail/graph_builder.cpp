// ONNX graph-building helpers (onnx::GraphProto and friends from libonnx-dev).
#include "export/detail/graph_builder.h"

#include <ATen/ATen.h>

#include <cctype>

#include "core/error.h"

namespace mp::exporting::detail {

onnx::AttributeProto attr_int(const std::string& name, int64_t value) {
  onnx::AttributeProto a;
  a.set_name(name);
  a.set_type(onnx::AttributeProto::INT);
  a.set_i(value);
  return a;
}

onnx::AttributeProto attr_ints(const std::string& name, const std::vector<int64_t>& values) {
  onnx::AttributeProto a;
  a.set_name(name);
  a.set_type(onnx::AttributeProto::INTS);
  for (int64_t v : values) a.add_ints(v);
  return a;
}

onnx::AttributeProto attr_float(const std::string& name, float value) {
  onnx::AttributeProto a;
  a.set_name(name);
  a.set_type(onnx::AttributeProto::FLOAT);
  a.set_f(value);
  return a;
}

onnx::AttributeProto attr_string(const std::string& name, const std::string& value) {
  onnx::AttributeProto a;
  a.set_name(name);
  a.set_type(onnx::AttributeProto::STRING);
  a.set_s(value);
  return a;
}

onnx::AttributeProto attr_graph(const std::string& name, const onnx::GraphProto& graph) {
  onnx::AttributeProto a;
  a.set_name(name);
  a.set_type(onnx::AttributeProto::GRAPH);
  *a.mutable_g() = graph;
  return a;
}

namespace {

void set_tensor(onnx::TensorProto* t, const std::string& name, const at::Tensor& value) {
  const auto c = value.contiguous();
  t->set_name(name);
  for (int64_t d : c.sizes()) t->add_dims(d);
  switch (c.scalar_type()) {
    case at::kFloat:
      t->set_data_type(onnx::TensorProto::FLOAT);
      break;
    case at::kHalf:
      t->set_data_type(onnx::TensorProto::FLOAT16);
      break;
    case at::kDouble:
      t->set_data_type(onnx::TensorProto::DOUBLE);
      break;
    case at::kLong:
      t->set_data_type(onnx::TensorProto::INT64);
      break;
    default:
      MP_CHECK(false, "onnx constant " + name + ": unsupported dtype");
  }
  // raw_data is little-endian, as the tensors are on every machine we build for.
  t->set_raw_data(std::string(static_cast<const char*>(c.data_ptr()), c.nbytes()));
}

void set_value_info(onnx::ValueInfoProto* v, const std::string& name, int32_t elem_type,
                    const Dims& dims) {
  v->set_name(name);
  auto* type = v->mutable_type()->mutable_tensor_type();
  type->set_elem_type(elem_type);
  auto* shape = type->mutable_shape();
  for (const auto& d : dims) {
    auto* dim = shape->add_dim();
    if (!d.empty() && (std::isdigit(static_cast<unsigned char>(d[0])) != 0)) {
      dim->set_dim_value(std::stoll(d));
    } else {
      dim->set_dim_param(d);
    }
  }
}

}  // namespace

GraphBuilder::GraphBuilder(onnx::GraphProto* graph, std::shared_ptr<int64_t> counter,
                           bool half_weights)
    : graph_(graph), counter_(std::move(counter)), half_weights_(half_weights) {}

std::string GraphBuilder::fresh(const std::string& hint) {
  return hint + "_" + std::to_string((*counter_)++);
}

std::vector<std::string> GraphBuilder::nodes(const std::string& op,
                                             const std::vector<std::string>& inputs, int outputs,
                                             const std::vector<onnx::AttributeProto>& attributes,
                                             const std::vector<std::string>& names) {
  auto* n = graph_->add_node();
  n->set_op_type(op);
  n->set_name(fresh(op + "_node"));
  for (const auto& i : inputs) n->add_input(i);
  std::vector<std::string> out;
  for (int k = 0; k < outputs; ++k) {
    out.push_back(k < static_cast<int>(names.size()) && !names[k].empty() ? names[k] : fresh(op));
    n->add_output(out.back());
  }
  for (const auto& a : attributes) *n->add_attribute() = a;
  return out;
}

std::string GraphBuilder::node(const std::string& op, const std::vector<std::string>& inputs,
                               const std::vector<onnx::AttributeProto>& attributes,
                               const std::string& name) {
  return nodes(op, inputs, 1, attributes, {name})[0];
}

std::string GraphBuilder::weight(const std::string& name, const at::Tensor& value) {
  MP_CHECK(value.scalar_type() == at::kFloat, "onnx weight " + name + ": expected float32");
  parameters_ += value.numel();
  // Weights keep their state-dict key as the initializer name (unique by construction).
  if (!half_weights_) {
    set_tensor(graph_->add_initializer(), name, value.cpu());
    return name;
  }
  set_tensor(graph_->add_initializer(), name + ".fp16", value.cpu().to(at::kHalf));
  return node("Cast", {name + ".fp16"}, {attr_int("to", onnx::TensorProto::FLOAT)}, name);
}

std::string GraphBuilder::constant(const std::string& hint, const at::Tensor& value) {
  const auto name = fresh(hint);
  set_tensor(graph_->add_initializer(), name, value.cpu());
  return name;
}

std::string GraphBuilder::ints(const std::vector<int64_t>& values) {
  return constant("ints", at::tensor(values, at::kLong));
}

std::string GraphBuilder::scalar_double(double value) {
  return constant("double", at::tensor({value}, at::kDouble));
}

void GraphBuilder::input(const std::string& name, int32_t elem_type, const Dims& dims) {
  set_value_info(graph_->add_input(), name, elem_type, dims);
}

void GraphBuilder::output(const std::string& name, int32_t elem_type, const Dims& dims) {
  set_value_info(graph_->add_output(), name, elem_type, dims);
}

}  // namespace mp::exporting::detail
