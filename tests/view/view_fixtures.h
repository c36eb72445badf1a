// Shared by the view tests: a fake web/ folder (page sources and a two-file three.js "build" of
// the real layout) and a small item of random poses.
#pragma once

#include <ATen/ATen.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/rotations.h"
#include "view/viewer.h"

namespace mp::view::testing {

inline void write_text(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// The layout of three's build: the core ends in one export list; the module imports from the
// core, re-exports some of it and ends in its own export list.
inline const char* kFakeCore =
    "/** @license fake */\nclass Vector3 { constructor(x) { this.x = x; } }\n"
    "function add(a, b) { return a + b; }\nconst REVISION = '187';\n"
    "export { REVISION, Vector3, add as addNumbers };\n";
inline const char* kFakeModule =
    "import { Vector3, addNumbers as plus } from './three.core.js';\n"
    "export { REVISION, Vector3 } from './three.core.js';\n"
    "class WebGLRenderer { sum() { return plus(1, 2) + new Vector3(4).x; } }\n"
    "export { WebGLRenderer };\n";

inline std::string make_fake_web(const std::string& root) {
  write_text(root + "/viewer/index.html", "<!doctype html><title>fake</title>\n");
  write_text(root + "/viewer/viewer.js", "// fake viewer\n");
  write_text(root + "/node_modules/three/build/three.core.js", kFakeCore);
  write_text(root + "/node_modules/three/build/three.module.js", kFakeModule);
  return root;
}

inline view::ViewerItem random_item(int64_t frames, uint64_t seed) {
  at::manual_seed(seed);
  view::ViewerItem item;
  item.label = "seq" + std::to_string(seed);
  item.sequence_name = "seq" + std::to_string(seed) + ".npz";
  item.sequence = static_cast<int64_t>(seed);
  item.combo = "lw_rp";
  item.pose_true = core::axis_angle_to_matrix(at::randn({frames, 24, 3}) * 0.2);
  item.pose_pred = core::axis_angle_to_matrix(at::randn({frames, 24, 3}) * 0.2);
  item.tran_true = at::zeros({frames, 3});
  item.tran_true.select(1, 0).copy_(at::arange(frames, at::kFloat) / 30.f);
  item.tran_pred = item.tran_true * 0.5 + 2.0;  // offset start, half the speed
  item.contact_true = at::ones({frames, 2});
  item.contact_pred = at::full({frames, 2}, 0.25);
  item.metrics = {{"mpjpe_cm", 12.5}, {"jitter", std::nan("")}};  // NaN: no value
  return item;
}

}  // namespace mp::view::testing
