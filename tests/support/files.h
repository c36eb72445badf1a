// Test support shared by the library tests: a scratch folder per test.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace mp::testing_support {

// <test temp dir>/<prefix>_<test name>, emptied and created: each test of a suite starts from an
// empty folder of its own, and what it wrote stays there for a look after a failure.
inline std::string fresh_test_dir(const std::string& prefix) {
  const std::string dir = ::testing::TempDir() + "/" + prefix + "_" +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace mp::testing_support
