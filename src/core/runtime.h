// Process-wide runtime setup: thread pools, seeds, and a one-line machine description for
// benchmarks.
#pragma once

#include <cstdint>
#include <string>

namespace mp::core {

// Number of online CPU cores.
int hardware_threads();

// Sets LibTorch's intra-op pool to `threads` (0 = all cores) and keeps OpenBLAS single-threaded
// inside it, so the two pools do not oversubscribe the cores (DESIGN.md "Threads").
void configure_threads(int threads);
int configured_threads();

// Seeds LibTorch's global generator.
void set_global_seed(uint64_t seed);

// "CPU <model>, <n> cores, <t> threads, BLAS <name>, LibTorch <version>".
std::string machine_description();

}  // namespace mp::core
