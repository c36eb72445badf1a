// The built-in body's rest joints (builtin_skeleton.h), from its model through rest_shape().
#include "body/builtin_skeleton.h"

#include <ATen/ATen.h>

#include "body/body_model.h"

namespace mp::body {

static_assert(kNumJoints == 24, "builtin_rest_joints() is declared for the SMPL tree");

const std::array<std::array<double, 3>, 24>& builtin_rest_joints() {
  static const std::array<std::array<double, 3>, 24> joints = [] {
    const auto rest =
        rest_shape(*BodyModel::builtin(), at::Tensor()).joints.to(at::kDouble).contiguous();
    const auto r = rest.accessor<double, 2>();
    std::array<std::array<double, 3>, 24> out{};
    for (int j = 0; j < kNumJoints; ++j) out[j] = {r[j][0], r[j][1], r[j][2]};
    return out;
  }();
  return joints;
}

}  // namespace mp::body
