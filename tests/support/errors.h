// Test support shared by the library tests: the message of an expected kBadInput error, and the
// bad-input rule for a run of the CLI.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/error.h"
#include "support/cli.h"

namespace mp::testing {

// The message of the mp::Error that `f` must throw; the error must be kBadInput. Either failing
// fails the calling test ("" when nothing was thrown).
inline std::string bad_input_message(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

// The bad-input rule (docs/style.md §5, §8) for one run of the CLI: exit 2; stderr exactly one
// line, starting "error: " and containing `fragment`; none of `outputs` (files or folders) nor
// their
// `.tmp` left behind.
inline void expect_bad_input(const CommandResult& r, const std::string& fragment,
                             const std::vector<std::string>& outputs = {}) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << "expected \"" << fragment << "\" in\n"
                                                     << r.err;
  for (const auto& path : outputs) {
    EXPECT_FALSE(std::filesystem::exists(path)) << path << " left behind\n" << r.err;
    EXPECT_FALSE(std::filesystem::exists(path + ".tmp")) << path << ".tmp left behind\n" << r.err;
  }
}

}  // namespace mp::testing
