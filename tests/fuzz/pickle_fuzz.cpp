// The pickle virtual machine (data.pkl of torch.save zips) on arbitrary bytes, and describe() of
// every value it built.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/detail/pickle.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mp::fuzz::expect_clean_rejection("", [&] {
    const mp::io::detail::PickleGraph graph = mp::io::detail::unpickle(data, size);
    for (size_t i = 0; i < graph.values.size(); ++i) {
      mp::io::detail::describe(graph, static_cast<mp::io::detail::PickleRef>(i));
    }
  });
  return 0;
}
