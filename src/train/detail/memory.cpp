// Memory policy (glibc mallopt).
#include "train/detail/memory.h"

#include <climits>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace mp::train::detail {

void keep_freed_memory() {
#if defined(__GLIBC__)
  // Measured on `bench train` (256×125, Poser, 1 thread): 20.0 s -> 13.0 s per step.
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, INT_MAX);
  mallopt(M_TOP_PAD, 64 << 20);
#endif
}

}  // namespace mp::train::detail
