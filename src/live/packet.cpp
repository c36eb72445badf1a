// Parsing and formatting of the app's UDP packets (docs/method.md §11.1).
#include "live/packet.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace mp::live {

namespace {

constexpr std::array<const char*, kNumDevices> kNames = {
    "left_phone", "left_watch", "left_headphone", "right_phone", "right_watch", "right_headphone"};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

ParseResult fault(Fault f) {
  ParseResult r;
  r.fault = f;
  return r;
}

}  // namespace

const char* device_name(Device device) { return kNames[static_cast<int>(device)]; }

std::optional<Device> device_from_name(std::string_view name) {
  for (int i = 0; i < kNumDevices; ++i) {
    if (name == kNames[i]) return static_cast<Device>(i);
  }
  return std::nullopt;
}

const char* device_side(Device device) { return static_cast<int>(device) < 3 ? "left" : "right"; }

const char* device_type(Device device) {
  static constexpr std::array<const char*, 3> kTypes = {"phone", "watch", "headphone"};
  return kTypes[static_cast<int>(device) % 3];
}

const char* fault_name(Fault f) {
  static constexpr std::array<const char*, kNumFaults> kFaultNames = {
      "malformed",      "truncated", "oversized", "not_utf8",
      "unknown_device", "bad_value", "time_back", "overflow"};
  return kFaultNames[static_cast<int>(f)];
}

bool is_valid_utf8(std::string_view bytes) {
  size_t i = 0;
  while (i < bytes.size()) {
    const auto c = static_cast<unsigned char>(bytes[i]);
    int extra = 0;
    uint32_t code = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      extra = 1;
      code = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2;
      code = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      extra = 3;
      code = c & 0x07;
    } else {
      return false;
    }
    if (i + extra >= bytes.size()) return false;
    for (int k = 1; k <= extra; ++k) {
      const auto cc = static_cast<unsigned char>(bytes[i + k]);
      if ((cc & 0xC0) != 0x80) return false;
      code = (code << 6) | (cc & 0x3F);
    }
    // Overlong forms, UTF-16 surrogates and code points past U+10FFFF are invalid (RFC 3629).
    static constexpr uint32_t kMin[4] = {0, 0x80, 0x800, 0x10000};
    if (code < kMin[extra] || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return false;
    i += extra + 1;
  }
  return true;
}

ParseResult parse_packet(std::string_view bytes, size_t size) {
  if (size > kMaxPacketBytes || bytes.size() > kMaxPacketBytes) return fault(Fault::kOversized);
  if (!is_valid_utf8(bytes)) return fault(Fault::kNotUtf8);
  const auto text = trim(bytes);
  if (text == "stop") {
    ParseResult r;
    r.stop = true;
    return r;
  }
  const auto semicolon = text.find(';');
  const auto colon = text.find(':');
  if (semicolon == std::string_view::npos || colon == std::string_view::npos || colon < semicolon) {
    return fault(Fault::kMalformed);
  }
  const auto side = lower(trim(text.substr(0, semicolon)));
  const auto type = lower(trim(text.substr(semicolon + 1, colon - semicolon - 1)));
  const auto device = device_from_name(side + "_" + type);
  if (!device) return fault(Fault::kUnknownDevice);

  std::vector<double> values;
  const std::string numbers(text.substr(colon + 1));
  const char* p = numbers.c_str();
  const char* end = p + numbers.size();
  while (p < end) {
    while (p < end && is_space(*p)) ++p;
    if (p == end) break;
    char* after = nullptr;
    const double v = std::strtod(p, &after);
    if (after == p || (after < end && !is_space(*after))) return fault(Fault::kMalformed);
    values.push_back(v);
    if (values.size() > 12) return fault(Fault::kMalformed);
    p = after;
  }
  if (values.size() < 9) return fault(Fault::kTruncated);
  if (values.size() != 9 && values.size() != 12) return fault(Fault::kMalformed);
  for (double v : values) {
    if (!std::isfinite(v)) return fault(Fault::kBadValue);
  }
  DevicePacket packet;
  packet.device = *device;
  packet.unix_s = values[0];
  packet.sensor_s = values[1];
  for (int k = 0; k < 3; ++k) packet.acc_g[k] = values[2 + k];
  for (int k = 0; k < 4; ++k) packet.quat_xyzw[k] = values[5 + k];
  const double norm2 =
      packet.quat_xyzw[0] * packet.quat_xyzw[0] + packet.quat_xyzw[1] * packet.quat_xyzw[1] +
      packet.quat_xyzw[2] * packet.quat_xyzw[2] + packet.quat_xyzw[3] * packet.quat_xyzw[3];
  if (!(norm2 > 1e-12)) return fault(Fault::kBadValue);
  if (values.size() == 12) {
    packet.has_euler = true;
    for (int k = 0; k < 3; ++k) packet.euler_rad[k] = values[9 + k];
  }
  ParseResult r;
  r.packet = packet;
  return r;
}

std::string format_packet(const DevicePacket& packet) {
  std::string out =
      std::string(device_side(packet.device)) + ";" + device_type(packet.device) + ":";
  // %f of a double takes up to 309 digits before the point: a 64-byte buffer cut the text of a
  // parsed packet with an absurd timestamp, and it no longer parsed back (found by fuzzing).
  char buffer[2 * 330];
  std::snprintf(buffer, sizeof buffer, "%.6f %.6f", packet.unix_s, packet.sensor_s);
  out += buffer;
  auto add = [&](double v) {
    std::snprintf(buffer, sizeof buffer, " %.9g", v);
    out += buffer;
  };
  for (double v : packet.acc_g) add(v);
  for (double v : packet.quat_xyzw) add(v);
  if (packet.has_euler) {
    for (double v : packet.euler_rad) add(v);
  }
  return out;
}

}  // namespace mp::live
