// Sensor Logger as a live source (docs/sensor-logger.md): its HTTP Push / MQTT messages
// `{messageId, sessionId, deviceId, payload: [{name, time (UTC epoch ns), values}]}` become the
// same per-device packets as the original app's UDP (packet.h), so resampling, calibration, combo
// tracking and outputs stay shared (docs/method.md §11). Conventions (platform axes, units,
// quaternion direction, rate) are detected per device from the readings themselves: gravity rotated
// into the reference frame is vertical only for the right quaternion direction, and points down
// (iOS) or up (Android); its magnitude says g or m/s².
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "live/outputs.h"
#include "live/packet.h"

namespace mp::live {

constexpr double kSlStandardGravity = 9.80665;  // m/s², the app's g (UNITS.md)

struct SlMessage;  // one parsed message (sensorlogger.cpp)
struct SlFrame;    // one pose reading before conventions (sensorlogger.cpp)

// What a reading stream comes from: the phone's `accelerometer`/`gravity`/`orientation`, the
// watch's `wrist motion`, the AirPods' `headphone`.
enum class SlKind : int { kPhone = 0, kWatch = 1, kHeadphone = 2 };
const char* sl_kind_name(SlKind kind);  // "phone", "watch", "headphone"

// --conventions: detect from the readings, or take the app's documented settings.
enum class SlConventionMode { kDetect, kIos, kAndroid, kStandardised };
SlConventionMode parse_conventions(const std::string& text);  // kBadInput naming --conventions

// One device's conventions, detected or given.
struct SlConventions {
  bool ios_axes = false;         // acceleration and gravity are the inertial force (iOS default)
  double acc_unit = 1;           // m/s² per unit of the acceleration values (1 or g)
  double gravity_unit = 1;       // m/s² per unit of the gravity values
  bool world_to_device = false;  // the quaternion maps reference → device (else device → world)
  double rate_hz = 0, jitter_ms = 0;  // of the pose readings (0 when not measured)
  bool detected = false;              // from readings rather than --conventions
  // "iOS axes, m/s², quaternion device→world, 100 Hz (jitter 0.8 ms)"
  std::string describe() const;
};
// The documented conventions of a setting for a kind of device (CROSSPLATFORM.md, UNITS.md).
SlConventions documented_conventions(SlConventionMode mode, SlKind kind);

// --sites: `phone=rp,watch=lw,headphone=h` (the defaults) plus `<deviceId>=<site>` entries for a
// phone whose deviceId stands for another site (two phones). Sites: lw rw lp rp h.
struct SlSites {
  std::array<Device, 3> by_kind{Device::kRightPhone, Device::kLeftWatch, Device::kLeftHeadphone};
  std::map<std::string, Device> phone_by_id;
};
SlSites parse_sites(const std::string& text);  // kBadInput naming --sites

struct SensorLoggerOptions {
  SlSites sites;
  SlConventionMode conventions = SlConventionMode::kDetect;
  size_t max_body_bytes = size_t{4} << 20;  // larger messages are counted and dropped
  // Out-of-order messages of a device are held until the gap closes, at most this many messages
  // or this long (receive clock), then the gap is skipped.
  int reorder_messages = 8;
  double reorder_wait_s = 0.3;
  // Pose readings a device's detection looks at before deciding (held meanwhile), and the most it
  // waits for a tilted reading before taking the documented quaternion direction.
  int detect_readings = 20;
  int detect_max_readings = 600;
  // s of readings (device time) after which a missing required sensor is refused.
  double required_after_s = 2;
};

struct SlCounters {
  int64_t messages = 0, readings = 0, used = 0;
  int64_t other_sensors = 0;    // readings of sensors we do not use (location, battery, ...)
  int64_t malformed = 0;        // not JSON, no payload array, a reading without name/time/values
  int64_t unknown_reading = 0;  // a name that is no Sensor Logger sensor we know of
  int64_t bad_value = 0;        // NaN/infinite/missing field, zero quaternion
  int64_t oversized = 0, duplicates = 0, late = 0, other_session = 0, unmapped = 0;
  int64_t reordered = 0, gaps_skipped = 0;
  // "3 messages, 900 readings (600 used, 300 other sensors); dropped: malformed 0, ..."
  std::string describe() const;
};

class SensorLoggerAdapter {
 public:
  // receive_s: the receiver's steady clock when the message arrived.
  using PacketSink = std::function<void(const DevicePacket&, double receive_s)>;
  SensorLoggerAdapter(SensorLoggerOptions options, PacketSink sink);
  ~SensorLoggerAdapter();

  // One message body as received. Bad input is counted, never thrown; a device whose readings
  // contradict each other or lack a required sensor throws kBadInput with one line.
  void receive(std::string_view body, double receive_s);
  // Releases held out-of-order messages whose wait has passed (call regularly).
  void flush(double now_s);
  // End of input: releases every held message and decides every pending device.
  void finish();

  const SlCounters& counters() const { return counters_; }
  // Per device, once decided: "phone: iOS axes, m/s², quaternion device→world, 100 Hz".
  std::vector<std::string> conventions_found() const;
  // Announcements (conventions found, warnings); default core::log_info / log_warning.
  std::function<void(const std::string&)> on_message;

 private:
  struct Source;
  struct Track;
  void process_message(Source& source, const SlMessage& message, double receive_s);
  void emit(Track& track, const SlFrame& frame);
  void skip_gap(Source& source);      // gives up waiting for the messages before the first held
  void release_held(Source& source);  // processes the held messages that are next in order
  // Decides the track's conventions from its pending frames (false: not yet decidable); forced:
  // with whatever was sent.
  bool decide(const Source& source, Track& track, bool forced);
  void add_frame(const Source& source, Track& track, const SlFrame& frame);
  void say(const std::string& text);

  SensorLoggerOptions options_;
  PacketSink sink_;
  SlCounters counters_;
  std::map<std::string, std::unique_ptr<Source>> sources_;
  std::array<std::string, kNumDevices> owner_;  // "<deviceId>/<kind>" feeding each device
  std::optional<int64_t> base_ns_;
  std::vector<std::string> found_;
};

// The inverse, for tests, benchmarks and `replay`: an app packet (packet.h convention) as the
// Sensor Logger readings of a device of `kind` under `mode`'s conventions (kDetect = iOS
// default), with the reference frame turned by `heading_rad` about its vertical.
struct SlReading {
  std::string name;
  int64_t time_ns = 0;
  std::vector<std::pair<std::string, double>> values;
};
std::vector<SlReading> to_sensorlogger_readings(const DevicePacket& packet, SlKind kind,
                                                SlConventionMode mode, double heading_rad);
// A message body with those readings.
std::string sensorlogger_message(int64_t message_id, const std::string& session_id,
                                 const std::string& device_id,
                                 const std::vector<SlReading>& readings);

// The app packets of a session (as `replay` makes them) as Sensor Logger's messages: one message
// per batch_s of send time with every reading of that span, messageIds from 0, all devices
// (phone, watch, AirPods by the packet's device type) under one deviceId. Returned with the
// send time of each message (s, its last reading's).
struct SlTimedMessage {
  double send_s = 0;
  std::string body;
};
std::vector<SlTimedMessage> to_sensorlogger_messages(const std::vector<RecordedPacket>& packets,
                                                     SlConventionMode mode, double heading_rad,
                                                     double batch_s, const std::string& device_id,
                                                     const std::string& session_id);

}  // namespace mp::live
