// Shared pieces of the export tests: the ONNX Runtime script of this source tree and named outputs;
// the network, inputs and max-difference measure come from tests/support.
#pragma once

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <string>

#include "export/onnx_runtime.h"
#include "support/files.h"
#include "support/models.h"
#include "support/tensors.h"

namespace mp::exporting::testing {

using mp::testing::masked_imu;
using mp::testing::seeded_model;

// max_diff of tests/support, for outputs that must also have the reference's shape.
inline double max_diff(const at::Tensor& a, const at::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  return mp::testing::max_diff(a, b);
}

inline const at::Tensor& named(const NamedTensors& tensors, const std::string& name) {
  for (const auto& [key, value] : tensors) {
    if (key == name) return value;
  }
  ADD_FAILURE() << "no tensor " << name;
  static const at::Tensor none;
  return none;
}

inline std::string run_onnx_script() {
  return mp::testing::source_dir() + "/web/tools/run_onnx.mjs";
}

// Skips the calling test (with the reason) when node or web/node_modules is missing.
#define MP_REQUIRE_ONNX_RUNTIME(runtime)                                                \
  do {                                                                                  \
    if (!(runtime).available()) {                                                       \
      GTEST_SKIP() << "ONNX Runtime check skipped: " << (runtime).unavailable_reason(); \
    }                                                                                   \
  } while (0)

}  // namespace mp::exporting::testing
