// Test support shared by the library tests: the message of an expected kBadInput error.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "core/error.h"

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

}  // namespace mp::testing
