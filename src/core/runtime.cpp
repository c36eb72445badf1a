// Thread and seed setup.
#include "core/runtime.h"

#include <ATen/Context.h>
#include <ATen/Parallel.h>
#include <dlfcn.h>
#include <torch/version.h>
#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <climits>
#include <fstream>
#include <thread>

namespace mp::core {
namespace {
int g_threads = 0;

// OpenBLAS is found at run time so that a build against another BLAS still links.
void set_blas_threads(int threads) {
  using SetThreads = void (*)(int);
  if (auto fn = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
    fn(threads);
}

std::string blas_name() {
  using Config = char* (*)();
  if (auto fn = reinterpret_cast<Config>(dlsym(RTLD_DEFAULT, "openblas_get_config"))) {
    return fn();  // "OpenBLAS 0.3.21 ..."
  }
  return "reference or unknown BLAS";
}
}  // namespace

int hardware_threads() {
  const long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : static_cast<int>(std::thread::hardware_concurrency());
}

void configure_threads(int threads) {
  if (threads <= 0) threads = hardware_threads();
  g_threads = threads;
  at::set_num_threads(threads);
  set_blas_threads(1);
}

TrainingThreads::TrainingThreads() : threads_(configured_threads()) {
  at::set_num_threads(1);
  set_blas_threads(threads_);
}

TrainingThreads::~TrainingThreads() { configure_threads(threads_); }

void keep_freed_memory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, INT_MAX);
  mallopt(M_TOP_PAD, 64 << 20);
#endif
}

int configured_threads() { return g_threads > 0 ? g_threads : at::get_num_threads(); }

void set_global_seed(uint64_t seed) { at::manual_seed(seed); }

std::string machine_description() {
  std::string model = "unknown CPU";
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  return "CPU " + model + ", " + std::to_string(hardware_threads()) + " cores, " +
         std::to_string(configured_threads()) + " threads, BLAS " + blas_name() + ", LibTorch " +
         TORCH_VERSION;
}

}  // namespace mp::core
