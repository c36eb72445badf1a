// load_calibration on an arbitrary file (JSON written by `mobileposer live --calibrate`, or edited
// by hand): the JSON parser and every field check.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "live/calibration.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mp::fuzz::write_scratch(data, size, ".json");
  mp::fuzz::expect_clean_rejection(path, [&] { mp::live::load_calibration(path); });
  return 0;
}
