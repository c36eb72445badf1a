// End to end through the real CLI: tiny DIP-IMU, TotalCapture and IMUPoser folders in the
// original layouts (pickles written by /usr/bin/python3 from arrays computed here) -> `import` ->
// datasets read back; bad layouts give one error line, exit 2 and no output.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

#include "body/body_model.h"
#include "body/forward_kinematics.h"
#include "body/lbs.h"
#include "core/constants.h"
#include "core/error.h"
#include "core/rotations.h"
#include "data/import_imuposer.h"
#include "data/sensor_set.h"
#include "data/synthesis.h"
#include "io/dataset_file.h"
#include "io/npz.h"
#include "support/cli.h"
#include "support/errors.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::expect_bad_input;
using mp::testing::run_cli;
using mp::testing::run_program_captured;

using Arrays = std::map<std::string, at::Tensor>;

// Arrays saved as "<stem>.numpy.npz" become "<stem>.pkl" holding a dict of numpy arrays
// (protocol 2, like the Python 2 originals); "<stem>.torch.npz" a dict of float32 torch tensors
// pickled with plain pickle (IMUPoser), the imu tensor as a non-contiguous view.
const char* const kPickleScript = R"(
import os, pickle, sys
import numpy as np
try:
    import torch
except ImportError:
    torch = None
for folder, _, files in os.walk(sys.argv[1]):
    for name in files:
        for suffix in ('.numpy.npz', '.torch.npz'):
            if not name.endswith(suffix):
                continue
            path = os.path.join(folder, name)
            if suffix == '.torch.npz' and torch is None:
                os.remove(path)
                continue
            z = np.load(path)
            d = {k: z[k] for k in z.files}
            if suffix == '.torch.npz':
                d = {k: torch.from_numpy(v.astype(np.float32)) for k, v in d.items()}
                if 'imu' in d:
                    d['imu'] = d['imu'].t().contiguous().t()
                d['betas'] = torch.zeros(10)
            with open(path[:-len(suffix)] + '.pkl', 'wb') as f:
                pickle.dump(d, f, protocol=2 if suffix == '.numpy.npz' else pickle.DEFAULT_PROTOCOL)
            os.remove(path)
print('torch' if torch is not None else 'no torch')
)";

std::string python() {
  const char* p = std::getenv("MP_PYTHON");
  return p && *p ? p : "/usr/bin/python3";
}

void write_arrays(const std::string& path, const Arrays& arrays) {
  fs::create_directories(fs::path(path).parent_path());
  io::NpzWriter npz(path);
  for (const auto& [key, value] : arrays) npz.add(key, value.contiguous());
  npz.close();
}

// Smooth joint motion: each joint and axis a sinusoid of `amplitude` rad. [N,24,3] float64.
at::Tensor smooth_pose(int64_t n, double fps, double amplitude, uint64_t seed) {
  at::manual_seed(seed);
  const auto phase = at::rand({1, 24, 3}, at::kDouble) * 6.28;
  const auto rate = 0.5 + at::rand({1, 24, 3}, at::kDouble) * 1.5;  // Hz
  const auto t = (at::arange(n, at::kDouble) / fps).view({n, 1, 1});
  return amplitude * at::sin(2 * core::kPi * rate * t + phase);
}

at::Tensor rotations(const at::Tensor& aa) { return core::axis_angle_to_matrix(aa); }

// ---- fixtures, generated once for the suite ----

struct Fixtures {
  std::string dir;
  bool torch = false;
  std::string python_output;
  at::Tensor dip_acc;      // s_01/01.pkl imu_acc
  at::Tensor tc_pose_aa;   // s1_acting1.pkl gt [60,72]
  at::Tensor tc_spine;     // Vicon Spine [61,3] inches
  at::Tensor ip_ori_true;  // P1/0. startclapping.pkl: orientations in the pose frame [50,5,3,3]
};

Fixtures* fixtures = nullptr;

void make_dip(Fixtures& f) {
  auto dip = [&](const std::string& folder, const std::string& rel, int64_t n, uint64_t seed,
                 bool nan_only, bool drop_gt) {
    at::manual_seed(seed);
    Arrays a;
    a["imu_acc"] = at::randn({n, 17, 3}, at::kDouble);
    if (nan_only) a["imu_acc"].fill_(NAN);
    a["imu_ori"] = rotations(at::randn({n, 17, 3}, at::kDouble) * 0.3);
    if (!drop_gt) a["gt"] = at::randn({n, 72}, at::kDouble) * 0.1;  // small random axis-angles
    if (folder == "DIP_IMU" && rel == "s_01/01") f.dip_acc = a["imu_acc"];
    write_arrays(f.dir + "/" + folder + "/" + rel + ".numpy.npz", a);
  };
  dip("DIP_IMU", "s_01/01", 40, 1, false, false);  // frames 6, 8, …, 32 -> 14
  dip("DIP_IMU", "s_01/02", 40, 2, true, false);   // NaN only -> skipped
  dip("DIP_IMU", "s_02/01", 41, 3, false, false);  // 6 … 34 -> 15
  dip("DIP_IMU", "s_09/01", 40, 4, false, false);  // 14
  dip("DIP_IMU", "s_10/01", 30, 5, false, false);  // 6 … 22 -> 9
  dip("DIP_missing_key", "s_01/01", 40, 6, false, true);
  fs::create_directories(f.dir + "/not_dip/subject1");
}

void make_totalcapture(Fixtures& f) {
  const int64_t n = 60;
  f.tc_pose_aa = smooth_pose(n, 60, 0.3, 11).reshape({n, 72});
  const auto global = body::local_to_global(rotations(f.tc_pose_aa.view({n, 24, 3})));
  // DIP-format order: left lower leg, right lower leg, left forearm, right forearm, head, pelvis.
  const std::vector<int64_t> bones = {4, 5, 18, 19, 15, 0};
  auto ori = at::empty({n, 6, 3, 3}, at::kDouble);
  for (int s = 0; s < 6; ++s) {
    const auto offset = rotations(at::tensor({0.1 * s, -0.2, 0.3}, at::kDouble));
    ori.select(1, s).copy_(at::matmul(global.select(1, bones[s]), offset));
  }
  // A constant per-sensor bias only: bias removal must turn every frame into mean(synthetic).
  const auto acc = (at::arange(18, at::kDouble).view({1, 6, 3}) * 0.1 + 0.5).expand({n, 6, 3});
  const Arrays arrays = {{"ori", ori}, {"acc", acc}, {"gt", f.tc_pose_aa}};
  write_arrays(f.dir + "/TC/s1_acting1.numpy.npz", arrays);
  write_arrays(f.dir + "/TC/s1_walking2.numpy.npz", arrays);  // no Vicon file
  write_arrays(f.dir + "/TC/s5_acting3.numpy.npz", arrays);   // always left out
  // Vicon: 61 frames (one more than the IMU), Spine walking 1 inch per frame along Vicon x.
  f.tc_spine = at::zeros({61, 3}, at::kDouble);
  f.tc_spine.select(1, 0).copy_(at::arange(61, at::kDouble) + 5);
  f.tc_spine.select(1, 1).fill_(38.5);
  f.tc_spine.select(1, 2).copy_(at::arange(61, at::kDouble) * 0.25);
  fs::create_directories(f.dir + "/vicon/S1/acting1");
  std::ofstream text(f.dir + "/vicon/S1/acting1/gt_skel_gbl_pos.txt");
  text << "Hips\tSpine\tHead\t\n" << std::setprecision(17);
  for (int64_t t = 0; t < 61; ++t) {
    text << "1 2 3\t" << f.tc_spine[t][0].item<double>() << " " << f.tc_spine[t][1].item<double>()
         << " " << f.tc_spine[t][2].item<double>() << "\t4 5 6\t\n";
  }
}

void make_imuposer(Fixtures& f) {
  const auto rm = data::imuposer_alignment();
  auto participant = [&](const std::string& rel, int64_t n, uint64_t seed, int64_t pose_frames) {
    auto aa = smooth_pose(n, 25, 0.35, seed);
    aa.narrow(1, 12, 4).mul_(2);  // neck and head turn well: the frame check needs rotation
    auto pose = rotations(aa);
    pose.select(1, 0).copy_(at::matmul(rm, pose.select(1, 0)));  // as the importer aligns it
    const auto global = body::local_to_global(pose);
    auto ori_true = at::empty({n, 5, 3, 3}, at::kDouble);
    const std::vector<int64_t> joints = {18, 19, 1, 2, 15};
    for (int s = 0; s < 5; ++s) {
      ori_true.select(1, s).copy_(at::matmul(
          global.select(1, joints[s]), rotations(at::tensor({0.2, 0.1 * s, -0.3}, at::kDouble))));
    }
    if (rel == "P1/0. startclapping") f.ip_ori_true = ori_true;
    const auto acc_true = at::sin(at::arange(n * 15, at::kDouble).view({n, 5, 3}) * 0.1);
    // Stored in the unaligned frame (the hypothesis the check must find): R = Rmᵀ·R_true.
    const auto ori_stored = at::matmul(rm.t(), ori_true);
    const auto acc_stored = at::matmul(acc_true, rm);  // Rmᵀ·a for row vectors
    auto imu = at::cat({acc_stored.reshape({n, 15}), ori_stored.reshape({n, 45})}, 1);
    auto trans = at::zeros({n, 3}, at::kDouble);  // z up: walks 1 m/s along x at height 0.9
    trans.select(1, 0).copy_(at::arange(n, at::kDouble) / 25);
    trans.select(1, 2).fill_(0.9);
    // The file stores `aa`: its root is in the z-up frame (the importer applies Rm).
    write_arrays(f.dir + "/IMUPoser/" + rel + ".torch.npz",
                 {{"imu", imu},
                  {"pose", aa.narrow(0, 0, pose_frames).reshape({pose_frames, 72})},
                  {"trans", trans}});
  };
  participant("P1/0. startclapping", 50, 21, 50);  // 25 Hz -> floor(49·30/25) + 1 = 59 frames
  participant("P1/1. Walking", 50, 22, 50);
  participant("P2/3. mismatch", 50, 23, 49);       // pose one frame short -> skipped
  participant("P9/0. startclapping", 25, 24, 25);  // floor(24·1.2) + 1 = 29
}

class ImportE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fixtures = new Fixtures;
    auto& f = *fixtures;
    f.dir = ::testing::TempDir() + "/import_e2e";
    fs::remove_all(f.dir);
    make_dip(f);
    make_totalcapture(f);
    make_imuposer(f);
    // One python call writes every pickle (python start-up is the cost).
    const std::string script = f.dir + "/make_pickles.py";
    std::ofstream(script) << kPickleScript;
    f.python_output = run_captured({python(), script, f.dir});
    f.torch = f.python_output.find("no torch") == std::string::npos &&
              f.python_output.find("torch") != std::string::npos;
  }
  static void TearDownTestSuite() {
    delete fixtures;
    fixtures = nullptr;
  }
  // Output of `argv` (both streams), or "failed: <output>" when it did not exit with 0.
  static std::string run_captured(const std::vector<std::string>& argv) {
    try {
      const auto r = run_program_captured(argv, ::testing::TempDir() + "/import_e2e_python",
                                          /*merge_streams=*/true);
      return r.exit_code == 0 ? r.out : "failed: " + r.out;
    } catch (const Error& e) {
      return std::string("failed: ") + e.what();
    }
  }
  void SetUp() override {
    ASSERT_EQ(fixtures->python_output.rfind("failed", 0), std::string::npos)
        << "cannot write the pickle fixtures with " << python() << ": " << fixtures->python_output;
  }
  const std::string& dir() const { return fixtures->dir; }
};

TEST_F(ImportE2E, DipWritesTrainAndTestSplitsAndCountsTheNanOnlySequence) {
  const auto r =
      run_cli("import dip " + dir() + "/DIP_IMU --out " + dir() + "/dip --no-progress", dir());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + dir() + "/dip_train.h5 (2 sequences, 29 frames"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("wrote " + dir() + "/dip_test.h5 (2 sequences, 23 frames"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("| NaN remaining after filling |         1 |"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("warning: skipped s_01/02.pkl: NaN remaining after filling"),
            std::string::npos)
      << r.err;
  const io::DatasetReader train(dir() + "/dip_train.h5");
  EXPECT_EQ(train.names(), (std::vector<std::string>{"s_01/01.pkl", "s_02/01.pkl"}));
  EXPECT_EQ(train.offsets(), (std::vector<int64_t>{0, 14, 29}));
  EXPECT_EQ(train.attributes().source, "dip");
  EXPECT_FALSE(train.attributes().has_translation);
  EXPECT_EQ(train.attributes().fps, 30);
  const auto first = train.read_sequence(0);
  // Slot 0 (lw) = DIP sensor 7; output frame 1 = source frame 8; slot 4 (head) = sensor 0.
  EXPECT_NEAR(first.acc[1][0][2].item<float>(), fixtures->dip_acc[8][7][2].item<double>(), 1e-6);
  EXPECT_NEAR(first.acc[1][4][0].item<float>(), fixtures->dip_acc[8][0][0].item<double>(), 1e-6);
  EXPECT_EQ(first.tran.abs().max().item<float>(), 0.0f);
  const io::DatasetReader test(dir() + "/dip_test.h5");
  EXPECT_EQ(test.offsets(), (std::vector<int64_t>{0, 14, 23}));
}

TEST_F(ImportE2E, DipMissingKeyOrWrongLayoutIsExitTwoWithoutOutput) {
  auto r = run_cli("import dip " + dir() + "/DIP_missing_key --out " + dir() + "/bad --no-progress",
                   dir());
  expect_bad_input(r,
                   "error: " + dir() +
                       "/DIP_missing_key/s_01/01.pkl: gt: missing; expected keys imu_acc, "
                       "imu_ori, gt, found [imu_acc, imu_ori]",
                   {dir() + "/bad_train.h5", dir() + "/bad_test.h5"});
  r = run_cli("import dip " + dir() + "/not_dip --out " + dir() + "/bad", dir());
  expect_bad_input(r, "error: " + dir() + "/not_dip: no DIP-IMU subject folders s_01 … s_10",
                   {dir() + "/bad_train.h5", dir() + "/bad_test.h5"});
}

TEST_F(ImportE2E, TotalCaptureReordersRemovesBiasAddsViconTranslationAndHalvesTheRate) {
  const auto r = run_cli("import totalcapture " + dir() + "/TC --vicon " + dir() + "/vicon --out " +
                             dir() + "/tc --no-progress",
                         dir());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + dir() + "/tc.h5 (1 sequences, 30 frames"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("sensor placement check on s1_acting1.pkl: every slot matches its bone"),
            std::string::npos)
      << r.out << r.err;
  EXPECT_NE(r.out.find("| no Vicon file"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("s5_acting3.pkl left out"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1 sequences with length mismatches"), std::string::npos) << r.out;
  const io::DatasetReader reader(dir() + "/tc.h5");
  EXPECT_EQ(reader.attributes().sensor_set, "transpose");
  EXPECT_TRUE(reader.attributes().has_translation);
  const auto s = reader.read_sequence(0);
  // Output frame k = source frame 2k; tran = (Spine(2k) - Spine(0))·0.0254 with x and z negated.
  EXPECT_NEAR(s.tran[3][0].item<float>(), -6 * 0.0254, 1e-6);
  EXPECT_NEAR(s.tran[3][1].item<float>(), 0, 1e-6);
  EXPECT_NEAR(s.tran[3][2].item<float>(), -6 * 0.25 * 0.0254, 1e-6);
  // Slot 0 (lw) holds file sensor 2 (left forearm): its GT bone is the left elbow (18).
  const auto global = body::local_to_global(s.pose);
  const auto relative = at::matmul(global.select(1, 18).transpose(-1, -2), s.ori.select(1, 0));
  EXPECT_TRUE(relative.allclose(relative[0].expand_as(relative), 0, 1e-4));
  // Bias removal at 60 Hz with the lower-leg vertices: a constant real signal becomes the mean of
  // synthesize_acceleration(FK vertices, 60) over the 60 source frames, in every frame.
  const auto model = body::BodyModel::builtin();
  const auto tran_60 = ((fixtures->tc_spine.narrow(0, 0, 60) - fixtures->tc_spine[0]) * 0.0254 *
                        at::tensor({-1.0, 1.0, -1.0}, at::kDouble))
                           .to(at::kFloat);
  const auto pose_60 = rotations(fixtures->tc_pose_aa.view({60, 24, 3})).to(at::kFloat);
  const auto posed =
      body::pose_body(*model, pose_60, at::Tensor(), tran_60,
                      data::sensor_vertices(*model, data::sensor_set("transpose"), true));
  const auto synthetic_mean =
      data::synthesize_acceleration(posed.vertices.to(at::kDouble), 60).mean(0);  // [6,3]
  for (int slot = 0; slot < 5; ++slot) {
    for (int axis = 0; axis < 3; ++axis) {
      const double expected = synthetic_mean[slot][axis].item<double>();
      EXPECT_NEAR(s.acc[0][slot][axis].item<float>(), expected, 1e-4 + 1e-4 * std::abs(expected));
      EXPECT_NEAR(s.acc[29][slot][axis].item<float>(), expected, 1e-4 + 1e-4 * std::abs(expected));
    }
  }
}

TEST_F(ImportE2E, TotalCaptureCompatKeepsSixtyFpsAndWarnsAboutThePlacement) {
  const auto r = run_cli("import totalcapture --compat " + dir() + "/TC --vicon " + dir() +
                             "/vicon --out " + dir() + "/tc_compat.h5 --no-progress",
                         dir());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("SENSOR PLACEMENT CHECK FAILED"), std::string::npos) << r.err;
  const io::DatasetReader reader(dir() + "/tc_compat.h5");
  EXPECT_EQ(reader.attributes().fps, 60);
  EXPECT_EQ(reader.num_frames(), 60);
}

TEST_F(ImportE2E, ImuPoserFindsTheImuFrameResamplesToThirtyFpsAndAlignsThePose) {
  if (!fixtures->torch)
    GTEST_SKIP() << python() << " has no torch: cannot write IMUPoser-style torch pickles";
  const auto r =
      run_cli("import imuposer " + dir() + "/IMUPoser --out " + dir() + "/ip --no-progress", dir());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + dir() + "/ip_train.h5 (2 sequences, 118 frames"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("wrote " + dir() + "/ip_test.h5 (1 sequences, 29 frames"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("IMU frame (auto): 0 sequences as stored, 3 rotated by Rm"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("| length mismatch"), std::string::npos) << r.out;
  const io::DatasetReader train(dir() + "/ip_train.h5");
  EXPECT_EQ(train.names(),
            (std::vector<std::string>{"P1/0. startclapping.pkl", "P1/1. Walking.pkl"}));
  const auto s = train.read_sequence(0);
  // Frame 0 is source frame 0; frame 6 is t = 0.2 s = source frame 5 exactly.
  EXPECT_TRUE(s.ori[0].allclose(fixtures->ip_ori_true[0].to(at::kFloat), 0, 1e-5));
  EXPECT_TRUE(s.ori[6].allclose(fixtures->ip_ori_true[5].to(at::kFloat), 0, 1e-5));
  // trans (t, 0, 0.9) z-up -> Rm: (-t, 0.9, 0).
  EXPECT_NEAR(s.tran[6][0].item<float>(), -0.2, 1e-5);
  EXPECT_NEAR(s.tran[6][1].item<float>(), 0.9, 1e-5);
  EXPECT_NEAR(s.tran[6][2].item<float>(), 0, 1e-5);
}

TEST_F(ImportE2E, ImuPoserCompatKeepsTheStoredImuAndTheNativeFrameCount) {
  if (!fixtures->torch)
    GTEST_SKIP() << python() << " has no torch: cannot write IMUPoser-style torch pickles";
  const auto r = run_cli(
      "import imuposer --compat " + dir() + "/IMUPoser --out " + dir() + "/ipc --no-progress",
      dir());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const io::DatasetReader train(dir() + "/ipc_train.h5");
  EXPECT_EQ(train.offsets(), (std::vector<int64_t>{0, 50, 100}));
  const auto s = train.read_sequence(0);
  const auto stored =
      at::matmul(data::imuposer_alignment().t(), fixtures->ip_ori_true[0]).to(at::kFloat);
  EXPECT_TRUE(s.ori[0].allclose(stored, 0, 1e-5));
}

TEST_F(ImportE2E, RejectsOptionsOfOtherDatasets) {
  const auto r = run_cli("import dip " + dir() + "/DIP_IMU --out x --vicon " + dir(), dir());
  expect_bad_input(
      r, "error: --vicon does not apply to 'import dip' (see 'mobileposer import --help')\n");
}

TEST_F(ImportE2E, NamesThePythonItNeedsWhenItIsMissing) {
  setenv("MP_PYTHON", "/nonexistent/python3", 1);
  const auto r =
      run_cli("import dip " + dir() + "/DIP_IMU --out " + dir() + "/nopython --no-progress", dir());
  unsetenv("MP_PYTHON");
  expect_bad_input(r,
                   "error: import dip: needs /nonexistent/python3 with numpy (apt-get install "
                   "python3-numpy)",
                   {dir() + "/nopython_train.h5", dir() + "/nopython_test.h5"});
}

}  // namespace
}  // namespace mp::e2e
