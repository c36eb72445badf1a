// The project's one seeded random number generator: SplitMix64 plus samplers written out here
// (uniform integer, uniform real, normal, Fisher–Yates shuffle). std::shuffle and the std::
// distributions are not specified bit for bit and differ between standard libraries, so `--seed`
// gives the same draws on every compiler only through this class. Tensor noise uses LibTorch's
// generator instead.
#pragma once

#include <cstdint>
#include <iterator>
#include <utility>

namespace mp::core {

class Random {
 public:
  explicit Random(uint64_t seed) : state_(seed) {}

  // SplitMix64 (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number generators",
  // OOPSLA): every 64-bit seed is a good one, and the output is fixed by the three constants.
  uint64_t next();

  // Uniform in [0, n), unbiased: draws below 2^64 mod n are rejected (the method of OpenBSD's
  // arc4random_uniform). n > 0.
  uint64_t uniform_index(uint64_t n);
  // Uniform in [0, 1) from the top 53 bits of one draw: a multiple of 2^-53.
  double uniform();
  // lo + (hi - lo)·uniform(), one draw.
  double uniform(double lo, double hi);
  // -1 or +1 with equal probability, one draw.
  double sign();
  // true with probability p, one draw.
  bool chance(double p);
  // Standard normal by Marsaglia's polar method (Marsaglia & Bray 1964): pairs of uniform(-1, 1)
  // draws inside the unit disc give two independent values; the second is returned by the next
  // call. Only the draws are portable bit for bit: std::log may differ in the last bit between C
  // libraries (std::sqrt may not).
  double normal();
  // mean + sigma·normal().
  double normal(double mean, double sigma);

  // Fisher–Yates (Durstenfeld 1964): for i = n-1 .. 1 swap element i with uniform_index(i + 1).
  template <typename RandomIt>
  void shuffle(RandomIt first, RandomIt last) {
    const auto n = static_cast<uint64_t>(std::distance(first, last));
    for (uint64_t i = n; i > 1; --i) {
      const uint64_t j = uniform_index(i);
      using std::swap;
      swap(first[static_cast<std::ptrdiff_t>(i - 1)], first[static_cast<std::ptrdiff_t>(j)]);
    }
  }

 private:
  uint64_t state_;
  bool has_spare_normal_ = false;
  double spare_normal_ = 0;
};

}  // namespace mp::core
