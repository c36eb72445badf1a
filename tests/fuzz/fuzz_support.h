// What every libFuzzer target shares: the rule that bad input may only end in mp::Error, and a
// scratch file for the readers that take a path (libzip and HDF5 open files, not buffers).
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "core/error.h"

namespace mp::fuzz {

// A path of this process's own (targets may run as parallel jobs), the same for every input.
// /dev/shm when there is one: the targets rewrite it thousands of times a second.
inline std::string scratch_path(const char* suffix = "") {
  static const std::string base = [] {
    const char* dir = std::getenv("TMPDIR");
    std::string d = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : (dir ? dir : "/tmp");
    return d + "/mp_fuzz_" + std::to_string(getpid());
  }();
  return base + suffix;
}

// scratch_path(suffix), rewritten with this input.
inline std::string write_scratch(const uint8_t* data, size_t size, const char* suffix = "") {
  const std::string path = scratch_path(suffix);
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

// Runs `body` on one input. A rejection must be mp::Error of kind kBadInput whose message names
// the input (`where`): anything else (an internal check, a LibTorch or std exception, a message
// that does not say which file) is a finding, reported by aborting so libFuzzer saves the input.
template <typename Body>
void expect_clean_rejection(const std::string& where, Body&& body) {
  try {
    body();
  } catch (const mp::Error& e) {
    const std::string message = e.what();
    if (e.kind() != mp::Error::Kind::kBadInput) {
      std::fprintf(stderr, "fuzz: internal error on bad input: %s\n", e.what());
      std::abort();
    }
    if (!where.empty() && message.find(where) == std::string::npos) {
      std::fprintf(stderr, "fuzz: message does not name %s: %s\n", where.c_str(), e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: exception other than mp::Error: %s\n", e.what());
    std::abort();
  }
}

}  // namespace mp::fuzz
