// Module weights and weight files.
#include "models/weights.h"

#include <torch/torch.h>

#include <set>

#include "core/error.h"
#include "core/tensor_check.h"
#include "io/state_dict.h"

namespace mp::models {

NamedTensors state_dict(const torch::nn::Module& module) {
  NamedTensors out;
  for (const auto& item : module.named_parameters(/*recurse=*/true)) {
    out.emplace_back(item.key(), item.value());
  }
  for (const auto& item : module.named_buffers(/*recurse=*/true)) {
    out.emplace_back(item.key(), item.value());
  }
  return out;
}

int64_t count_parameters(const torch::nn::Module& module) {
  int64_t count = 0;
  for (const auto& parameter : module.parameters(/*recurse=*/true)) count += parameter.numel();
  return count;
}

void load_state_dict(torch::nn::Module& module, const NamedTensors& tensors,
                     const std::string& source, const std::string& prefix) {
  auto targets = module.named_parameters(/*recurse=*/true);
  for (const auto& item : module.named_buffers(/*recurse=*/true)) {
    targets.insert(item.key(), item.value());
  }
  std::set<std::string> seen;
  torch::NoGradGuard no_grad;
  for (const auto& [stored_key, tensor] : tensors) {
    if (stored_key.rfind(prefix, 0) != 0) continue;
    const std::string key = stored_key.substr(prefix.size());
    auto* target = targets.find(key);
    if (target == nullptr) {
      throw Error::bad_input(source + ": " + stored_key +
                             ": unexpected key; the network has no parameter of that name");
    }
    if (!tensor.defined() || tensor.sizes() != target->sizes()) {
      throw Error::bad_input(source + ": " + stored_key + ": expected shape " +
                             core::shape_string(*target) + ", found " + core::shape_string(tensor));
    }
    MP_CHECK_INPUT(tensor.is_floating_point(),
                   source + ": " + stored_key + ": expected a floating-point tensor, found " +
                       std::string(c10::toString(tensor.scalar_type())));
    MP_CHECK_INPUT(seen.insert(key).second, source + ": " + stored_key + ": duplicate key");
    target->copy_(tensor);
  }
  for (const auto& item : targets) {
    if (seen.count(item.key()) == 0) {
      throw Error::bad_input(source + ": " + prefix + item.key() + ": missing; expected shape " +
                             core::shape_string(item.value()));
    }
  }
}

void save_weights(const torch::nn::Module& module, const std::string& path,
                  const std::string& prefix) {
  NamedTensors tensors;
  for (auto& [key, tensor] : state_dict(module)) {
    tensors.emplace_back(prefix + key, tensor.detach().contiguous());
  }
  io::save_state_dict(path, tensors);
}

void load_weights(torch::nn::Module& module, const std::string& path, const std::string& prefix) {
  load_state_dict(module, io::load_state_dict(path), path, prefix);
}

}  // namespace mp::models
