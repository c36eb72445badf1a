// Calibration math (docs/method.md §11.3) on constructed samples: a known IMU-world frame, known
// device-to-bone mountings and known acceleration offsets are recovered; calibration.json.
#include "live/calibration.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/constants.h"
#include "core/error.h"

namespace mp::live {
namespace {

Eigen::Matrix3d rot(double angle, Eigen::Vector3d axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

double diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

TEST(MeanQuaternion, AveragesAcrossTheSignAmbiguity) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  Eigen::Quaterniond minus = q;
  minus.coeffs() = -q.coeffs();
  const auto mean = mean_quaternion({q, minus, q});
  EXPECT_NEAR(std::abs(mean.dot(q)), 1.0, 1e-12);
}

TEST(Calibration, RecoversThePhoneFrameMountingsAndOffsets) {
  // G: IMU world <- SMPL (z up, a heading), B: bone <- device mounting, b: device-world bias.
  const Eigen::Matrix3d G =
      rot(0.9, Eigen::Vector3d::UnitZ()) * rot(core::kPi / 2, Eigen::Vector3d::UnitX());
  const Eigen::Matrix3d B = rot(1.1, Eigen::Vector3d(0.3, -1, 0.2));
  const Eigen::Vector3d bias(0.3, -0.1, 0.05);
  // Step 1: the phone held in the SMPL frame, with a little hand tremor averaging out.
  std::vector<Eigen::Quaterniond> held;
  for (int i = 0; i < kCalibrationSamples; ++i) {
    const double e = 0.01 * ((i % 2) ? 1 : -1);
    held.emplace_back(G * rot(e, Eigen::Vector3d::UnitY()));
  }
  const Eigen::Matrix3d M = frame_alignment(held);
  EXPECT_LT(diff(M, G.transpose()), 1e-4);
  // Step 2: T-pose, every bone at the identity: the device reads G·I·B.
  std::vector<Eigen::Quaterniond> tpose(kCalibrationSamples, Eigen::Quaterniond(G * B));
  std::vector<Eigen::Vector3d> acc(kCalibrationSamples, bias);
  const auto d = tpose_calibration(M, tpose, acc);
  EXPECT_LT(diff(d.device_to_bone, B.transpose()), 1e-4);
  EXPECT_LT(diff(d.acc_offset, G.transpose() * bias), 1e-4);
  // Any later pose: the calibrated orientation is the bone's, the acceleration the bone's.
  Calibration c;
  c.smpl_from_imu = M;
  c.devices[static_cast<int>(Device::kRightPhone)] = d;
  const Eigen::Matrix3d bone = rot(0.8, Eigen::Vector3d(1, 1, 0));
  const Eigen::Vector3d a_smpl(1, -2, 0.5);
  Eigen::Matrix3d ori;
  Eigen::Vector3d a;
  c.apply(Device::kRightPhone, Eigen::Quaterniond(G * bone * B), G * a_smpl + bias, ori, a);
  EXPECT_LT(diff(ori, bone), 2e-4);
  EXPECT_LT(diff(a, a_smpl), 1e-3);
  EXPECT_THROW(c.apply(Device::kLeftWatch, Eigen::Quaterniond::Identity(), a, ori, a), Error);
}

TEST(CalibrationFile, RoundTripsAndRejectsBadFiles) {
  const std::string dir = testing::TempDir() + "/calibration_test";
  std::filesystem::create_directories(dir);
  Calibration c;
  c.smpl_from_imu = rot(0.4, Eigen::Vector3d(0, 1, 1));
  DeviceCalibration d;
  d.device_to_bone = rot(-0.3, Eigen::Vector3d(1, 0, 1));
  d.acc_offset = Eigen::Vector3d(0.1, 0.2, -0.3);
  c.devices[static_cast<int>(Device::kLeftWatch)] = d;
  save_calibration(dir + "/c.json", c);
  const auto back = load_calibration(dir + "/c.json");
  EXPECT_LT(diff(back.smpl_from_imu, c.smpl_from_imu), 1e-12);
  ASSERT_TRUE(back.devices[static_cast<int>(Device::kLeftWatch)].has_value());
  EXPECT_FALSE(back.devices[static_cast<int>(Device::kRightWatch)].has_value());
  EXPECT_LT(diff(back.devices[1]->acc_offset, d.acc_offset), 1e-12);

  auto expect_error = [&](const std::string& text, const std::string& needle) {
    std::ofstream(dir + "/bad.json") << text;
    try {
      load_calibration(dir + "/bad.json");
      ADD_FAILURE() << "no error for " << text;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error("{", "invalid JSON");
  expect_error(
      R"({"format": "mobileposer-calibration", "smpl_from_imu": [1,0,0,0,1,0,0,0], "devices": {}})",
      "smpl_from_imu: expected an array of 9 numbers, found 8 entries");
  expect_error(
      R"({"format": "mobileposer-calibration", "smpl_from_imu": [2,0,0,0,1,0,0,0,1], "devices": {}})",
      "expected a rotation matrix");
  expect_error(
      R"({"format": "mobileposer-calibration", "smpl_from_imu": [1,0,0,0,1,0,0,0,1], "devices": {"nose": {}}})",
      "devices.nose: unknown device");
  expect_error(R"({"format": "x"})", "format");
  // Found by fuzzing: both escaped as nlohmann exceptions instead of naming the file.
  expect_error(R"({"format": 7})", "format: expected \"mobileposer-calibration\"");
  expect_error(R"({"format": "mobileposer-calibration", "smpl_from_imu": [1e999]})",
               "invalid JSON: number overflow");
}

}  // namespace
}  // namespace mp::live
