// Process memory policy for training: keep freed memory instead of returning it to the kernel.
// A 256×125 training step allocates and frees buffers of up to ~130 MB each (LSTM gates, saved
// activations); with glibc's defaults they are mmap'ed and unmapped every step, and the page
// faults of touching them again cost ~35% of the step on CPU.
#pragma once

namespace mp::train::detail {

// glibc only (a no-op elsewhere): serve large blocks from the heap (M_MMAP_MAX = 0) and never
// trim it (M_TRIM_THRESHOLD at its maximum), so the peak working set stays mapped. Idempotent.
void keep_freed_memory();

}  // namespace mp::train::detail
