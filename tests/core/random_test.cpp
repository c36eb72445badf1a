// The seeded generator: pinned first draws of every sampler, and their properties.
#include "core/random.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

namespace mp::core {
namespace {

// SplitMix64's published reference output for seed 0 (the seeding test vector of Vigna's
// xoshiro generators); any change to the constants or shifts breaks it.
TEST(Random, ReproducesSplitMix64ReferenceOutput) {
  Random random(0);
  EXPECT_EQ(random.next(), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(random.next(), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(random.next(), 0x06c45d188009454fULL);
}

// The values below are what this code gives for seed 42; an independent Python transliteration
// of random.cpp gives the same digits.
TEST(Random, PinsTheFirstDrawsOfEachSamplerForSeed42) {
  {
    Random random(42);
    EXPECT_EQ(random.next(), 0xbdd732262feb6e95ULL);
    EXPECT_EQ(random.next(), 0x28efe333b266f103ULL);
  }
  {
    // uniform() = (next() >> 11)·2^-53: 0xbdd732262feb6e95 >> 11 = 6679422623415661, / 2^53.
    Random random(42);
    EXPECT_DOUBLE_EQ(random.uniform(), 0.7415648787718233);
    EXPECT_DOUBLE_EQ(random.uniform(), 0.1599103928769201);
    EXPECT_DOUBLE_EQ(random.uniform(), 0.27860113025513866);
  }
  {
    Random random(7);
    EXPECT_DOUBLE_EQ(random.uniform(-2, 3), -0.050851258043642655);
    EXPECT_DOUBLE_EQ(random.uniform(-2, 3), -1.9160585273592194);
  }
  {
    // 0xbdd732262feb6e95 mod 10 = 3 (no rejection: 2^64 mod 10 = 6 is far below the draw).
    Random random(42);
    const std::vector<uint64_t> expected{3, 1, 8, 4, 0, 2, 5, 8};
    for (uint64_t e : expected) EXPECT_EQ(random.uniform_index(10), e);
  }
  {
    Random random(42);
    EXPECT_NEAR(random.normal(), 0.49295065581737485, 1e-15);
    EXPECT_NEAR(random.normal(), -0.6940056672160174, 1e-15);
    EXPECT_NEAR(random.normal(), -1.2810773478777024, 1e-15);
    EXPECT_NEAR(random.normal(), -0.901557193497174, 1e-15);
  }
  {
    Random random(42);
    std::vector<int> v(10);
    std::iota(v.begin(), v.end(), 0);
    random.shuffle(v.begin(), v.end());
    EXPECT_EQ(v, (std::vector<int>{0, 9, 5, 8, 6, 4, 7, 2, 1, 3}));
  }
}

TEST(Random, SameSeedGivesSameSequenceAndOtherSeedsDiffer) {
  Random a(123), b(123), c(124);
  int equal_to_other = 0;
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.next();
    EXPECT_EQ(x, b.next());
    equal_to_other += x == c.next();
  }
  EXPECT_EQ(equal_to_other, 0);
}

TEST(Random, UniformStaysInItsRange) {
  Random random(5);
  for (int i = 0; i < 10000; ++i) {
    const double u = random.uniform();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    const double v = random.uniform(-3, -1);
    EXPECT_GE(v, -3.0);
    EXPECT_LT(v, -1.0);
  }
}

TEST(Random, UniformIndexCoversEveryValueEvenly) {
  Random random(9);
  constexpr int kN = 7, kDraws = 70000;
  std::vector<int> count(kN, 0);
  for (int i = 0; i < kDraws; ++i) {
    const uint64_t k = random.uniform_index(kN);
    ASSERT_LT(k, static_cast<uint64_t>(kN));
    ++count[k];
  }
  // Each count is binomial(70000, 1/7): mean 10000, sd 92; 6 sd either way.
  for (int c : count) EXPECT_NEAR(c, 10000, 550);
  EXPECT_EQ(random.uniform_index(1), 0u);
  // n just above 2^63: 2^64 mod n = 2^63 - 12345, so about half the draws are rejected.
  const uint64_t big = (uint64_t{1} << 63) + 12345;
  for (int i = 0; i < 100; ++i) EXPECT_LT(random.uniform_index(big), big);
}

TEST(Random, NormalHasZeroMeanAndUnitVariance) {
  Random random(2024);
  constexpr int kDraws = 100000;
  double sum = 0, sum_sq = 0;
  int beyond_two_sigma = 0;
  for (int i = 0; i < kDraws; ++i) {
    const double x = random.normal();
    sum += x;
    sum_sq += x * x;
    beyond_two_sigma += std::abs(x) > 2;
  }
  const double mean = sum / kDraws, variance = sum_sq / kDraws - mean * mean;
  // Standard errors: mean 1/sqrt(1e5) = 0.0032, variance sqrt(2/1e5) = 0.0045; 5 of each.
  EXPECT_NEAR(mean, 0, 0.016);
  EXPECT_NEAR(variance, 1, 0.023);
  // P(|x| > 2) = 4.55 % for a normal (a uniform of the same variance gives 0).
  EXPECT_NEAR(beyond_two_sigma / static_cast<double>(kDraws), 0.0455, 0.004);
  Random scaled(2024), plain(2024);
  EXPECT_DOUBLE_EQ(scaled.normal(3, 2), 3 + 2 * plain.normal());
}

TEST(Random, ShuffleIsAPermutationAndReachesEveryPosition) {
  Random random(77);
  std::vector<int> v(50);
  std::iota(v.begin(), v.end(), 0);
  std::vector<int> first_position_count(5, 0);
  for (int round = 0; round < 5000; ++round) {
    std::vector<int> w(5);
    std::iota(w.begin(), w.end(), 0);
    random.shuffle(w.begin(), w.end());
    ++first_position_count[w[0]];
  }
  // 5000 rounds, each element first with p = 1/5: mean 1000, sd 28.
  for (int c : first_position_count) EXPECT_NEAR(c, 1000, 170);
  auto shuffled = v;
  random.shuffle(shuffled.begin(), shuffled.end());
  EXPECT_NE(shuffled, v);
  std::sort(shuffled.begin(), shuffled.end());
  EXPECT_EQ(shuffled, v);
  std::vector<int> empty;
  random.shuffle(empty.begin(), empty.end());  // no draw, no crash
  std::vector<int> one{4};
  random.shuffle(one.begin(), one.end());
  EXPECT_EQ(one, std::vector<int>{4});
}

}  // namespace
}  // namespace mp::core
