// Physics refinement set-up (method.md §9, D18; physics.md §3).
#include "infer/physics_hook.h"

#include <ATen/ATen.h>

#include "body/body_model.h"
#include "physics/character_model.h"

namespace mp::infer {

std::unique_ptr<physics::PhysicsOptimizer> make_physics_optimizer(
    const body::BodyModel& model, const physics::OptimizerOptions& options) {
  options.validate();
  const auto joints = body::rest_shape(model, at::Tensor()).joints.to(at::kDouble).contiguous();
  physics::RestJoints rest;
  const double* p = joints.data_ptr<double>();
  for (int j = 0; j < 24; ++j) {
    for (int k = 0; k < 3; ++k) rest(j, k) = p[j * 3 + k];
  }
  return std::make_unique<physics::PhysicsOptimizer>(
      physics::build_character_model(rest, physics::kSmplParents), options);
}

}  // namespace mp::infer
