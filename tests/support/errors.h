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

// The bad-input rule (docs/style.md §5, §8) for one run of the CLI: exit 2; exactly one stderr
// line starting "error: ", the last one, containing `fragment` (notes and warnings printed before
// the input was found wrong may precede it); none of `outputs` (files or folders) nor their `.tmp`
// left behind.
inline void expect_bad_input(const CommandResult& r, const std::string& fragment,
                             const std::vector<std::string>& outputs = {}) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  std::vector<std::string> lines;
  for (size_t start = 0; start < r.err.size();) {
    const size_t end = std::min(r.err.find('\n', start), r.err.size());
    lines.push_back(r.err.substr(start, end - start));
    start = end + 1;
  }
  const auto errors = std::count_if(lines.begin(), lines.end(), [](const std::string& line) {
    return line.rfind("error: ", 0) == 0;
  });
  EXPECT_EQ(errors, 1) << r.err;
  ASSERT_FALSE(lines.empty()) << "nothing on stderr";
  EXPECT_EQ(lines.back().rfind("error: ", 0), 0u) << "the error is not the last line:\n" << r.err;
  EXPECT_NE(lines.back().find(fragment.substr(0, fragment.find_last_not_of('\n') + 1)),
            std::string::npos)
      << "expected \"" << fragment << "\" in the error line of\n"
      << r.err;
  EXPECT_EQ(r.err.back(), '\n') << r.err;
  for (const auto& path : outputs) {
    EXPECT_FALSE(std::filesystem::exists(path)) << path << " left behind\n" << r.err;
    EXPECT_FALSE(std::filesystem::exists(path + ".tmp")) << path << ".tmp left behind\n" << r.err;
  }
}

}  // namespace mp::testing
