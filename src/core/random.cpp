// SplitMix64 and the samplers of random.h.
#include "core/random.h"

#include <cmath>

#include "core/error.h"

namespace mp::core {

uint64_t Random::next() {
  uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

uint64_t Random::uniform_index(uint64_t n) {
  MP_CHECK(n > 0, "Random::uniform_index: n must be > 0");
  // 2^64 mod n, computed in 64 bits: the draws below it would make small results more likely.
  const uint64_t threshold = (0 - n) % n;
  for (;;) {
    const uint64_t r = next();
    if (r >= threshold) return r % n;
  }
}

double Random::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

double Random::uniform(double lo, double hi) {
  // The generated motions were pinned with this expression; keep its order of operations.
  return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53;
}

double Random::sign() { return uniform(0, 1) < 0.5 ? -1.0 : 1.0; }

bool Random::chance(double p) { return uniform(0, 1) < p; }

double Random::normal() {
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  double u = 0, v = 0, s = 0;
  do {
    u = uniform(-1, 1);
    v = uniform(-1, 1);
    s = u * u + v * v;
  } while (s >= 1 || s == 0);
  const double scale = std::sqrt(-2 * std::log(s) / s);
  spare_normal_ = v * scale;
  has_spare_normal_ = true;
  return u * scale;
}

double Random::normal(double mean, double sigma) { return mean + sigma * normal(); }

}  // namespace mp::core
