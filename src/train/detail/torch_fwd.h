// Forward declarations of the LibTorch classes that train's private headers pass by reference, so
// those headers need not include <torch/nn/module.h> or the optimizers (docs/style.md §11).
#pragma once

namespace torch::nn {
class Module;
}  // namespace torch::nn
namespace torch::optim {
class Optimizer;
}  // namespace torch::optim
