// The inference kernels (src/infer/detail): products, cells, the task pool and the per-frame
// post-processing against their ATen / models counterparts.
#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <vector>

#include "infer/detail/frame_math.h"
#include "infer/detail/lstm_kernel.h"
#include "infer/detail/task_pool.h"
#include "models/post_process.h"
#include "support/tensors.h"

namespace mp::infer::detail {
namespace {

using mp::testing::max_diff;

// Each vector path (portable, AVX2, AVX-512) runs the same checks; paths the CPU lacks are
// skipped, so a CPU with AVX-512 checks all three.
class KernelPaths : public ::testing::TestWithParam<KernelLevel> {
 protected:
  void SetUp() override {
    restore_ = kernel_level();
    if (set_kernel_level(GetParam()) != GetParam()) GTEST_SKIP() << "CPU lacks this vector path";
  }
  void TearDown() override { set_kernel_level(restore_); }
  KernelLevel restore_ = KernelLevel::portable;
};

INSTANTIATE_TEST_SUITE_P(Levels, KernelPaths,
                         ::testing::Values(KernelLevel::portable, KernelLevel::avx2,
                                           KernelLevel::avx512));

TEST_P(KernelPaths, PackedProductsMatchMatmulAcrossPartialPanels) {
  at::manual_seed(7);
  // m = 37: one full 32-row panel and a partial one; n = 8 exercises the 6- and 3-row tiles and
  // the single-row remainder; the weight is a column block (stride 70) of a wider matrix.
  const auto wide = at::randn({37, 70}), x = at::randn({8, 61}), b = at::randn({37});
  const auto addend = at::randn({8, 37});
  const auto w = wide.narrow(1, 5, 61);
  const auto packed = pack_matrix(wide.data_ptr<float>() + 5, 37, 61, 70);
  auto y = at::empty({8, 37});
  gemm_packed(x.data_ptr<float>(), 8, 61, packed, b.data_ptr<float>(), addend.data_ptr<float>(), 37,
              y.data_ptr<float>(), 37, true);
  EXPECT_LT(max_diff(y, at::relu(x.matmul(w.t()) + b + addend)), 1e-4);
  auto v = at::empty({37});
  gemv_packed(packed, x.data_ptr<float>(), b.data_ptr<float>(), v.data_ptr<float>());
  EXPECT_LT(max_diff(v, w.mv(x[0]) + b), 1e-4);
  // 1024 rows: the 4-panel groups of the vector product.
  const auto big = at::randn({1024, 256}), h = at::randn({256});
  auto out = at::empty({1024});
  gemv_packed(pack_matrix(big.data_ptr<float>(), 1024, 256, 256), h.data_ptr<float>(), nullptr,
              out.data_ptr<float>());
  EXPECT_LT(max_diff(out, big.mv(h)), 1e-3);
}

TEST_P(KernelPaths, LstmCellMatchesTheGateFormulas) {
  at::manual_seed(5);
  const int64_t H = 24;
  const auto gates = at::randn({4 * H}) * 3, c0 = at::randn({H});
  const auto g = gates.chunk(4);
  const auto c_ref = at::sigmoid(g[1]) * c0 + at::sigmoid(g[0]) * at::tanh(g[2]);
  const auto h_ref = at::sigmoid(g[3]) * at::tanh(c_ref);
  auto work = gates.clone(), c = c0.clone(), h = at::empty({H});
  lstm_cell(work.data_ptr<float>(), c.data_ptr<float>(), h.data_ptr<float>(), H);
  EXPECT_LT(max_diff(c, c_ref), 1e-6);
  EXPECT_LT(max_diff(h, h_ref), 1e-6);
  work = gates.clone();
  lstm_cell_from_zero(work.data_ptr<float>(), c.data_ptr<float>(), h.data_ptr<float>(), H);
  const auto c_zero = at::sigmoid(g[0]) * at::tanh(g[2]);
  EXPECT_LT(max_diff(c, c_zero), 1e-6);
  EXPECT_LT(max_diff(h, at::sigmoid(g[3]) * at::tanh(c_zero)), 1e-6);
}

TEST(RunTasks, RunsEveryTaskExactlyOnceWithTwoThreads) {
  const int restore = at::get_num_threads();
  at::set_num_threads(2);
  std::vector<std::atomic<int>> hits(50);
  std::vector<std::function<void()>> tasks;
  for (int i = 0; i < 50; ++i) tasks.emplace_back([&hits, i] { hits[i].fetch_add(1); });
  for (int round = 0; round < 20; ++round) run_tasks(tasks);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(hits[i].load(), 20) << "task " << i;
  std::vector<std::function<void()>> failing = {[] {}, [] { throw std::runtime_error("x"); }};
  EXPECT_THROW(run_tasks(failing), std::runtime_error);
  at::set_num_threads(restore);
}

TEST(PostProcessFrame, MatchesModelsPostProcessPose) {
  at::manual_seed(6);
  auto r6d = at::randn({96});
  r6d.narrow(0, 6 * 3, 6).zero_();  // a degenerate joint: NaN columns become 0 in both
  auto local = at::empty({24, 3, 3});
  post_process_frame(r6d.data_ptr<float>(), local.data_ptr<float>());
  EXPECT_LT(max_diff(local, models::post_process_pose(r6d)), 1e-5);
}

}  // namespace
}  // namespace mp::infer::detail
