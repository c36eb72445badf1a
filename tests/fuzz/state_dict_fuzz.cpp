// load_state_dict on an arbitrary file: torch.save zips (ours, Python's, Lightning checkpoints),
// .npz weights and whatever else arrives as a .pth.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/state_dict.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mp::fuzz::write_scratch(data, size, ".pth");
  mp::fuzz::expect_clean_rejection(path, [&] { mp::io::load_state_dict(path); });
  return 0;
}
