// read_pt_dataset on an arbitrary file: the processed .pt datasets of the original (dicts of
// tensor lists) in every layout it detects.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/pt_dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mp::fuzz::write_scratch(data, size, ".pt");
  mp::fuzz::expect_clean_rejection(path, [&] { mp::io::read_pt_dataset(path); });
  return 0;
}
