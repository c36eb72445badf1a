// The z-up -> y-up matrix (world_frame.h).
#include "core/world_frame.h"

#include <ATen/ops/tensor.h>

namespace mp::core {

at::Tensor z_up_to_y_up(at::ScalarType dtype) {
  return at::tensor({1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0}, at::kDouble)
      .reshape({3, 3})
      .to(dtype);
}

}  // namespace mp::core
