// Test support shared by the library tests: comparing tensors.
#pragma once

#include <ATen/ATen.h>
#include <gtest/gtest.h>

namespace mp::testing_support {

// Largest absolute difference, in double; the shapes must be equal (no broadcasting).
inline double max_diff(const at::Tensor& a, const at::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  return (a.to(at::kDouble) - b.to(at::kDouble)).abs().max().item<double>();
}

}  // namespace mp::testing_support
