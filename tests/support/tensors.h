// Test support shared by the library tests: comparing tensors.
#pragma once

#include <ATen/ATen.h>

namespace mp::testing {

// Largest absolute difference, in double (shapes broadcast).
inline double max_diff(const at::Tensor& a, const at::Tensor& b) {
  return (a.to(at::kDouble) - b.to(at::kDouble)).abs().max().item<double>();
}

}  // namespace mp::testing
