// An .npz file from arbitrary bytes: the zip layer, member lookup and every member's array.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/npz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mp::fuzz::write_scratch(data, size, ".npz");
  mp::fuzz::expect_clean_rejection(path, [&] {
    const mp::io::NpzReader reader(path);
    for (const std::string& key : reader.keys()) {
      const mp::io::NpyArray array = reader.read(key);
      if (array.dtype == mp::io::DType::kUnicode || array.dtype == mp::io::DType::kBytes) {
        array.to_strings();
      } else {
        reader.float_tensor(key);
      }
    }
    reader.has("missing");
  });
  return 0;
}
