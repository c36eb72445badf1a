// Seeds and device of a training run (see run_setup.h).
#include "train/detail/run_setup.h"

#include <torch/cuda.h>

#include <string>

#include "core/error.h"

namespace mp::train::detail {
namespace {

// splitmix64 (Steele et al. 2014): decorrelates the seeds derived below.
uint64_t mix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace

uint64_t epoch_seed(uint64_t seed, int module, int64_t epoch) {
  return mix(mix(mix(seed) ^ static_cast<uint64_t>(module + 1)) ^
             static_cast<uint64_t>(epoch + 2)) >>
         1;
}

uint64_t rank_seed(uint64_t seed, int rank) {
  return rank == 0 ? seed : mix(seed ^ mix(static_cast<uint64_t>(rank))) >> 1;
}

c10::Device resolve_device(const std::string& name, const std::string& setting) {
  if (name == "auto")
    return torch::cuda::is_available() ? c10::Device(c10::kCUDA) : c10::Device(c10::kCPU);
  if (name == "cpu") return c10::Device(c10::kCPU);
  if (!torch::cuda::is_available()) {
    throw Error::bad_input(
        setting + " = \"" + name +
        "\": CUDA is not available (this LibTorch build has no CUDA support or no GPU is "
        "visible); use cpu");
  }
  const c10::Device device(name);
  const auto count = static_cast<int64_t>(torch::cuda::device_count());
  MP_CHECK_INPUT(
      !device.has_index() || device.index() < count,
      setting + " = \"" + name + "\": only " + std::to_string(count) + " CUDA device(s) visible");
  return device;
}

}  // namespace mp::train::detail
