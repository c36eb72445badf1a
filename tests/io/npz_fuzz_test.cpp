// Corrupt npz and npy input must read correctly or throw mp::Error: never crash, hang or
// return wrong data silently. Truncations at every length and byte flips at fixed-seed positions.
#include <ATen/ops/arange.h>
#include <gtest/gtest.h>

#include <exception>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/random.h"
#include "io/npy.h"
#include "io/npz.h"

namespace mp::io {
namespace {

struct Outcome {
  int ok = 0, rejected = 0;
};

std::vector<uint8_t> build_npz(const std::string& path, bool compress) {
  {
    NpzWriter writer(path, compress);
    writer.add("poses", at::arange(12, at::kDouble).reshape({3, 4}));
    writer.add("ids", at::arange(-2, 3, at::kLong));
    writer.add("mask", at::arange(3, at::kLong).remainder(2).to(at::kBool));
    writer.add_string("gender", "female");
    writer.add_string("label", "abc", true);
    writer.close();
  }
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::map<std::string, NpyArray> read_all(const std::string& path) {
  const NpzReader reader(path);
  std::map<std::string, NpyArray> arrays;
  for (const std::string& key : reader.keys()) {
    NpyArray array = reader.read(key);
    // Exercise the conversions too: they must not crash on whatever parsed.
    if (array.dtype == DType::kUnicode || array.dtype == DType::kBytes) {
      array.to_strings();
    } else {
      array.to_tensor();
    }
    arrays.emplace(key, std::move(array));
  }
  return arrays;
}

// Reads `bytes` as an npz; on success every key it shares with `original` must hold the same
// array (a flipped name may add a key, never change data: libzip checks each member's CRC).
void check_case(const std::vector<uint8_t>& bytes, const std::map<std::string, NpyArray>& original,
                const std::string& path, Outcome& outcome, const std::string& label) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  try {
    for (const auto& [key, array] : read_all(path)) {
      const auto it = original.find(key);
      if (it == original.end()) continue;
      EXPECT_EQ(array.dtype, it->second.dtype) << label << " " << key;
      EXPECT_EQ(array.shape, it->second.shape) << label << " " << key;
      EXPECT_EQ(array.data, it->second.data) << label << " " << key;
    }
    ++outcome.ok;
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput) << label << ": " << e.what();
    ++outcome.rejected;
  } catch (const std::exception& e) {
    ADD_FAILURE() << label << ": not an mp::Error: " << e.what();
  }
}

TEST(NpzFuzz, TruncatedArchivesAreRejected) {
  for (bool compress : {false, true}) {
    const std::string path = testing::TempDir() + "/fuzz_truncate_source.npz";
    const std::vector<uint8_t> valid = build_npz(path, compress);
    const auto original = read_all(path);
    ASSERT_EQ(original.size(), 5u);
    Outcome outcome;
    const std::string case_path = testing::TempDir() + "/fuzz_truncated.npz";
    for (size_t n = 0; n < valid.size(); n += compress ? 1 : 3) {
      check_case({valid.begin(), valid.begin() + n}, original, case_path, outcome,
                 "truncated at " + std::to_string(n));
    }
    // Without its end-of-central-directory record no prefix is a zip file.
    EXPECT_EQ(outcome.ok, 0);
    EXPECT_GT(outcome.rejected, 200);
  }
}

TEST(NpzFuzz, FlippedBytesReadCorrectlyOrThrow) {
  core::Random random(20240613);
  for (bool compress : {false, true}) {
    const std::string path = testing::TempDir() + "/fuzz_flip_source.npz";
    const std::vector<uint8_t> valid = build_npz(path, compress);
    const auto original = read_all(path);
    Outcome outcome;
    const std::string case_path = testing::TempDir() + "/fuzz_flipped.npz";
    for (int i = 0; i < 200; ++i) {
      std::vector<uint8_t> bytes = valid;
      const size_t at = random.uniform_index(valid.size());
      const int flips = 1 + i % 3;  // 1-3 corrupted bytes near each other
      for (int k = 0; k < flips && at + k < bytes.size(); ++k)
        bytes[at + k] ^= static_cast<uint8_t>(1 + random.uniform_index(255));
      check_case(bytes, original, case_path, outcome, "flip at " + std::to_string(at));
    }
    EXPECT_GT(outcome.rejected, 50) << "compress " << compress;
    EXPECT_EQ(outcome.ok + outcome.rejected, 200);
  }
}

TEST(NpyFuzz, FlippedHeaderAndDataBytesParseOrThrow) {
  const std::vector<uint8_t> valid = encode_npy(at::arange(24, at::kFloat).reshape({2, 3, 4}));
  core::Random random(7);
  int parsed = 0;
  for (int i = 0; i < 300; ++i) {
    std::vector<uint8_t> bytes = valid;
    // Positions 0-127: the magic, the header length and the header text.
    const size_t at = random.uniform_index(128);
    bytes[at] = static_cast<uint8_t>(random.uniform_index(256));
    try {
      const NpyArray array = parse_npy(bytes.data(), bytes.size(), "fuzz.npy");
      EXPECT_EQ(static_cast<int64_t>(array.data.size()), array.numel() * array.item_size);
      ++parsed;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kBadInput) << e.what();
    }
  }
  EXPECT_GT(parsed, 0);  // flips in the padding spaces leave a valid header
}

}  // namespace
}  // namespace mp::io
