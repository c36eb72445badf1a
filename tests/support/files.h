// Test support shared by the library tests: the source tree and a scratch folder per test.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace mp::testing {

// The source tree: $MP_SOURCE_DIR (ctest sets it) or else the tree this test was built from, so a
// test binary run by hand finds configs/, web/ and scripts/ too. The product's own lookup of the
// files it reads at run time is core::find_resource.
inline std::string source_dir() {
  const char* env = std::getenv("MP_SOURCE_DIR");
  return env != nullptr && *env != '\0' ? env : MP_SOURCE_DIR_FALLBACK;
}

// <test temp dir>/<prefix>_<test name>, emptied and created: each test of a suite starts from an
// empty folder of its own, and what it wrote stays there for a look after a failure.
inline std::string fresh_test_dir(const std::string& prefix) {
  const std::string dir = ::testing::TempDir() + "/" + prefix + "_" +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace mp::testing
