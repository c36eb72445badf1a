// Test support shared by the infer, export and live tests: a seeded random network and masked IMU
// input.
#pragma once

#include <ATen/ATen.h>

#include <cstdint>

#include "infer/model.h"

namespace mp::testing {

// A random network in eval mode, the same for the same seed.
inline infer::LoadedModel seeded_model(uint64_t seed = 7,
                                       const models::NetworkHiddenSizes& hidden = {}) {
  at::manual_seed(seed);
  return infer::random_model(hidden);
}

// Four different hidden sizes, none the published one, so code that uses one module's size for
// another's buffers fails.
inline models::NetworkHiddenSizes distinct_hidden_sizes() {
  models::NetworkHiddenSizes h;
  h.joints = 40;
  h.pose = 24;
  h.foot_contact = 12;
  h.velocity = 32;
  return h;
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

}  // namespace mp::testing
