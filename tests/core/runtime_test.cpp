// Thread policy (runtime.h): one pool at a time, and training's split restored on scope exit.
#include "core/runtime.h"

#include <ATen/Parallel.h>
#include <dlfcn.h>
#include <gtest/gtest.h>

namespace mp::core {
namespace {

// OpenBLAS's own thread count, or -1 when the BLAS is not OpenBLAS.
int blas_threads() {
  using Get = int (*)();
  auto fn = reinterpret_cast<Get>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return fn ? fn() : -1;
}

TEST(Runtime, IntraOpPoolGetsTheThreadsAndBlasOneOutsideTraining) {
  configure_threads(2);
  EXPECT_EQ(configured_threads(), 2);
  EXPECT_EQ(at::get_num_threads(), 2);
  if (blas_threads() >= 0) {
    EXPECT_EQ(blas_threads(), 1);
  }
  {
    const TrainingThreads training;
    EXPECT_EQ(at::get_num_threads(), 1);
    if (blas_threads() >= 0) {
      EXPECT_EQ(blas_threads(), 2);
    }
  }
  EXPECT_EQ(at::get_num_threads(), 2);
  if (blas_threads() >= 0) {
    EXPECT_EQ(blas_threads(), 1);
  }
  configure_threads(1);
}

}  // namespace
}  // namespace mp::core
