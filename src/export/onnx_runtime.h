// Running an exported model in a real ONNX Runtime: the pinned onnxruntime-node package
// (web/package.json) through web/tools/run_onnx.mjs, one node process per request. Used by the
// export check, `bench export` and the tests. Building the model: onnx_model.h.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>
#include <utility>
#include <vector>

namespace mp::exporting {

using NamedTensors = std::vector<std::pair<std::string, at::Tensor>>;

struct OnnxRuntimeRequest {
  std::string model;    // .onnx file
  NamedTensors inputs;  // float32, by graph input name
  // Step models: the name of the input given as a whole sequence [T,...]; the script then feeds
  // its frames one per call ([1,...]), carries each "<name>_next" output into input <name> and
  // concatenates the other outputs along axis 0. Empty: one call with `inputs` as given.
  std::string loop_input;
  int calls = 1;    // timed calls (a loop counts each step as a call); >= 1
  int warmup = 0;   // untimed calls before them
  int threads = 1;  // ONNX Runtime intra-op threads
};

struct OnnxRuntimeResult {
  NamedTensors outputs;        // float32, by graph output name (of the last call)
  std::vector<double> ms;      // wall time of each timed call (session.run only), ms
  std::vector<double> cpu_ms;  // CPU time of the node process in each timed call, ms
};

class OnnxRuntime {
 public:
  // `script`: path of web/tools/run_onnx.mjs; its ../node_modules must hold onnxruntime-node.
  // The node binary is $MP_NODE, else `node` on the PATH.
  explicit OnnxRuntime(std::string script);
  // Empty when usable; else why not (no script, no node, packages not installed).
  const std::string& unavailable_reason() const { return unavailable_; }
  bool available() const { return unavailable_.empty(); }
  // kInternal with the script's error message when the run fails.
  OnnxRuntimeResult run(const OnnxRuntimeRequest& request) const;

 private:
  std::string script_, node_, unavailable_;
};

}  // namespace mp::exporting
