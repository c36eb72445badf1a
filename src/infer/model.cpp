// Model loading for inference (method.md §5.4, §6.7; formats.md §6.5).
#include "infer/model.h"

#include <ATen/ATen.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "core/error.h"
#include "io/state_dict.h"
#include "models/weights.h"

namespace mp::infer {

namespace {

// The sidecar is JSON written by train; only two scalar keys are needed here, so a full JSON
// parser is not pulled in: a key that is present but not a number / string is an error.
void read_sidecar(const std::string& path, LoadedModel& model) {
  std::ifstream in(path);
  if (!in) return;
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  if (s.find("\"fps\"") != std::string::npos) {
    std::smatch m;
    MP_CHECK_INPUT(std::regex_search(s, m, std::regex(R"re("fps"\s*:\s*([-+0-9.eE]+))re")),
                   path + ": fps: expected a number");
    model.fps = std::stod(m[1].str());
    MP_CHECK_INPUT(model.fps > 0, path + ": fps: expected > 0, found " + m[1].str());
  }
  if (s.find("\"sensor_set\"") != std::string::npos) {
    std::smatch m;
    MP_CHECK_INPUT(std::regex_search(s, m, std::regex(R"re("sensor_set"\s*:\s*"([^"]*)")re")),
                   path + ": sensor_set: expected a string");
    model.sensor_set = m[1].str();
  }
}

}  // namespace

LoadedModel load_model(const std::string& weights_path, c10::Device device) {
  LoadedModel model;
  model.path = weights_path;
  model.net = models::MobilePoserNet();
  models::load_state_dict(*model.net, io::load_state_dict(weights_path), weights_path);
  model.net->to(device);
  model.net->eval();
  // "<file>.json" is the documented sidecar name; "<stem>.json" is accepted too.
  std::ifstream probe(weights_path + ".json");
  if (probe) {
    read_sidecar(weights_path + ".json", model);
  } else {
    const auto dot = weights_path.find_last_of('.');
    const auto slash = weights_path.find_last_of('/');
    if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
      read_sidecar(weights_path.substr(0, dot) + ".json", model);
    }
  }
  return model;
}

LoadedModel random_model() {
  LoadedModel model;
  model.path = "random";
  model.net = models::MobilePoserNet();
  model.net->eval();
  return model;
}

}  // namespace mp::infer
