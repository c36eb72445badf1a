// Seeds and device of a training run: the derived seeds are distinct per (module, epoch) and rank
// while rank 0 keeps the single-process stream, and train.device names what it cannot provide.
#include "train/detail/run_setup.h"

#include <gtest/gtest.h>
#include <torch/cuda.h>

#include <cstdint>
#include <limits>
#include <set>
#include <string>

#include "core/error.h"

namespace mp::train::detail {
namespace {

TEST(EpochSeed, IsDistinctPerModuleAndEpochAndFitsASignedSeed) {
  std::set<uint64_t> seen;
  for (int module = 0; module < 4; ++module) {
    for (int64_t epoch = kInitEpoch; epoch <= 20; ++epoch) {
      const uint64_t seed = epoch_seed(42, module, epoch);
      EXPECT_EQ(seed, epoch_seed(42, module, epoch));  // a function of its arguments alone
      // Shifted right by one, so torch::manual_seed's int64 reading of it stays non-negative.
      EXPECT_LE(seed, static_cast<uint64_t>(std::numeric_limits<int64_t>::max()));
      seen.insert(seed);
    }
  }
  EXPECT_EQ(seen.size(), 4u * 22u);
  EXPECT_NE(epoch_seed(42, 0, 1), epoch_seed(43, 0, 1));
}

TEST(RankSeed, KeepsRankZeroAndSeparatesTheOthers) {
  const uint64_t seed = epoch_seed(7, 2, 3);
  EXPECT_EQ(rank_seed(seed, 0), seed);
  std::set<uint64_t> seen{seed};
  for (int rank = 1; rank < 8; ++rank) seen.insert(rank_seed(seed, rank));
  EXPECT_EQ(seen.size(), 8u);
}

TEST(ResolveDevice, ReadsCpuAndAutoAndNamesMissingCuda) {
  EXPECT_TRUE(resolve_device("cpu").is_cpu());
  EXPECT_EQ(resolve_device("auto").is_cuda(), torch::cuda::is_available());
  if (torch::cuda::is_available()) GTEST_SKIP() << "CUDA is available here";
  try {
    resolve_device("cuda:0");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    EXPECT_EQ(std::string(e.what()).rfind("train.device = \"cuda:0\": CUDA is not available", 0),
              0u)
        << e.what();
  }
  try {
    resolve_device("cuda", "bench --device");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("bench --device = \"cuda\": CUDA", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace mp::train::detail
