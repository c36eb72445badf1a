// IMU recording CSV: layout, absent slots, errors naming line and column (imu_csv.h).
#include "infer/imu_csv.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/error.h"
#include "support/errors.h"

namespace mp::infer {
namespace {

std::string temp(const std::string& name) { return ::testing::TempDir() + "/infer_csv_" + name; }

std::string header() {
  std::string h;
  for (const auto& c : imu_csv_columns()) h += (h.empty() ? "" : ",") + c;
  return h + "\n";
}

// One row: slot rp (3) filled with acc (1, 2, 3) and a 90° turn about y, the others empty.
std::string row(double t) {
  std::string r = std::to_string(t);
  for (int s = 0; s < 5; ++s) r += s == 3 ? ",1,2,3,0.7071068,0,0.7071068,0" : ",,,,,,,";
  return r + "\n";
}

std::string error_of(const std::string& path) {
  return mp::testing::bad_input_message([&] { read_imu_csv(path); });
}

TEST(ReadImuCsv, ReadsPresentSlotsAndZeroesAbsentOnes) {
  std::ofstream(temp("ok.csv")) << header() << row(0) << row(1.0 / 30) << row(2.0 / 30);
  const auto r = read_imu_csv(temp("ok.csv"));
  EXPECT_EQ(r.acc.sizes(), (at::IntArrayRef{3, 5, 3}));
  EXPECT_EQ(r.present, (std::array<bool, 5>{false, false, false, true, false}));
  EXPECT_FLOAT_EQ(r.acc[1][3][2].item<float>(), 3.f);
  // q = (cos 45°, 0, sin 45°, 0): 90° about y maps x to −z: R[2][0] = −1.
  EXPECT_NEAR(r.ori[0][3][2][0].item<double>(), -1.0, 1e-6);
  EXPECT_EQ(r.ori[0][0].abs().sum().item<double>(), 0.0);
}

TEST(ReadImuCsv, NamesLineAndColumnOfBadInput) {
  std::ofstream(temp("missing.csv")) << "t,lw_ax\n0,1\n";
  EXPECT_NE(error_of(temp("missing.csv")).find("line 1: lw_ay: missing column"), std::string::npos);
  std::string bad = row(0.2);
  bad.replace(0, bad.find(','), "abc");
  std::ofstream(temp("number.csv")) << header() << row(0) << bad;
  EXPECT_NE(error_of(temp("number.csv")).find("line 3: t: expected a number, found 'abc'"),
            std::string::npos)
      << error_of(temp("number.csv"));
  std::string partial = row(0.1);
  partial.replace(partial.find(",1,2,3"), 6, ",1,,3");
  std::ofstream(temp("partial.csv")) << header() << row(0) << partial;
  EXPECT_NE(error_of(temp("partial.csv")).find("line 3: rp_ax..: expected all 7 values"),
            std::string::npos)
      << error_of(temp("partial.csv"));
  std::ofstream(temp("time.csv")) << header() << row(0.1) << row(0.1);
  EXPECT_NE(error_of(temp("time.csv")).find("line 3: t: expected increasing times"),
            std::string::npos);
  EXPECT_NE(error_of(temp("nofile.csv")).find("cannot read"), std::string::npos);
}

}  // namespace
}  // namespace mp::infer
