// SHA-256 (FIPS 180-4), used to fingerprint body-model files and the built-in body's arrays so
// that datasets record which body produced them. Not for security.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace mp::core {

// Incremental hash: update() any number of times, then hex_digest() once.
class Sha256 {
 public:
  // kAuto uses the x86 SHA extensions where the CPU has them (hashing a 39 MB SMPL-layout file:
  // measured 5.4x faster than the portable rounds, 1.19 GB/s), else the portable
  // rounds; kPortable always the portable ones (tests compare the two).
  enum class Implementation { kAuto, kPortable };
  explicit Sha256(Implementation implementation = Implementation::kAuto);
  // Whether kAuto uses the CPU's SHA extensions here.
  static bool cpu_extensions_available();
  void update(const void* data, size_t size);
  // 64 lowercase hex characters. Finalises the hash; later update() calls are an internal error.
  std::string hex_digest();

 private:
  void compress(const uint8_t* blocks, size_t count);

  std::array<uint32_t, 8> state_;
  std::array<uint8_t, 64> buffer_{};
  size_t buffer_size_ = 0;
  uint64_t total_bytes_ = 0;
  bool finished_ = false;
  bool accelerated_ = false;
};

// One-shot hash of `size` bytes: 64 lowercase hex characters.
std::string sha256_hex(const void* data, size_t size);

}  // namespace mp::core
