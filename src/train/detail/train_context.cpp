// The rank-0 decisions and weights every rank follows (see train_context.h).
#include "train/detail/train_context.h"

#include <torch/torch.h>

namespace mp::train::detail {

void broadcast_weights(Context& ctx, torch::nn::Module& module, const std::string& what) {
  if (!ctx.group) return;
  std::vector<at::Tensor> tensors;
  for (const auto& p : module.parameters()) tensors.push_back(p.detach());
  for (const auto& b : module.buffers()) tensors.push_back(b.detach());
  ctx.group->broadcast(tensors, 0, what);
}

bool rank0_decides(Context& ctx, bool flag, const std::string& what) {
  if (!ctx.group) return flag;
  std::vector<at::Tensor> value{torch::full({1}, flag ? 1 : 0, torch::kInt)};
  ctx.group->broadcast(value, 0, what);
  return value[0].item<int>() != 0;
}

}  // namespace mp::train::detail
