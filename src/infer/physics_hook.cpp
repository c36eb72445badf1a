// Physics refinement set-up (method.md §9, D18; physics.md §3).
#include "infer/physics_hook.h"

#include <ATen/ATen.h>

#include "body/body_model.h"
#include "body/forward_kinematics.h"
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

void refine_frame(const physics::PhysicsOptimizer& optimizer, physics::PhysicsState& state,
                  float* pose, const float* velocity, const float* logits, float* tran) {
  physics::PhysicsInput input;
  physics::JointVelocities v_hat;
  for (int j = 0; j < 24; ++j) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) input.pose[j](r, c) = pose[j * 9 + r * 3 + c];
      v_hat(j, r) = velocity[j * 3 + r];
    }
  }
  // D18(a): global m/s velocities (2·v̂ with the root added) by default; compat as is.
  input.joint_velocity = physics::physics_joint_velocity(v_hat, optimizer.options());
  input.contact_logits = Eigen::Vector2d(logits[0], logits[1]);
  const auto out = optimizer.step(state, input);
  for (int j = 0; j < 24; ++j) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) pose[j * 9 + r * 3 + c] = static_cast<float>(out.pose[j](r, c));
    }
  }
  if (optimizer.options().physics_translation == physics::TranslationSource::kPhysics) {
    for (int k = 0; k < 3; ++k) tran[k] = static_cast<float>(out.translation[k]);
  }
}

at::Tensor refined_joints(const physics::PhysicsOptimizer& optimizer, const at::Tensor& pose_local) {
  const auto& rest = optimizer.model().rest_joints();
  auto rest_joints = at::empty({24, 3}, at::kDouble);
  double* r = rest_joints.data_ptr<double>();
  for (int j = 0; j < 24; ++j) {
    for (int k = 0; k < 3; ++k) r[j * 3 + k] = rest(j, k);
  }
  return body::forward_kinematics(pose_local, rest_joints).joints;
}

}  // namespace mp::infer
