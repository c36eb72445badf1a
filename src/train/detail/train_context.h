// What train() prepares once and every module's run uses (the device, the data, the combined net,
// the process group), what one module's run holds from its first epoch to its last, and the
// rank-0 decisions every rank follows. Shared by the loop (trainer.cpp), the preflight
// (preflight.cpp) and the checkpoints of a module's run (module_checkpoints.cpp).
#pragma once

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include <memory>
#include <string>
#include <vector>

#include "data/training_data.h"
#include "models/mobileposer_net.h"
#include "train/detail/module_step.h"
#include "train/detail/torch_fwd.h"
#include "train/distributed.h"
#include "train/train_options.h"

namespace mp::train::detail {

struct Context {
  const TrainOptions* options = nullptr;
  c10::Device device{c10::kCPU};
  const data::TrainingData* data = nullptr;
  models::MobilePoserNet net{nullptr};
  at::Tensor rest_joints;                                    // [24,3] on the device
  const std::vector<data::WindowItem>* val_items = nullptr;  // the training items if no validation
  ProcessGroup* group = nullptr;                             // null: one process
  double bucket_mb = 4;
  int rank() const { return group ? group->rank() : 0; }
  int world() const { return group ? group->size() : 1; }
  bool writer() const { return rank() == 0; }  // rank 0 alone writes files
};

// What one module's training holds from its first epoch to its last.
struct ModuleRun {
  ModuleKind m;
  const ModuleTrainOptions& mo;
  std::string name, dir, last;  // last = <dir>/last.pt
  StepSettings settings;
  torch::nn::Module& module;
  std::unique_ptr<torch::optim::Optimizer> optimizer;
  bool drop_last;
  double clip;                               // gradient norm bound; 0 = off
  std::unique_ptr<GradientReducer> reducer;  // several processes only
  size_t terms_per_step = 0;
};

// Parameters and buffers of `module` as rank 0 has them, on every rank (one process: nothing).
void broadcast_weights(Context& ctx, torch::nn::Module& module, const std::string& what);

// Rank 0's flag on every rank: decisions (resume, best-k) are taken there and followed everywhere.
bool rank0_decides(Context& ctx, bool flag, const std::string& what);

}  // namespace mp::train::detail
