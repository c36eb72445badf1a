// Sensor Logger messages → app packets, with per-device convention detection
// (docs/sensor-logger.md; the app's schema and conventions: its PUSHING.md, COORDINATES.md,
// UNITS.md, CROSSPLATFORM.md). Option parsing and descriptions: sensorlogger_conventions.cpp;
// the inverse (packets as messages): sensorlogger_messages.cpp.
#include "live/sensorlogger.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <set>

#include "core/error.h"
#include "core/json.h"
#include "core/log.h"
#include "live/device_stream.h"

namespace mp::live {

namespace {

// Every reading name the app documents; others are counted as unknown.
const std::set<std::string>& known_sensors() {
  static const std::set<std::string> names = {"accelerometer",
                                              "gravity",
                                              "orientation",
                                              "wrist motion",
                                              "headphone",
                                              "gyroscope",
                                              "magnetometer",
                                              "accelerometeruncalibrated",
                                              "gyroscopeuncalibrated",
                                              "magnetometeruncalibrated",
                                              "totalacceleration",
                                              "microphone",
                                              "location",
                                              "barometer",
                                              "brightness",
                                              "network",
                                              "battery",
                                              "batterytemp",
                                              "bluetooth",
                                              "bluetoothmetadata",
                                              "pedometer",
                                              "annotation",
                                              "heartrate",
                                              "compass",
                                              "light",
                                              "wifi",
                                              "camera",
                                              "activity",
                                              "watchlocation",
                                              "watchbarometer",
                                              "watchmagnetometer",
                                              "watchcompass",
                                              "watchmicrophone",
                                              "gameorientation",
                                              "geomagneticorientation"};
  return names;
}

std::string device_label(SlKind kind, const std::string& device_id) {
  return std::string(sl_kind_name(kind)) + " (deviceId " + (device_id.empty() ? "?" : device_id) +
         ")";
}

// A finite number from a JSON member: numbers, or the numeric strings of the app's JSON export.
std::optional<double> number_of(const core::Json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end()) return std::nullopt;
  double v = 0;
  if (it->is_number()) {
    v = it->get<double>();
  } else if (it->is_string()) {
    const auto& s = it->get_ref<const std::string&>();
    char* end = nullptr;
    v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size()) return std::nullopt;
  } else {
    return std::nullopt;
  }
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

// ns since the epoch, in [0, 2^62) (until the year 2116): differences of two such times cannot
// overflow, which a time of -2^63 made them do (found by fuzzing under UBSan).
std::optional<int64_t> time_of(const core::Json& reading) {
  constexpr int64_t kMaxTimeNs = int64_t{1} << 62;
  const auto it = reading.find("time");
  if (it == reading.end()) return std::nullopt;
  if (it->is_number_unsigned()) {
    const auto t = it->get<uint64_t>();
    if (t >= static_cast<uint64_t>(kMaxTimeNs)) return std::nullopt;
    return static_cast<int64_t>(t);
  }
  if (it->is_number_integer()) {
    const auto t = it->get<int64_t>();
    if (t < 0 || t >= kMaxTimeNs) return std::nullopt;
    return t;
  }
  const auto v = number_of(reading, "time");
  if (!v || !(*v >= 0 && *v < static_cast<double>(kMaxTimeNs))) return std::nullopt;
  return static_cast<int64_t>(std::llround(*v));
}

std::optional<Eigen::Vector3d> xyz(const core::Json& values, const char* x, const char* y,
                                   const char* z) {
  const auto a = number_of(values, x), b = number_of(values, y), c = number_of(values, z);
  if (!a || !b || !c) return std::nullopt;
  return Eigen::Vector3d(*a, *b, *c);
}

std::optional<Eigen::Quaterniond> quat(const core::Json& values, const char* w, const char* x,
                                       const char* y, const char* z) {
  const auto qw = number_of(values, w), qx = number_of(values, x), qy = number_of(values, y),
             qz = number_of(values, z);
  if (!qw || !qx || !qy || !qz) return std::nullopt;
  Eigen::Quaterniond q(*qw, *qx, *qy, *qz);
  if (!(q.norm() > 1e-6)) return std::nullopt;
  return q.normalized();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

// One parsed message.
struct SlMessage {
  std::optional<int64_t> id;
  std::string session, device;
  core::Json payload;
};

// One pose reading of a device, in the app's units and axes (before conventions).
struct SlFrame {
  int64_t t_ns = 0;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero(), grav = Eigen::Vector3d::Zero();
  bool has_grav = false;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  double receive_s = 0;
};

struct SensorLoggerAdapter::Track {
  SlKind kind = SlKind::kPhone;
  Device device = Device::kRightPhone;
  bool owns = false, warned = false;
  std::optional<SlConventions> conventions;
  std::vector<SlFrame> pending;  // held until the conventions are decided
  // The phone's separate sensors: the latest of each, joined at each orientation reading.
  std::optional<Eigen::Vector3d> acc, grav;
  std::optional<int64_t> first_ns;
  bool seen_orientation = false, seen_acc = false, seen_grav = false;
};

struct SensorLoggerAdapter::Source {
  std::string device_id, session;
  std::optional<int64_t> next_id;
  std::map<int64_t, std::pair<SlMessage, double>> held;
  std::set<int64_t> skipped;
  std::array<Track, 3> tracks;
};

SensorLoggerAdapter::SensorLoggerAdapter(SensorLoggerOptions options, PacketSink sink)
    : options_(std::move(options)), sink_(std::move(sink)) {}

SensorLoggerAdapter::~SensorLoggerAdapter() = default;

void SensorLoggerAdapter::say(const std::string& text) {
  if (on_message) {
    on_message(text);
  } else if (text.rfind("warning: ", 0) == 0) {
    core::log_warning(text.substr(9));
  } else {
    core::log_info(text);
  }
}

std::vector<std::string> SensorLoggerAdapter::conventions_found() const { return found_; }

void SensorLoggerAdapter::skip_gap(Source& source) {
  const int64_t to = source.held.begin()->first;
  // Remembered so that a message arriving after its gap was skipped counts as late; a huge jump
  // (a broken messageId) is not enumerated.
  if (to - *source.next_id <= 4096) {
    for (int64_t id = *source.next_id; id < to; ++id) source.skipped.insert(id);
  }
  ++counters_.gaps_skipped;
  source.next_id = to;
}

void SensorLoggerAdapter::receive(std::string_view body, double receive_s) {
  ++counters_.messages;
  if (body.size() > options_.max_body_bytes) {
    ++counters_.oversized;
    return;
  }
  if (!is_valid_utf8(body)) {
    ++counters_.malformed;
    return;
  }
  SlMessage message;
  try {
    auto json = core::parse_json(std::string(body), "message");
    if (!json.is_object() || !json.contains("payload") || !json["payload"].is_array()) {
      ++counters_.malformed;
      return;
    }
    if (json.contains("messageId")) {
      const auto& id = json["messageId"];
      if (!id.is_number_integer()) {
        ++counters_.malformed;
        return;
      }
      message.id = id.get<int64_t>();
    }
    for (const char* key : {"sessionId", "deviceId"}) {
      if (!json.contains(key)) continue;
      if (!json[key].is_string()) {
        ++counters_.malformed;
        return;
      }
      (std::string(key) == "sessionId" ? message.session : message.device) =
          json[key].get<std::string>();
    }
    message.payload = std::move(json["payload"]);
  } catch (const Error&) {
    ++counters_.malformed;
    return;
  }
  auto& slot = sources_[message.device];
  if (!slot) {
    slot = std::make_unique<Source>();
    slot->device_id = message.device;
    slot->session = message.session;
    for (int k = 0; k < 3; ++k) slot->tracks[k].kind = static_cast<SlKind>(k);
  }
  Source& source = *slot;
  if (message.session != source.session) {  // a second recording of the same device
    ++counters_.other_session;
    return;
  }
  if (!message.id) {
    process_message(source, message, receive_s);
    return;
  }
  const int64_t id = *message.id;
  // A recording's messages count from 0; joining one midway holds the first until the wait or
  // the hold limit skips the gap.
  if (!source.next_id) source.next_id = 0;
  if (id < *source.next_id) {
    ++(source.skipped.count(id) ? counters_.late : counters_.duplicates);
    return;
  }
  if (id > *source.next_id) {
    if (!source.held.emplace(id, std::make_pair(std::move(message), receive_s)).second) {
      ++counters_.duplicates;
    } else {
      ++counters_.reordered;
    }
  } else {
    process_message(source, message, receive_s);
    ++*source.next_id;
  }
  release_held(source);
  while (static_cast<int>(source.held.size()) > options_.reorder_messages) {
    skip_gap(source);
    release_held(source);
  }
}

void SensorLoggerAdapter::release_held(Source& source) {
  while (!source.held.empty() && source.held.begin()->first == *source.next_id) {
    auto node = source.held.extract(source.held.begin());
    process_message(source, node.mapped().first, node.mapped().second);
    ++*source.next_id;
  }
}

void SensorLoggerAdapter::flush(double now_s) {
  for (auto& entry : sources_) {
    Source& source = *entry.second;
    while (!source.held.empty()) {
      double oldest = source.held.begin()->second.second;
      for (const auto& h : source.held) oldest = std::min(oldest, h.second.second);
      if (now_s - oldest < options_.reorder_wait_s) break;
      skip_gap(source);
      release_held(source);
    }
  }
}

namespace {

// One reading sorted into a device's stream: order 0 accelerometer, 1 gravity, 2 a pose reading
// (so at equal times the phone's pose joins the acceleration of the same instant).
struct Item {
  int64_t t_ns = 0;
  int order = 0;
  SlKind kind = SlKind::kPhone;
  SlFrame frame;
};

}  // namespace

void SensorLoggerAdapter::emit(Track& track, const SlFrame& f) {
  const auto& c = *track.conventions;
  const double sign = c.ios_axes ? -1 : 1;
  const Eigen::Vector3d acc_ms2 = sign * c.acc_unit * f.acc;  // accelerating force, m/s²
  const Eigen::Quaterniond q = c.world_to_device ? f.q.conjugate() : f.q;
  if (!base_ns_) base_ns_ = f.t_ns;
  DevicePacket p;
  p.device = track.device;
  p.sensor_s = static_cast<double>(f.t_ns - *base_ns_) * 1e-9;
  p.unix_s = static_cast<double>(*base_ns_) * 1e-9 + p.sensor_s;
  const Eigen::Vector3d acc_g = acc_ms2 / kAccPerG;  // the app packet's convention (packet.h)
  p.acc_g = {acc_g.x(), acc_g.y(), acc_g.z()};
  p.quat_xyzw = {q.x(), q.y(), q.z(), q.w()};
  sink_(p, f.receive_s);
}

bool SensorLoggerAdapter::decide(const Source& source, Track& track, bool forced) {
  const std::string label = device_label(track.kind, source.device_id);
  SlConventions c;
  if (options_.conventions != SlConventionMode::kDetect) {
    c = documented_conventions(options_.conventions, track.kind);
  } else {
    std::vector<double> off_direct, off_reverse, zsign, magnitude;
    for (const auto& f : track.pending) {
      if (!f.has_grav || !(f.grav.norm() > 1e-9)) continue;
      const Eigen::Vector3d g = f.grav.normalized();
      const Eigen::Vector3d direct = f.q * g, reverse = f.q.conjugate() * g;
      off_direct.push_back(1 - std::abs(direct.z()));
      off_reverse.push_back(1 - std::abs(reverse.z()));
      zsign.push_back(direct.z());
      zsign.push_back(reverse.z());
      magnitude.push_back(f.grav.norm());
    }
    const double span =
        track.pending.empty()
            ? 0
            : static_cast<double>(track.pending.back().t_ns - track.pending.front().t_ns) * 1e-9;
    if (magnitude.empty()) {
      if (!forced && span < options_.required_after_s) return false;
      throw Error::bad_input(label +
                             ": no gravity readings; turn on Gravity in Sensor Logger (needed "
                             "to detect its conventions) or give --conventions");
    }
    const double d = std::accumulate(off_direct.begin(), off_direct.end(), 0.0) /
                     static_cast<double>(off_direct.size());
    const double r = std::accumulate(off_reverse.begin(), off_reverse.end(), 0.0) /
                     static_cast<double>(off_reverse.size());
    // 1 − cos: 0.015 is about 10° off vertical.
    if (std::min(d, r) > 0.05) {
      char line[256];
      std::snprintf(line, sizeof line,
                    ": readings contradict each other: gravity rotated by the orientation is "
                    "%.0f° or more off vertical either way; orientation and gravity must come "
                    "from the same device",
                    std::acos(1 - std::min(d, r)) * 180 / 3.14159265358979);
      throw Error::bad_input(label + line);
    }
    const bool decisive = std::max(d, r) > 3 * std::min(d, r) + 0.01;
    if (!decisive && !forced &&
        static_cast<int>(track.pending.size()) < options_.detect_max_readings)
      return false;
    c = documented_conventions(SlConventionMode::kIos, track.kind);
    c.detected = true;
    c.world_to_device = decisive ? r < d : false;
    double z = 0;
    for (size_t i = 0; i < off_direct.size(); ++i) z += zsign[2 * i + (c.world_to_device ? 1 : 0)];
    c.ios_axes = z < 0;  // iOS's gravity points down, Android's up (COORDINATES.md)
    const double g = median(magnitude);
    if (g > 0.5 && g < 1.5) {
      c.gravity_unit = kSlStandardGravity;
    } else if (g > 5 && g < 15) {
      c.gravity_unit = 1;
    } else {
      char line[160];
      std::snprintf(line, sizeof line,
                    ": gravity magnitude %.3g is neither about 1 g nor about 9.8 m/s²", g);
      throw Error::bad_input(label + line);
    }
    // The phone's acceleration is m/s² on both platforms; the watch's shares its gravity's unit;
    // the AirPods' is g unless standardised (UNITS.md), which also turns its axes Android's.
    if (track.kind == SlKind::kPhone) c.acc_unit = 1;
    if (track.kind == SlKind::kWatch) c.acc_unit = c.gravity_unit;
    if (track.kind == SlKind::kHeadphone)
      c.acc_unit = (c.gravity_unit != 1 || c.ios_axes) ? kSlStandardGravity : 1;
    if (!decisive)
      say("warning: " + label +
          ": the device was never tilted, so the quaternion direction is undecidable; taking "
          "device→world");
  }
  std::vector<double> dt;
  for (size_t i = 1; i < track.pending.size(); ++i)
    dt.push_back(static_cast<double>(track.pending[i].t_ns - track.pending[i - 1].t_ns) * 1e-9);
  if (!dt.empty()) {
    const double m = median(dt);
    if (m > 0) {
      c.rate_hz = 1 / m;
      double ss = 0;
      for (double x : dt) ss += (x - m) * (x - m);
      c.jitter_ms = std::sqrt(ss / static_cast<double>(dt.size())) * 1e3;
    }
  }
  track.conventions = c;
  const std::string text = label + " → " + device_name(track.device) + ": " + c.describe();
  found_.push_back(text);
  say("sensorlogger: " + text);
  for (const auto& f : track.pending) emit(track, f);
  track.pending.clear();
  track.pending.shrink_to_fit();
  return true;
}

void SensorLoggerAdapter::add_frame(const Source& source, Track& track, const SlFrame& f) {
  if (track.conventions) {
    emit(track, f);
    return;
  }
  track.pending.push_back(f);
  const bool measured = static_cast<int>(track.pending.size()) >= options_.detect_readings;
  if (options_.conventions != SlConventionMode::kDetect || measured) decide(source, track, false);
}

void SensorLoggerAdapter::process_message(Source& source, const SlMessage& message,
                                          double receive_s) {
  std::vector<Item> items;
  for (const auto& reading : message.payload) {
    ++counters_.readings;
    if (!reading.is_object() || !reading.contains("name") || !reading["name"].is_string()) {
      ++counters_.malformed;
      continue;
    }
    const auto& name = reading["name"].get_ref<const std::string&>();
    if (!known_sensors().count(name)) {
      ++counters_.unknown_reading;
      continue;
    }
    const bool wanted = name == "accelerometer" || name == "gravity" || name == "orientation" ||
                        name == "wrist motion" || name == "headphone";
    if (!wanted) {
      ++counters_.other_sensors;
      continue;
    }
    const auto t = time_of(reading);
    if (!t || !reading.contains("values") || !reading["values"].is_object()) {
      ++(t ? counters_.malformed : counters_.bad_value);
      continue;
    }
    const auto& v = reading["values"];
    Item item;
    item.t_ns = *t;
    item.frame.t_ns = *t;
    item.frame.receive_s = receive_s;
    bool ok = true;
    if (name == "accelerometer" || name == "gravity") {
      const auto a = xyz(v, "x", "y", "z");
      ok = a.has_value();
      if (ok) item.frame.acc = *a;
      item.order = name == "accelerometer" ? 0 : 1;
    } else if (name == "orientation") {
      const auto q = quat(v, "qw", "qx", "qy", "qz");
      ok = q.has_value();
      if (ok) item.frame.q = *q;
      item.order = 2;
    } else {
      item.kind = name == "wrist motion" ? SlKind::kWatch : SlKind::kHeadphone;
      item.order = 2;
      const auto a = xyz(v, "accelerationX", "accelerationY", "accelerationZ");
      const auto g = xyz(v, "gravityX", "gravityY", "gravityZ");
      const auto q = quat(v, "quaternionW", "quaternionX", "quaternionY", "quaternionZ");
      ok = a && g && q;
      if (ok) {
        item.frame.acc = *a;
        item.frame.grav = *g;
        item.frame.has_grav = true;
        item.frame.q = *q;
      }
    }
    if (!ok) {
      ++counters_.bad_value;
      continue;
    }
    items.push_back(std::move(item));
  }
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
    return a.t_ns != b.t_ns ? a.t_ns < b.t_ns : a.order < b.order;
  });

  for (const auto& item : items) {
    Track& track = source.tracks[static_cast<int>(item.kind)];
    if (!track.owns) {
      track.device =
          item.kind == SlKind::kPhone && options_.sites.phone_by_id.count(source.device_id)
              ? options_.sites.phone_by_id.at(source.device_id)
              : options_.sites.by_kind[static_cast<int>(item.kind)];
      const std::string me = source.device_id + "/" + sl_kind_name(item.kind);
      auto& owner = owner_[static_cast<int>(track.device)];
      if (owner.empty()) owner = me;
      if (owner != me) {
        ++counters_.unmapped;
        if (!track.warned) {
          track.warned = true;
          say("warning: " + device_label(item.kind, source.device_id) + ": " +
              device_name(track.device) + " is already fed by deviceId " +
              owner.substr(0, owner.rfind('/')) + "; give it a site with --sites " +
              (source.device_id.empty() ? "ID" : source.device_id) + "=lp");
        }
        continue;
      }
      track.owns = true;
    }
    ++counters_.used;
    if (!track.first_ns) track.first_ns = item.t_ns;
    if (item.kind == SlKind::kPhone) {
      if (item.order == 0) {
        track.acc = item.frame.acc;
        track.seen_acc = true;
      } else if (item.order == 1) {
        track.grav = item.frame.acc;
        track.seen_grav = true;
      } else {
        track.seen_orientation = true;
        if (track.acc) {
          SlFrame f = item.frame;
          f.acc = *track.acc;
          if (track.grav) {
            f.grav = *track.grav;
            f.has_grav = true;
          }
          add_frame(source, track, f);
        }
      }
      const double span = static_cast<double>(item.t_ns - *track.first_ns) * 1e-9;
      if (span > options_.required_after_s) {
        const std::string label = device_label(item.kind, source.device_id);
        MP_CHECK_INPUT(track.seen_orientation,
                       label + ": no orientation readings; turn on Orientation in Sensor Logger");
        MP_CHECK_INPUT(track.seen_acc,
                       label +
                           ": no accelerometer readings; turn on Accelerometer in Sensor "
                           "Logger");
      }
    } else {
      add_frame(source, track, item.frame);
    }
  }
}

void SensorLoggerAdapter::finish() {
  for (auto& entry : sources_) {
    Source& source = *entry.second;
    if (!source.held.empty()) skip_gap(source);
    while (!source.held.empty()) {
      auto node = source.held.extract(source.held.begin());
      process_message(source, node.mapped().first, node.mapped().second);
    }
  }
  // Devices still deciding: decide on what they sent (a short recording).
  for (auto& entry : sources_) {
    for (auto& track : entry.second->tracks) {
      if (!track.conventions && !track.pending.empty()) decide(*entry.second, track, true);
    }
  }
}

}  // namespace mp::live
