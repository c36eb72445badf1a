// SHA-256 against the FIPS 180-4 example vectors (NIST CSRC "Examples with intermediate values").
#include "core/sha256.h"

#include <gtest/gtest.h>

#include <string>
#include <utility>

#include "core/error.h"

namespace mp::core {
namespace {

std::string hash_of(const std::string& text) { return sha256_hex(text.data(), text.size()); }

TEST(Sha256, MatchesFipsVectorForAbc) {
  EXPECT_EQ(hash_of("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Sha256, MatchesFipsVectorForEmptyMessage) {
  EXPECT_EQ(hash_of(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(Sha256, MatchesFipsVectorFor448BitMessage) {
  // 56 bytes: the padding needs a second block.
  EXPECT_EQ(hash_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(Sha256, MatchesFipsVectorForOneMillionA) {
  const std::string block(1000, 'a');
  Sha256 hash;
  for (int i = 0; i < 1000; ++i) hash.update(block.data(), block.size());
  EXPECT_EQ(hash.hex_digest(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, GivesTheSameDigestForAnySplitOfTheInput) {
  const std::string text =
      "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq0123456789abcdefgh";
  const std::string whole = hash_of(text);
  for (size_t split = 0; split <= text.size(); split += 7) {
    Sha256 hash;
    hash.update(text.data(), split);
    hash.update(text.data() + split, text.size() - split);
    EXPECT_EQ(hash.hex_digest(), whole) << "split at " << split;
  }
}

TEST(Sha256, PortableRoundsMatchTheFipsVectorsToo) {
  for (const auto& [text, digest] :
       {std::pair<std::string, std::string>{
            "abc", "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"},
        {std::string(1000000, 'a'),
         "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0"}}) {
    Sha256 hash(Sha256::Implementation::kPortable);
    hash.update(text.data(), text.size());
    EXPECT_EQ(hash.hex_digest(), digest) << text.size() << " bytes";
  }
}

TEST(Sha256, CpuExtensionsAgreeWithThePortableRoundsOnEveryLength) {
  if (!Sha256::cpu_extensions_available()) GTEST_SKIP() << "no SHA extensions on this CPU";
  std::string data(70000, '\0');
  uint32_t x = 12345;
  for (auto& c : data) {
    x = x * 1664525u + 1013904223u;  // any bytes, all 256 values
    c = static_cast<char>(x >> 24);
  }
  for (size_t size : {0, 1, 55, 56, 63, 64, 65, 127, 128, 129, 1000, 4096, 65599, 70000}) {
    Sha256 fast, portable(Sha256::Implementation::kPortable);
    fast.update(data.data(), size);
    portable.update(data.data(), size);
    EXPECT_EQ(fast.hex_digest(), portable.hex_digest()) << size << " bytes";
  }
}

TEST(Sha256, RejectsUpdateAfterDigest) {
  Sha256 hash;
  (void)hash.hex_digest();
  EXPECT_THROW(hash.update("a", 1), mp::Error);
}

}  // namespace
}  // namespace mp::core
