// The loss of one module on one batch (docs/method.md §6.1–6.4): its input built from GT joints
// plus fresh Gaussian noise and the IMU vector, its forward and its loss. Shared by the trainer and
// the training benchmark, with the optimizer of each module; the loop is trainer.cpp's.
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include <memory>

#include "data/training_data.h"
#include "models/mobileposer_net.h"
#include "train/detail/torch_fwd.h"
#include "train/losses.h"
#include "train/train_options.h"

namespace mp::train::detail {

struct StepSettings {
  ModuleKind module = ModuleKind::kPoser;
  at::Tensor rest_joints;  // [24,3] float32 on the training device (Poser FK loss)
  double noise_std = 0;    // m, added to the GT joint inputs when noise is on
  bool compat = false;     // unmasked losses, original velocity loss (D13, D14)
  VelocityLossOptions velocity_loss;
};

// Every tensor of `batch` on `device` (lengths stay on the CPU, where the packing wants them).
data::Batch batch_to_device(const data::Batch& batch, const c10::Device& device);

// The network of `module` inside the combined net.
torch::nn::Module& module_of(models::MobilePoserNetImpl& net, ModuleKind module);

// Forward and loss of settings.module on a batch already on the device. `add_noise`: draw
// N(0, noise_std²) per joint coordinate from the global generator (training; validation only
// under compat, D16). Joints never gets noise (its input is the IMU vector only).
LossTerms module_loss(models::MobilePoserNetImpl& net, const StepSettings& settings,
                      const data::Batch& batch, bool add_noise);

// The optimizer o names (§6.1: Adam or AdamW, o.lr, o.weight_decay) over module's parameters.
std::unique_ptr<torch::optim::Optimizer> make_optimizer(torch::nn::Module& module,
                                                        const ModuleTrainOptions& o);

}  // namespace mp::train::detail
