// The infer job at library level (no process start): physics refinement into an AMASS file,
// format and selection errors before any output (infer_job.h).
#include "infer/infer_job.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/rotations.h"
#include "data/amass.h"
#include "io/dataset_file.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "support/datasets.h"

namespace mp::infer {
namespace {

namespace fs = std::filesystem;

class InferJob : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = ::testing::TempDir() + "/infer_job";
    fs::create_directories(dir_);
    at::manual_seed(5);
    models::MobilePoserNet net;
    models::save_weights(*net, dir_ + "/model.pth");
    io::DatasetAttributes attributes;
    attributes.source = "synthetic";
    io::DatasetWriter writer(dir_ + "/test.h5", attributes);
    for (int s = 0; s < 2; ++s) {
      const int64_t n = 20 + 4 * s;
      const auto acc = at::randn({n, 5, 3});
      const auto ori = core::axis_angle_to_matrix(at::randn({n, 5, 3}) * 0.3);
      writer.append(mp::testing::imu_record("seq" + std::to_string(s), acc, ori));
    }
    writer.close();
  }

  InferOptions options(const std::string& out) const {
    InferOptions o;
    o.weights = dir_ + "/model.pth";
    o.input.data = dir_ + "/test.h5";
    o.input.combo = "lw_rp_h";
    o.out = dir_ + "/" + out;
    return o;
  }

  static std::string dir_;
};
std::string InferJob::dir_;

TEST_F(InferJob, RefinesWithPhysicsAndWritesAnAmassFile) {
  auto o = options("physics.npz");
  o.input.sequence = 1;
  o.format = "amass";
  o.physics = true;
  o.physics_options.physics_translation = physics::TranslationSource::kPhysics;
  const auto summary = run_infer(o);
  EXPECT_EQ(summary.frames, 24);
  EXPECT_EQ(summary.mode, "offline, physics");
  const auto motion = data::read_amass_npz(o.out);
  EXPECT_EQ(motion.poses.sizes(), (at::IntArrayRef{24, 156}));
  // The physics translation starts at 0 horizontally (docs/physics.md §4.4: the first frame passes
  // through at the origin; the backward pass is shifted back to it), at the height where the floor
  // puts it (AMASS axes: z up).
  EXPECT_EQ(motion.trans[0][0].item<double>(), 0.0);
  EXPECT_EQ(motion.trans[0][1].item<double>(), 0.0);
  EXPECT_LT(std::abs(motion.trans[0][2].item<double>()), 0.05);
  EXPECT_GT(motion.trans.abs().sum().item<double>(), 0.0);
  EXPECT_TRUE(std::isfinite(motion.poses.sum().item<double>()));
}

TEST_F(InferJob, OnlineLowLatencyWritesEveryFrame) {
  auto o = options("low.npz");
  o.online = true;
  o.low_latency = true;
  EXPECT_EQ(run_infer(o).frames, 44);
}

TEST_F(InferJob, RejectsBadSelectionsBeforeWriting) {
  auto o = options("bad.bvh");
  o.format = "bvh";  // two sequences, no --sequence
  EXPECT_THROW(run_infer(o), Error);
  o = options("bad.npz");
  o.input.combo = "lw_rw";  // a valid slot set, but not one of the 12
  EXPECT_THROW(run_infer(o), Error);
  o = options("bad.npz");
  o.format = "fbx";
  EXPECT_THROW(run_infer(o), Error);
  o = options("bad.npz");
  o.input.imu_csv = dir_ + "/rec.csv";  // both inputs
  EXPECT_THROW(run_infer(o), Error);
  EXPECT_FALSE(fs::exists(dir_ + "/bad.bvh"));
  EXPECT_FALSE(fs::exists(dir_ + "/bad.npz"));
}

}  // namespace
}  // namespace mp::infer
