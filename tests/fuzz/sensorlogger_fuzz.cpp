// Sensor Logger's HTTP/MQTT message bodies (docs/sensor-logger.md) through the adapter: the
// input is split at NUL bytes into successive messages, so the reordering, detection and
// per-device state see sequences, not only single bodies. Bad bodies are counted; the one
// exception allowed is kBadInput for a device that contradicts itself.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_support.h"
#include "live/packet.h"
#include "live/sensorlogger.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  mp::fuzz::expect_clean_rejection("", [&] {
    mp::live::SensorLoggerOptions options;
    options.detect_readings = 4;
    options.detect_max_readings = 16;
    mp::live::SensorLoggerAdapter adapter(options, [](const mp::live::DevicePacket&, double) {});
    adapter.on_message = [](const std::string&) {};
    double t = 0;
    size_t begin = 0;
    while (begin <= input.size()) {
      size_t end = input.find('\0', begin);
      if (end == std::string_view::npos) end = input.size();
      adapter.receive(input.substr(begin, end - begin), t += 0.05);
      adapter.flush(t);
      begin = end + 1;
    }
    adapter.finish();
    adapter.counters().describe();
    adapter.conventions_found();
  });
  return 0;
}
