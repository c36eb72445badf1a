// The app's UDP datagram parser (docs/method.md §11): every datagram is a sample, `stop` or one
// counted fault, and a sample it accepts survives format_packet and a second parse.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "live/packet.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const mp::live::ParseResult result = mp::live::parse_packet(bytes);
  const int outcomes =
      int(result.packet.has_value()) + int(result.fault.has_value()) + int(result.stop);
  if (outcomes != 1) {
    std::fprintf(stderr, "fuzz: %d outcomes for one datagram\n", outcomes);
    std::abort();
  }
  if (result.packet) {
    const std::string text = mp::live::format_packet(*result.packet);
    const mp::live::ParseResult again = mp::live::parse_packet(text);
    if (!again.packet || again.packet->device != result.packet->device) {
      std::fprintf(stderr, "fuzz: format_packet's text does not parse back: %s\n", text.c_str());
      std::abort();
    }
  }
  return 0;
}
