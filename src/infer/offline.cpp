// Offline inference (method.md §5.6, §7, §9, D1, D18).
#include "infer/offline.h"

#include <ATen/ATen.h>
#include <c10/core/GradMode.h>

#include <optional>

#include "core/error.h"
#include "core/tensor_check.h"
#include "infer/detail/network_kernel.h"
#include "models/post_process.h"
#include "models/network_sizes.h"
#include "physics/optimizer.h"

namespace mp::infer {

Prediction predict_offline(const models::MobilePoserNet& net, const at::Tensor& imu,
                           double floor_y, const OfflineOptions& options,
                           models::LstmState* carried_velocity_state,
                           physics::PhysicsState* carried_physics_state) {
  options.translation.validate();
  MP_CHECK_SHAPE(imu, {-1, models::kImuInputSize}, "imu");
  MP_CHECK_INPUT(imu.size(0) >= 1, "imu: expected at least one frame, found 0");
  MP_CHECK(!net->is_training(), "predict_offline needs the network in eval() mode");
  c10::NoGradGuard no_grad;
  const int64_t frames = imu.size(0);
  const auto device = net->parameters().front().device();
  const auto x = imu.to(device, at::kFloat).unsqueeze(0);

  // Default: every sequence starts from the zero state, as in training (D1). compat carries the
  // final state of the previous call, as the original's streaming-path velocity does.
  const bool carry = options.compat && carried_velocity_state != nullptr;
  models::LstmState initial;
  if (carry) initial = *carried_velocity_state;
  Prediction p;
  if (detail::kernel_supports(net)) {
    // Our kernels: the same math as the modules' forward (tested to 1e-5), several times faster
    // than LibTorch's CPU LSTM for one sequence.
    const detail::NetworkKernel kernel(net);
    const int64_t hidden = kernel.velocity.hidden;
    auto state = detail::to_velocity_state(initial, hidden);
    const auto out = detail::forward_sequence(kernel, x[0].contiguous(), state);
    if (carry) *carried_velocity_state = detail::from_velocity_state(state, hidden);
    p.pose_local = models::post_process_pose(out.pose_r6d);
    p.joints = out.joints.reshape({frames, 24, 3});
    p.contact_logits = out.contact;
    p.velocity = out.velocity.reshape({frames, 24, 3});
  } else {
    auto out = net.ptr()->forward(x, {}, initial);
    if (carry) *carried_velocity_state = out.velocity_state;
    p.pose_local = out.pose[0].cpu();
    p.joints = out.joints[0].reshape({frames, 24, 3}).cpu();
    p.contact_logits = out.contact[0].cpu();
    p.velocity = out.velocity[0].reshape({frames, 24, 3}).cpu();
  }
  p.tran = fuse_translation(p.joints, p.contact_logits, p.velocity, floor_y, options.translation);

  if (options.physics.optimizer != nullptr) {
    const auto& optimizer = *options.physics.optimizer;
    // D18(c): a fresh state per sequence by default; compat keeps the caller's state.
    std::optional<physics::PhysicsState> fresh;
    physics::PhysicsState* state = carried_physics_state;
    if (state == nullptr || optimizer.options().reset_per_sequence) {
      fresh.emplace(optimizer);
      state = &*fresh;
    }
    refine_with_physics(optimizer, *state, p);
  }
  return p;
}

void refine_with_physics(const physics::PhysicsOptimizer& optimizer, physics::PhysicsState& state,
                         Prediction& prediction) {
  const int64_t frames = prediction.pose_local.size(0);
  MP_CHECK_SHAPE(prediction.pose_local, {frames, 24, 3, 3}, "pose_local");
  MP_CHECK_SHAPE(prediction.velocity, {frames, 24, 3}, "velocity");
  MP_CHECK_SHAPE(prediction.contact_logits, {frames, 2}, "contact logits");
  auto pose = prediction.pose_local.to(at::kDouble).contiguous();
  const auto velocity = prediction.velocity.to(at::kDouble).contiguous();
  const auto logits = prediction.contact_logits.to(at::kDouble).contiguous();
  auto tran = prediction.tran.defined() ? prediction.tran.to(at::kFloat).contiguous().clone()
                                        : at::zeros({frames, 3});
  double* pose_data = pose.data_ptr<double>();
  const double* vel_data = velocity.data_ptr<double>();
  const double* logit_data = logits.data_ptr<double>();
  float* tran_data = tran.data_ptr<float>();
  const bool keep_physics_translation =
      optimizer.options().physics_translation == physics::TranslationSource::kPhysics;

  physics::PhysicsInput input;
  for (int64_t t = 0; t < frames; ++t) {
    double* frame_pose = pose_data + t * 24 * 9;
    for (int j = 0; j < 24; ++j) {
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) input.pose[j](r, c) = frame_pose[j * 9 + r * 3 + c];
      }
    }
    physics::JointVelocities v_hat;
    for (int j = 0; j < 24; ++j) {
      for (int k = 0; k < 3; ++k) v_hat(j, k) = vel_data[t * 72 + j * 3 + k];
    }
    // D18(a): global m/s velocities (2·v̂ with the root added) by default; compat as is.
    input.joint_velocity = physics::physics_joint_velocity(v_hat, optimizer.options());
    input.contact_logits = Eigen::Vector2d(logit_data[t * 2], logit_data[t * 2 + 1]);
    const auto out = optimizer.step(state, input);
    for (int j = 0; j < 24; ++j) {
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) frame_pose[j * 9 + r * 3 + c] = out.pose[j](r, c);
      }
    }
    // D18(d): the original discards the physics translation; `physics` keeps it.
    if (keep_physics_translation) {
      for (int k = 0; k < 3; ++k) tran_data[t * 3 + k] = static_cast<float>(out.translation[k]);
    }
  }
  prediction.pose_local = pose.to(at::kFloat);
  prediction.tran = tran;
}

}  // namespace mp::infer
