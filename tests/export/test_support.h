// Shared pieces of the export tests: a seeded random network, masked IMU input, the ONNX Runtime
// script of this source tree, and the max-difference measure.
#pragma once

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "export/onnx_runtime.h"
#include "infer/model.h"

namespace mp::exporting::testing_support {

inline infer::LoadedModel seeded_model(uint64_t seed = 7) {
  at::manual_seed(seed);
  return infer::random_model();
}

inline double max_diff(const at::Tensor& a, const at::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  return (a.to(at::kDouble) - b.to(at::kDouble)).abs().max().item<double>();
}

inline const at::Tensor& named(const NamedTensors& tensors, const std::string& name) {
  for (const auto& [key, value] : tensors) {
    if (key == name) return value;
  }
  ADD_FAILURE() << "no tensor " << name;
  static const at::Tensor none;
  return none;
}

// imu [T,60] of unit scale with the slots outside lw_rp (0, 3) zeroed, as a masked combo is.
inline at::Tensor masked_imu(int64_t frames, uint64_t seed = 11) {
  at::manual_seed(seed);
  auto acc = at::randn({frames, 5, 3}) * 0.3;
  auto ori = at::randn({frames, 5, 9}) * 0.5;
  for (int64_t slot : {1, 2, 4}) {
    acc.select(1, slot).zero_();
    ori.select(1, slot).zero_();
  }
  return at::cat({acc.reshape({frames, 15}), ori.reshape({frames, 45})}, 1).contiguous();
}

inline std::string run_onnx_script() {
  const char* source = std::getenv("MP_SOURCE_DIR");
  return std::string(source != nullptr ? source : MP_SOURCE_DIR_FALLBACK) +
         "/web/tools/run_onnx.mjs";
}

// Skips the calling test (with the reason) when node or web/node_modules is missing.
#define MP_REQUIRE_ONNX_RUNTIME(runtime)                                                \
  do {                                                                                  \
    if (!(runtime).available()) {                                                       \
      GTEST_SKIP() << "ONNX Runtime check skipped: " << (runtime).unavailable_reason(); \
    }                                                                                   \
  } while (0)

}  // namespace mp::exporting::testing_support
