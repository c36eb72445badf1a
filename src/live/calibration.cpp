// Calibration math and calibration.json (docs/method.md §11.3).
#include "live/calibration.h"

#include <cmath>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json.h"

namespace mp::live {

void Calibration::apply(Device device, const Eigen::Quaterniond& ori_device,
                        const Eigen::Vector3d& acc_device, Eigen::Matrix3d& ori_out,
                        Eigen::Vector3d& acc_out) const {
  const auto& d = devices[static_cast<int>(device)];
  MP_CHECK(d.has_value(), std::string("device not calibrated: ") + device_name(device));
  ori_out = smpl_from_imu * ori_device.toRotationMatrix() * d->device_to_bone;
  acc_out = smpl_from_imu * acc_device - d->acc_offset;
}

Eigen::Quaterniond mean_quaternion(const std::vector<Eigen::Quaterniond>& quaternions) {
  MP_CHECK(!quaternions.empty(), "mean of no quaternion");
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  const Eigen::Vector4d first = quaternions.front().coeffs();
  for (const auto& q : quaternions) {
    const Eigen::Vector4d c = q.coeffs();
    sum += c.dot(first) < 0 ? Eigen::Vector4d(-c) : c;
  }
  Eigen::Quaterniond mean;
  mean.coeffs() = sum.normalized();
  return mean;
}

Eigen::Matrix3d frame_alignment(const std::vector<Eigen::Quaterniond>& phone_orientations) {
  return mean_quaternion(phone_orientations).toRotationMatrix().transpose();
}

DeviceCalibration tpose_calibration(const Eigen::Matrix3d& smpl_from_imu,
                                    const std::vector<Eigen::Quaterniond>& orientations,
                                    const std::vector<Eigen::Vector3d>& accelerations) {
  MP_CHECK(!orientations.empty() && orientations.size() == accelerations.size(), "T-pose samples");
  Eigen::Vector3d mean_acc = Eigen::Vector3d::Zero();
  for (const auto& a : accelerations) mean_acc += a;
  mean_acc /= static_cast<double>(accelerations.size());
  DeviceCalibration c;
  // In the SMPL T-pose every bone's global rotation is the identity (§11.3).
  c.device_to_bone = (smpl_from_imu * mean_quaternion(orientations).toRotationMatrix()).transpose();
  c.acc_offset = smpl_from_imu * mean_acc;
  return c;
}

namespace {

core::Json matrix_json(const Eigen::Matrix3d& m) {
  core::Json out = core::Json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.push_back(m(r, c));
  }
  return out;
}

std::vector<double> numbers(const core::Json& value, size_t count, const std::string& where) {
  MP_CHECK_INPUT(value.is_array() && value.size() == count,
                 where + ": expected an array of " + std::to_string(count) + " numbers, found " +
                     (value.is_array() ? std::to_string(value.size()) + " entries"
                                       : std::string(value.type_name())));
  std::vector<double> out;
  for (const auto& v : value) {
    MP_CHECK_INPUT(v.is_number() && std::isfinite(v.get<double>()),
                   where + ": expected finite numbers, found " + v.dump());
    out.push_back(v.get<double>());
  }
  return out;
}

Eigen::Matrix3d rotation(const core::Json& value, const std::string& where) {
  const auto v = numbers(value, 9, where);
  Eigen::Matrix3d m;
  for (int k = 0; k < 9; ++k) m(k / 3, k % 3) = v[k];
  const double error = (m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  MP_CHECK_INPUT(error < 1e-4 && m.determinant() > 0,
                 where + ": expected a rotation matrix (RᵀR = I, det 1), found deviation " +
                     std::to_string(error));
  return m;
}

}  // namespace

void save_calibration(const std::string& path, const Calibration& calibration) {
  core::Json j;
  j["format"] = "mobileposer-calibration";
  j["version"] = 1;
  j["smpl_from_imu"] = matrix_json(calibration.smpl_from_imu);
  j["devices"] = core::Json::object();
  for (int d = 0; d < kNumDevices; ++d) {
    if (!calibration.devices[d]) continue;
    const auto& c = *calibration.devices[d];
    j["devices"][device_name(static_cast<Device>(d))] = {
        {"device_to_bone", matrix_json(c.device_to_bone)},
        {"acc_offset", {c.acc_offset.x(), c.acc_offset.y(), c.acc_offset.z()}}};
  }
  core::write_file_atomically(path, core::json_text(j, 2) + "\n");
}

Calibration load_calibration(const std::string& path) {
  const core::Json j = core::read_json_file(path);
  // Json::value("format", "") would throw nlohmann's type_error for a non-string format (found
  // by fuzzing); comparing the element itself is false for every other type.
  const auto format = j.is_object() ? j.find("format") : j.end();
  MP_CHECK_INPUT(format != j.end() && *format == "mobileposer-calibration",
                 path + ": format: expected \"mobileposer-calibration\"");
  MP_CHECK_INPUT(j.contains("smpl_from_imu"), path + ": smpl_from_imu: missing");
  MP_CHECK_INPUT(j.contains("devices") && j["devices"].is_object(), path + ": devices: missing");
  Calibration c;
  c.smpl_from_imu = rotation(j["smpl_from_imu"], path + ": smpl_from_imu");
  for (const auto& [name, value] : j["devices"].items()) {
    const auto device = device_from_name(name);
    MP_CHECK_INPUT(device.has_value(),
                   path + ": devices." + name +
                       ": unknown device; expected left_phone, left_watch, left_headphone, "
                       "right_phone, right_watch or right_headphone");
    const std::string where = path + ": devices." + name;
    MP_CHECK_INPUT(
        value.is_object() && value.contains("device_to_bone") && value.contains("acc_offset"),
        where + ": expected device_to_bone and acc_offset");
    DeviceCalibration d;
    d.device_to_bone = rotation(value["device_to_bone"], where + ".device_to_bone");
    const auto o = numbers(value["acc_offset"], 3, where + ".acc_offset");
    d.acc_offset = Eigen::Vector3d(o[0], o[1], o[2]);
    c.devices[static_cast<int>(*device)] = d;
  }
  return c;
}

}  // namespace mp::live
