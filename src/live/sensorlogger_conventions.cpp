// Sensor Logger's conventions and the adapter's options: names, parsing of --conventions and
// --sites, the documented conventions per platform and device kind, descriptions for the user
// (docs/sensor-logger.md).
#include "live/sensorlogger.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include "core/error.h"

namespace mp::live {

const char* sl_kind_name(SlKind kind) {
  switch (kind) {
    case SlKind::kPhone:
      return "phone";
    case SlKind::kWatch:
      return "watch";
    case SlKind::kHeadphone:
      return "headphone";
  }
  return "?";
}

SlConventionMode parse_conventions(const std::string& text) {
  if (text.empty() || text == "detect") return SlConventionMode::kDetect;
  if (text == "ios") return SlConventionMode::kIos;
  if (text == "android") return SlConventionMode::kAndroid;
  if (text == "standardised" || text == "standardized") return SlConventionMode::kStandardised;
  throw Error::bad_input("--conventions " + text +
                         ": expected detect, ios, android or standardised");
}

std::string SlConventions::describe() const {
  auto unit = [](double u) { return u == 1 ? std::string("m/s²") : std::string("g"); };
  std::string s = std::string(ios_axes ? "iOS axes" : "Android axes") + ", acceleration in " +
                  unit(acc_unit) + ", gravity in " + unit(gravity_unit) + ", quaternion " +
                  (world_to_device ? "world→device" : "device→world");
  if (rate_hz > 0) {
    char line[64];
    std::snprintf(line, sizeof line, ", %.0f Hz (jitter %.1f ms)", rate_hz, jitter_ms);
    s += line;
  }
  if (!detected) s += " (from --conventions)";
  return s;
}

SlConventions documented_conventions(SlConventionMode mode, SlKind kind) {
  SlConventions c;
  if (mode == SlConventionMode::kAndroid) return c;
  if (mode == SlConventionMode::kStandardised) {
    // Standardisation conforms iOS to Android's axes and m/s², and flips iOS quaternions.
    c.world_to_device = true;
    return c;
  }
  c.ios_axes = true;  // iOS default (also the base of kDetect)
  if (kind == SlKind::kWatch) c.acc_unit = c.gravity_unit = kSlStandardGravity;
  if (kind == SlKind::kHeadphone) c.acc_unit = kSlStandardGravity;  // gravity stays m/s² (UNITS.md)
  return c;
}

SlSites parse_sites(const std::string& text) {
  SlSites sites;
  auto site = [&](const std::string& name, const std::string& entry) {
    if (name == "lw") return Device::kLeftWatch;
    if (name == "rw") return Device::kRightWatch;
    if (name == "lp") return Device::kLeftPhone;
    if (name == "rp") return Device::kRightPhone;
    if (name == "h") return Device::kLeftHeadphone;
    throw Error::bad_input("--sites " + text + ": " + entry + ": site " + name +
                           " is not one of lw, rw, lp, rp, h");
  };
  size_t start = 0;
  while (start <= text.size() && !text.empty()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string entry = text.substr(start, comma - start);
    const size_t eq = entry.find('=');
    MP_CHECK_INPUT(eq != std::string::npos && eq > 0 && eq + 1 < entry.size(),
                   "--sites " + text + ": " + entry + ": expected NAME=SITE");
    const std::string key = entry.substr(0, eq);
    const Device d = site(entry.substr(eq + 1), entry);
    if (key == "phone") {
      sites.by_kind[0] = d;
    } else if (key == "watch") {
      sites.by_kind[1] = d;
    } else if (key == "headphone") {
      sites.by_kind[2] = d;
    } else {
      sites.phone_by_id[key] = d;  // a deviceId
    }
    start = comma + 1;
  }
  return sites;
}

std::string SlCounters::describe() const {
  char line[512];
  std::snprintf(line, sizeof line,
                "%lld messages, %lld readings (%lld used, %lld other sensors); dropped: malformed "
                "%lld, unknown reading %lld, bad value %lld, oversized %lld, duplicate %lld, late "
                "%lld, other session %lld, unmapped device %lld; %lld reordered, %lld gaps skipped",
                static_cast<long long>(messages), static_cast<long long>(readings),
                static_cast<long long>(used), static_cast<long long>(other_sensors),
                static_cast<long long>(malformed), static_cast<long long>(unknown_reading),
                static_cast<long long>(bad_value), static_cast<long long>(oversized),
                static_cast<long long>(duplicates), static_cast<long long>(late),
                static_cast<long long>(other_session), static_cast<long long>(unmapped),
                static_cast<long long>(reordered), static_cast<long long>(gaps_skipped));
  return line;
}

}  // namespace mp::live
