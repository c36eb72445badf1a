// The TOML config reader and its typed getters on arbitrary text, then `--set` assignments: the
// first line of the input is parsed as one assignment, the rest as the file. Whatever parsed must
// write back to TOML that parses again.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/config.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const size_t newline = input.find('\n');
  const std::string assignment = input.substr(0, newline);
  const std::string text = newline == std::string::npos ? "" : input.substr(newline + 1);
  mp::fuzz::expect_clean_rejection("fuzz.toml", [&] {
    mp::core::Config config = mp::core::Config::parse(text, "fuzz.toml");
    for (const auto& entry : config.entries()) {
      const std::string& key = entry.first;
      mp::fuzz::expect_clean_rejection("fuzz.toml", [&] { config.get_double(key, 0); });
      mp::fuzz::expect_clean_rejection("fuzz.toml", [&] { config.get_int(key, 0); });
      mp::fuzz::expect_clean_rejection("fuzz.toml", [&] { config.get_bool(key, false); });
      mp::fuzz::expect_clean_rejection("fuzz.toml", [&] { config.get_string(key, ""); });
      mp::fuzz::expect_clean_rejection("fuzz.toml", [&] { config.get_int_list(key, {}); });
      mp::fuzz::expect_clean_rejection("fuzz.toml", [&] { config.get_double_list(key, {}); });
      mp::fuzz::expect_clean_rejection("fuzz.toml", [&] { config.get_string_list(key, {}); });
    }
    // What we write for a sidecar must read back (as `train --resume` does).
    mp::core::Config::parse(config.to_toml(), "fuzz.toml");
  });
  mp::fuzz::expect_clean_rejection("", [&] {
    mp::core::Config config;
    config.set(assignment);
  });
  return 0;
}
