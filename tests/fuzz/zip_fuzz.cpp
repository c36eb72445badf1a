// The zip reader under .npz, .pth and Sensor Logger recordings: listing and reading every member.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/detail/zip.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mp::fuzz::write_scratch(data, size, ".zip");
  mp::fuzz::expect_clean_rejection(path, [&] {
    const mp::io::detail::ZipReader zip(path);
    for (const std::string& name : zip.names()) {
      zip.contains(name);
      zip.read(name);
    }
  });
  return 0;
}
