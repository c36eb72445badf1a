// Per-module forward + loss.
#include "train/detail/module_step.h"

#include <torch/torch.h>

#include "core/error.h"
#include "models/mobileposer_net.h"

namespace mp::train::detail {

data::Batch batch_to_device(const data::Batch& batch, const c10::Device& device) {
  if (device.is_cpu()) return batch;
  const auto move = [&](const at::Tensor& t) {
    return t.defined() ? t.to(device, /*non_blocking=*/true) : t;
  };
  data::Batch out = batch;
  out.imu = move(batch.imu);
  out.joints = move(batch.joints);
  out.pose = move(batch.pose);
  out.vel = move(batch.vel);
  out.contact = move(batch.contact);
  out.mask = move(batch.mask);
  return out;
}

torch::nn::Module& module_of(models::MobilePoserNetImpl& net, ModuleKind module) {
  switch (module) {
    case ModuleKind::kPoser:
      return *net.pose;
    case ModuleKind::kJoints:
      return *net.joints;
    case ModuleKind::kFootContact:
      return *net.foot_contact;
    case ModuleKind::kVelocity:
      return *net.velocity;
  }
  MP_CHECK(false, "unknown module");
  return *net.pose;
}

LossTerms module_loss(models::MobilePoserNetImpl& net, const StepSettings& settings,
                      const data::Batch& batch, bool add_noise) {
  const auto& valid = batch.mask;
  if (settings.module == ModuleKind::kJoints) {
    const auto pred = net.joints(batch.imu, batch.lengths).output;
    return joints_loss(pred, batch.joints, valid, settings.compat);
  }
  // Downstream modules see GT joints (plus noise) instead of the Joints output (§5.2, §6.6).
  auto joints = batch.joints;
  if (add_noise && settings.noise_std > 0) {
    joints = joints + torch::randn_like(joints) * settings.noise_std;
  }
  const auto input = torch::cat({joints, batch.imu}, -1);
  switch (settings.module) {
    case ModuleKind::kPoser: {
      const auto pred = net.pose(input, batch.lengths).output;
      // FK term against the clean GT joints (§6.2).
      return poser_loss(pred, batch.pose, batch.joints, settings.rest_joints, valid,
                        settings.compat);
    }
    case ModuleKind::kFootContact: {
      const auto logits = net.foot_contact(input, batch.lengths).output;
      return foot_contact_loss(logits, batch.contact, valid, settings.compat);
    }
    case ModuleKind::kVelocity: {
      MP_CHECK(batch.vel.defined(), "velocity batch without velocity targets");
      const auto pred = net.velocity(input, batch.lengths).output;
      return velocity_loss(pred, batch.vel, valid, settings.compat, settings.velocity_loss);
    }
    case ModuleKind::kJoints:
      break;
  }
  MP_CHECK(false, "unknown module");
  return {};
}

std::unique_ptr<torch::optim::Optimizer> make_optimizer(torch::nn::Module& module,
                                                        const ModuleTrainOptions& o) {
  if (o.optimizer == OptimizerKind::kAdamW) {
    return std::make_unique<torch::optim::AdamW>(
        module.parameters(), torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));
  }
  return std::make_unique<torch::optim::Adam>(
      module.parameters(), torch::optim::AdamOptions(o.lr).weight_decay(o.weight_decay));
}

}  // namespace mp::train::detail
