// parse_npy on arbitrary bytes, then every conversion the readers use on what parsed.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mp::fuzz::expect_clean_rejection("input.npy", [&] {
    const mp::io::NpyArray array = mp::io::parse_npy(data, size, "input.npy");
    if (array.dtype == mp::io::DType::kUnicode || array.dtype == mp::io::DType::kBytes) {
      array.to_strings();
      if (array.numel() == 1) array.to_string();
    } else {
      array.to_tensor();
      array.to_float();
      array.to_tensor(at::kLong);
      if (array.numel() == 1) array.scalar();
    }
  });
  return 0;
}
