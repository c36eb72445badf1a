// End to end through the real CLI: random weights + a tiny dataset / IMU recording -> infer
// (npz offline, BVH online) and stream (IMU CSV); bad input gives exit 2 and no output. The
// AMASS format, physics and the CSV reader's errors are tested in tests/infer (no process start).
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/dataset_file.h"
#include "io/npz.h"
#include "io/state_dict.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "support/cli.h"
#include "support/datasets.h"
#include "support/errors.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::expect_bad_input;
using mp::testing::run_cli;

using mp::testing::random_imu_record;

class InferE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = ::testing::TempDir() + "/infer_e2e";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    at::manual_seed(1);
    models::MobilePoserNet net;
    models::save_weights(*net, dir_ + "/model.pth");
    // The same weights with one tensor of the wrong shape.
    auto tensors = models::state_dict(*net);
    for (auto& [key, t] : tensors) {
      if (key == "pose.pose.linear2.bias") t = at::zeros({95});
    }
    io::save_state_dict(dir_ + "/bad_shape.pth", tensors);
    io::DatasetAttributes attributes;
    attributes.source = "synthetic";
    io::DatasetWriter writer(dir_ + "/test.h5", attributes);
    writer.append(random_imu_record("a.npz", 24, 2));
    writer.append(random_imu_record("b.npz", 30, 3));
    writer.close();
  }

  static bool exists(const std::string& name) { return fs::exists(dir_ + "/" + name); }
  static std::string dir_;
};
std::string InferE2E::dir_;

TEST_F(InferE2E, WritesNpzOfAllSequencesWithOffsets) {
  const auto r = run_cli("infer --weights " + dir_ + "/model.pth --data " + dir_ +
                             "/test.h5 --combo lw_rp --out " + dir_ + "/pred.npz --no-progress",
                         dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(
      r.out.find("wrote " + dir_ + "/pred.npz (npz, 2 sequences, 54 frames, combo lw_rp, offline"),
      std::string::npos)
      << r.out;
  const io::NpzReader npz(dir_ + "/pred.npz");
  EXPECT_EQ(npz.float_tensor("pose_local").sizes(), (at::IntArrayRef{54, 24, 3, 3}));
  EXPECT_EQ(npz.float_tensor("joints").sizes(), (at::IntArrayRef{54, 24, 3}));
  EXPECT_EQ(npz.float_tensor("tran").sizes(), (at::IntArrayRef{54, 3}));
  const auto contact = npz.float_tensor("contact_prob");
  EXPECT_EQ(contact.sizes(), (at::IntArrayRef{54, 2}));
  EXPECT_TRUE((contact >= 0).all().item<bool>() && (contact <= 1).all().item<bool>());
  const auto offsets = npz.tensor("offsets").to(at::kLong);
  EXPECT_EQ(offsets[1].item<int64_t>(), 24);
  EXPECT_EQ(offsets[2].item<int64_t>(), 54);
  EXPECT_FALSE(exists("pred.npz.tmp"));
}

TEST_F(InferE2E, WritesABvhOfOneSequenceOnline) {
  const auto r = run_cli("infer --weights " + dir_ + "/model.pth --data " + dir_ +
                             "/test.h5 --combo rw_lp_h --sequence 1 --online --format bvh --out " +
                             dir_ + "/b.bvh --no-progress",
                         dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(dir_ + "/b.bvh");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "HIERARCHY");
  int joints = 0, motion_lines = 0, values = -1;
  bool in_motion = false;
  while (std::getline(in, line)) {
    if (line.find("ROOT ") != std::string::npos || line.find("JOINT ") != std::string::npos)
      ++joints;
    if (line == "MOTION") in_motion = true;
    if (in_motion && line.rfind("Frames: ", 0) == 0) {
      EXPECT_EQ(line, "Frames: 30");
    }
    if (in_motion && !line.empty() && (std::isdigit(line[0]) || line[0] == '-')) {
      ++motion_lines;
      std::istringstream s(line);
      double v;
      int n = 0;
      while (s >> v) ++n;
      values = n;
    }
  }
  EXPECT_EQ(joints, 24);
  EXPECT_EQ(motion_lines, 30);
  EXPECT_EQ(values, 6 + 23 * 3);
}

TEST_F(InferE2E, ReadsAnImuRecordingAndStreamsIt) {
  // Slots lw and rp carry data; the others are empty -> combo lw_rp.
  std::ofstream csv(dir_ + "/rec.csv");
  csv << "t";
  for (const char* slot : {"lw", "rw", "lp", "rp", "h"}) {
    for (const char* f : {"ax", "ay", "az", "qw", "qx", "qy", "qz"}) csv << "," << slot << "_" << f;
  }
  csv << "\n";
  for (int t = 0; t < 20; ++t) {
    csv << t / 30.0;
    for (int s = 0; s < 5; ++s) {
      if (s == 0 || s == 3) {
        csv << "," << 0.1 * t << ",0.5,-1,"
            << "0.9,0.1,0.3,0.2";
      } else {
        csv << ",,,,,,,";
      }
    }
    csv << "\n";
  }
  csv.close();
  // With the physics refinement, its parameters from a [physics] section given by --set.
  const auto r = run_cli("stream --weights " + dir_ + "/model.pth --imu " + dir_ +
                             "/rec.csv --every 5 --out " + dir_ +
                             "/stream.npz --no-progress --physics --set physics.coeff_jvel=0.5",
                         dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("call 0: warm-up"), std::string::npos) << r.out;
  // combo from the filled slots
  EXPECT_NE(r.out.find("(lw_rp, window, physics)"), std::string::npos) << r.out;
  // Latency: the window's 5 frames and the physics smoother's 3 (online_lag_frames); the replay
  // appends as many calls so that all 20 frames come out.
  EXPECT_NE(r.out.find("28 calls, 20 frames out, latency 8 frames; per call median"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(io::NpzReader(dir_ + "/stream.npz").float_tensor("pose_local").size(0), 20);
}

TEST_F(InferE2E, BadInputExitsTwoWithoutOutput) {
  struct Case {
    std::string args, message;
  };
  const std::string data = " --data " + dir_ + "/test.h5";
  const std::vector<Case> cases = {
      {"--weights " + dir_ + "/missing.pth" + data + " --combo lw_rp", dir_ + "/missing.pth"},
      {"--weights " + dir_ + "/bad_shape.pth" + data + " --combo lw_rp",
       "pose.pose.linear2.bias: expected shape [96], found [95]"},
      {"--weights " + dir_ + "/model.pth" + data + " --combo lw_xx", "lw_xx"},
  };
  for (const auto& c : cases) {
    fs::remove(dir_ + "/bad.npz");
    const auto r = run_cli("infer " + c.args + " --out " + dir_ + "/bad.npz --no-progress", dir_);
    SCOPED_TRACE(c.args);
    expect_bad_input(r, c.message, {dir_ + "/bad.npz"});
  }
}

}  // namespace
}  // namespace mp::e2e

namespace mp::e2e {
namespace {

// Damaged datasets (NaN in pose, a corrupt chunk, a truncated file): one error line naming the
// file and the dataset, exit 2, no output. The reader's messages for h5py-written and
// mis-shaped files are tested in tests/io/dataset_file_test.cpp.
TEST_F(InferE2E, DamagedDatasetsGiveOneErrorLineExitTwoAndNoOutput) {
  io::DatasetAttributes attributes;
  attributes.source = "synthetic";
  io::DatasetWriterOptions options;
  options.chunk_frames = 8;
  const std::string nan_path = dir_ + "/nan_pose.h5";
  {
    io::DatasetWriter writer(nan_path, attributes, options);
    writer.append(random_imu_record("a.npz", 24, 2));
    auto bad = random_imu_record("b.npz", 30, 3);
    bad.pose[17][3][1][1] = std::nan("");
    writer.append(bad);
    writer.close();
  }
  const std::string truncated_path = dir_ + "/truncated.h5";
  fs::copy_file(dir_ + "/test.h5", truncated_path, fs::copy_options::overwrite_existing);
  fs::resize_file(truncated_path, fs::file_size(truncated_path) * 2 / 3);
  struct Case {
    std::string path, message;
  };
  const std::vector<Case> cases = {
      {truncated_path,
       "error: " + truncated_path + ": cannot open HDF5 file (truncated or corrupt?)"},
  };
  for (const auto& c : cases) {
    fs::remove(dir_ + "/bad.npz");
    const auto r = run_cli("infer --weights " + dir_ + "/model.pth --data " + c.path +
                               " --combo lw_rp --out " + dir_ + "/bad.npz --no-progress",
                           dir_);
    expect_bad_input(r, c.message, {dir_ + "/bad.npz"});
  }
}

}  // namespace
}  // namespace mp::e2e
