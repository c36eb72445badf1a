// ONNX Runtime through node (onnx_runtime.h): request and tensors in a private temp folder.
#include "export/onnx_runtime.h"

#include <ATen/ATen.h>
#include <stdlib.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/json.h"
#include "core/process.h"

namespace mp::exporting {

namespace {
namespace fs = std::filesystem;

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A private folder under the temp dir, removed with everything in it when this goes away.
class TempFolder {
 public:
  TempFolder() {
    std::string pattern = (fs::temp_directory_path() / "mobileposer-onnx-XXXXXX").string();
    MP_CHECK(mkdtemp(pattern.data()) != nullptr, "cannot create a temp folder for ONNX Runtime");
    path_ = pattern;
  }
  ~TempFolder() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

}  // namespace

OnnxRuntime::OnnxRuntime(std::string script) : script_(std::move(script)) {
  const char* node = std::getenv("MP_NODE");
  node_ = node != nullptr && *node != '\0' ? node : "node";
  if (script_.empty() || !fs::exists(script_)) {
    unavailable_ = "the ONNX Runtime script web/tools/run_onnx.mjs was not found";
    return;
  }
  const auto package = fs::path(script_).parent_path().parent_path() / "node_modules" /
                       "onnxruntime-node" / "package.json";
  if (!fs::exists(package)) {
    unavailable_ =
        "onnxruntime-node is not installed (cd web && ONNXRUNTIME_NODE_INSTALL=skip npm ci "
        "--ignore-scripts)";
    return;
  }
  if (!core::program_succeeds({node_, "--version"})) {
    unavailable_ = "node (Node.js) was not found (set MP_NODE or put node on the PATH)";
  }
}

OnnxRuntimeResult OnnxRuntime::run(const OnnxRuntimeRequest& request) const {
  MP_CHECK(available(), "ONNX Runtime unavailable: " + unavailable_);
  MP_CHECK(request.calls >= 1 && request.warmup >= 0 && request.threads >= 1,
           "ONNX Runtime request: calls >= 1, warmup >= 0, threads >= 1");
  TempFolder folder;
  core::Json json;
  json["model"] = fs::absolute(request.model).string();
  json["output_dir"] = folder.path().string();
  json["calls"] = request.calls;
  json["warmup"] = request.warmup;
  json["threads"] = request.threads;
  if (!request.loop_input.empty()) json["loop"] = {{"sequence_input", request.loop_input}};
  json["inputs"] = core::Json::object();
  int index = 0;
  for (const auto& [name, tensor] : request.inputs) {
    const auto values = tensor.to(at::kCPU, at::kFloat).contiguous();
    const auto file = folder.path() / ("input_" + std::to_string(index++) + ".bin");
    std::ofstream out(file, std::ios::binary);
    out.write(static_cast<const char*>(values.data_ptr()),
              static_cast<std::streamsize>(values.nbytes()));
    MP_CHECK(out.good(), "cannot write " + file.string());
    json["inputs"][name] = {{"file", file.string()}, {"shape", values.sizes().vec()}};
  }
  const auto request_file = folder.path() / "request.json";
  std::ofstream(request_file) << core::json_text(json);
  const auto errors = folder.path() / "stderr.txt";
  if (core::run_program({node_, script_, request_file.string()}, {"/dev/null", errors.string()}) !=
      0) {
    auto message = read_text(errors);
    while (!message.empty() && (message.back() == '\n' || message.back() == '\r'))
      message.pop_back();
    throw Error::internal("ONNX Runtime (" + script_ + ") failed on " + request.model + ": " +
                          message);
  }
  const auto result = core::read_json_file((folder.path() / "result.json").string());
  OnnxRuntimeResult out;
  for (const auto& [name, spec] : result["outputs"].items()) {
    const auto shape = spec["shape"].get<std::vector<int64_t>>();
    auto tensor = at::empty(shape, at::kFloat);
    const auto bytes = read_text(spec["file"].get<std::string>());
    MP_CHECK(bytes.size() == tensor.nbytes(), "ONNX Runtime output " + name + ": size mismatch");
    std::memcpy(tensor.data_ptr(), bytes.data(), bytes.size());
    out.outputs.emplace_back(name, tensor);
  }
  out.ms = result["ms"].get<std::vector<double>>();
  out.cpu_ms = result["cpu_ms"].get<std::vector<double>>();
  return out;
}

}  // namespace mp::exporting
