// The inverse of the adapter, for tests, benchmarks and `replay`: app packets as the readings and
// messages Sensor Logger would send (docs/sensor-logger.md).
#include "live/sensorlogger.h"

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "core/error.h"
#include "core/json.h"
#include "live/device_stream.h"

namespace mp::live {

std::vector<SlReading> to_sensorlogger_readings(const DevicePacket& packet, SlKind kind,
                                                SlConventionMode mode, double heading_rad) {
  const auto c = documented_conventions(
      mode == SlConventionMode::kDetect ? SlConventionMode::kIos : mode, kind);
  const auto& pq = packet.quat_xyzw;
  const Eigen::Quaterniond heading(Eigen::AngleAxisd(heading_rad, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond q_dw =
      heading * Eigen::Quaterniond(pq[3], pq[0], pq[1], pq[2]).normalized();
  const double sign = c.ios_axes ? -1 : 1;
  const Eigen::Vector3d acc_ms2 =
      kAccPerG * Eigen::Vector3d(packet.acc_g[0], packet.acc_g[1], packet.acc_g[2]);
  const Eigen::Vector3d up_device = q_dw.conjugate() * Eigen::Vector3d(0, 0, kSlStandardGravity);
  const Eigen::Vector3d acc = sign * acc_ms2 / c.acc_unit;
  const Eigen::Vector3d grav = sign * up_device / c.gravity_unit;
  const Eigen::Quaterniond q = c.world_to_device ? q_dw.conjugate() : q_dw;
  // Tait-Bryan Z-X'-Y'' (COORDINATES.md): yaw, pitch, roll.
  const Eigen::Vector3d ypr = q.toRotationMatrix().eulerAngles(2, 0, 1);
  const auto time_ns = static_cast<int64_t>(std::llround(packet.unix_s * 1e9));
  std::vector<SlReading> out;
  if (kind == SlKind::kPhone) {
    out.push_back({"accelerometer", time_ns, {{"z", acc.z()}, {"y", acc.y()}, {"x", acc.x()}}});
    out.push_back({"gravity", time_ns, {{"z", grav.z()}, {"y", grav.y()}, {"x", grav.x()}}});
    out.push_back({"orientation",
                   time_ns,
                   {{"qz", q.z()},
                    {"qy", q.y()},
                    {"qx", q.x()},
                    {"qw", q.w()},
                    {"roll", ypr[2]},
                    {"pitch", ypr[1]},
                    {"yaw", ypr[0]}}});
    return out;
  }
  SlReading r{kind == SlKind::kWatch ? "wrist motion" : "headphone", time_ns, {}};
  r.values = {{"rotationRateX", 0},       {"rotationRateY", 0},
              {"rotationRateZ", 0},       {"gravityX", grav.x()},
              {"gravityY", grav.y()},     {"gravityZ", grav.z()},
              {"accelerationX", acc.x()}, {"accelerationY", acc.y()},
              {"accelerationZ", acc.z()}, {"quaternionW", q.w()},
              {"quaternionX", q.x()},     {"quaternionY", q.y()},
              {"quaternionZ", q.z()},     {"pitch", ypr[1]},
              {"roll", ypr[2]},           {"yaw", ypr[0]}};
  out.push_back(std::move(r));
  return out;
}

std::string sensorlogger_message(int64_t message_id, const std::string& session_id,
                                 const std::string& device_id,
                                 const std::vector<SlReading>& readings) {
  core::Json payload = core::Json::array();
  for (const auto& r : readings) {
    core::Json values = core::Json::object();
    if (r.name == "headphone") values["devicelocation"] = "left";
    for (const auto& kv : r.values) values[kv.first] = kv.second;
    payload.push_back({{"name", r.name}, {"time", r.time_ns}, {"values", std::move(values)}});
  }
  core::Json message = {{"messageId", message_id},
                        {"sessionId", session_id},
                        {"deviceId", device_id},
                        {"payload", std::move(payload)}};
  return core::json_text(message);
}

std::vector<SlTimedMessage> to_sensorlogger_messages(const std::vector<RecordedPacket>& packets,
                                                     SlConventionMode mode, double heading_rad,
                                                     double batch_s, const std::string& device_id,
                                                     const std::string& session_id) {
  std::vector<SlTimedMessage> out;
  std::vector<SlReading> batch;
  double batch_start = 0, last = 0;
  auto close = [&] {
    if (batch.empty()) return;
    out.push_back({last, sensorlogger_message(static_cast<int64_t>(out.size()), session_id,
                                              device_id, batch)});
    batch.clear();
  };
  for (const auto& recorded : packets) {
    const auto parsed = parse_packet(recorded.payload);
    MP_CHECK(parsed.packet.has_value(), "to_sensorlogger_messages: not an app packet");
    const std::string type = device_type(parsed.packet->device);
    const SlKind kind = type == "phone"   ? SlKind::kPhone
                        : type == "watch" ? SlKind::kWatch
                                          : SlKind::kHeadphone;
    if (!batch.empty() && recorded.receive_s - batch_start >= batch_s - 1e-9) close();
    if (batch.empty()) batch_start = recorded.receive_s;
    for (auto& r : to_sensorlogger_readings(*parsed.packet, kind, mode, heading_rad))
      batch.push_back(std::move(r));
    last = recorded.receive_s;
  }
  close();
  return out;
}

}  // namespace mp::live
