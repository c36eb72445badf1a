// End to end through the real CLI: AMASS-format files -> synth -> dataset read back; bad input
// gives one error line, exit 2 and no output.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/constants.h"
#include "data/amass.h"
#include "io/dataset_file.h"
#include "support/cli.h"
#include "support/errors.h"
#include "support/files.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::expect_bad_input;
using mp::testing::run_cli;

class SynthE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = mp::testing::fresh_test_dir("synth_e2e");
    fs::create_directories(dir_ + "/amass/SetA/subject1");
    fs::create_directories(dir_ + "/amass/TotalCapture/s1");
    write_clip(dir_ + "/amass/SetA/subject1/walk_poses.npz", 120, 240);
    write_clip(dir_ + "/amass/SetA/subject1/wave_poses.npz", 100, 150);  // resampled
    write_clip(dir_ + "/amass/SetA/subject1/tiny_poses.npz", 60,
               20);  // 10 frames at 30 fps: too short
    write_clip(dir_ + "/amass/TotalCapture/s1/test_poses.npz", 60, 100);  // excluded test set
    std::ofstream(dir_ + "/amass/SetA/subject1/broken_poses.npz") << "not a zip file";
    std::ofstream(dir_ + "/amass/SetA/subject1/shape.npz") << "ignored: no _poses suffix";
  }

  static void write_clip(const std::string& path, double fps, int64_t frames) {
    data::AmassMotion m;
    const auto t = at::arange(frames, at::kDouble) / fps;
    m.poses = at::zeros({frames, 156}, at::kDouble);
    m.poses.select(1, 0).fill_(-core::kPi / 2);  // z-up root alignment: stand upright
    m.poses.select(1, 16 * 3 + 2).copy_(0.5 * at::sin(3 * t));  // left shoulder waves
    m.trans = at::zeros({frames, 3}, at::kDouble);
    m.trans.select(1, 0).copy_(t);  // walks 1 m/s along x
    m.trans.select(1, 2).fill_(0.9);
    m.betas = at::zeros({16}, at::kDouble);
    m.mocap_framerate = fps;
    m.gender = "male";
    data::write_amass_npz(path, m);
  }

  std::string dir_;
};

TEST_F(SynthE2E, WritesDatasetAndSummary) {
  const auto r = run_cli(
      "synth --amass " + dir_ + "/amass --out " + dir_ + "/train.h5 --jobs 2 --no-progress", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + dir_ + "/train.h5 (2 sequences, 105 frames"), std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("built-in body"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("warning: skipped " + dir_ + "/amass/SetA/subject1/broken_poses.npz"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.out.find("| skipped: too short"), std::string::npos);
  const io::DatasetReader reader(dir_ + "/train.h5");
  ASSERT_EQ(reader.num_sequences(), 2);
  // Sorted order; 240 frames at 120 Hz -> 60 frames; 150 frames at 100 Hz -> floor(149·0.3)+1 = 45.
  EXPECT_EQ(reader.names(), (std::vector<std::string>{"SetA/subject1/walk_poses.npz",
                                                      "SetA/subject1/wave_poses.npz"}));
  EXPECT_EQ(reader.offsets(), (std::vector<int64_t>{0, 60, 105}));
  const auto walk = reader.read_sequence(0);
  // y-up: AMASS x stays x, so the root walks +x at 1 m/s: 1/30 m per frame.
  EXPECT_NEAR((walk.tran[30][0] - walk.tran[0][0]).item<float>(), 1.0f, 1e-5);
  EXPECT_NEAR(walk.tran[0][1].item<float>(), 0.9f, 1e-6);  // AMASS z -> y
  EXPECT_FALSE(fs::exists(dir_ + "/train.h5.tmp"));
}

// Folders and files named as users name them (spaces, a quote) pass through unchanged.
TEST_F(SynthE2E, TakesPathsWithSpacesAndQuotes) {
  const std::string amass = dir_ + "/my data's copy/AMASS set",
                    out = dir_ + "/out dir/train set.h5";
  fs::create_directories(amass + "/Set A");
  fs::create_directories(dir_ + "/out dir");
  write_clip(amass + "/Set A/walk one_poses.npz", 120, 240);
  const auto r = run_cli(
      std::vector<std::string>{"synth", "--amass", amass, "--out", out, "--no-progress"}, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const io::DatasetReader reader(out);
  EXPECT_EQ(reader.names(), (std::vector<std::string>{"Set A/walk one_poses.npz"}));
  EXPECT_EQ(reader.num_frames(), 60);
}

TEST_F(SynthE2E, ResumeSkipsFinishedFiles) {
  ASSERT_EQ(run_cli("synth --amass " + dir_ + "/amass --out " + dir_ + "/t.h5 --no-progress", dir_)
                .exit_code,
            0);
  write_clip(dir_ + "/amass/SetA/subject1/zzz_poses.npz", 60, 90);
  const auto r = run_cli(
      "synth --amass " + dir_ + "/amass --out " + dir_ + "/t.h5 --resume --no-progress", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("2 files already done"), std::string::npos) << r.err;
  const io::DatasetReader reader(dir_ + "/t.h5");
  EXPECT_EQ(reader.num_sequences(), 3);
  EXPECT_EQ(reader.names().back(), "SetA/subject1/zzz_poses.npz");
}

TEST_F(SynthE2E, CompatDropsNonStandardRatesAndKeepsTotalCapture) {
  const auto r = run_cli(
      "synth --compat --amass " + dir_ + "/amass --out " + dir_ + "/c.h5 --no-progress", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const io::DatasetReader reader(dir_ + "/c.h5");
  EXPECT_EQ(reader.names(), (std::vector<std::string>{"SetA/subject1/walk_poses.npz",
                                                      "TotalCapture/s1/test_poses.npz"}));
}

TEST_F(SynthE2E, BadInputGivesOneErrorLineExitTwoAndNoOutput) {
  auto r = run_cli("synth --amass " + dir_ + "/nowhere --out " + dir_ + "/x.h5", dir_);
  expect_bad_input(r, "error: " + dir_ + "/nowhere: not a folder\n", {dir_ + "/x.h5"});

  r = run_cli("synth --amass " + dir_ + "/amass --out " + dir_ + "/missing_dir/x.h5 --no-progress",
              dir_);
  expect_bad_input(r, "error: " + dir_ + "/missing_dir/x.h5: cannot write: folder",
                   {dir_ + "/missing_dir"});

  r = run_cli("synth --fsp 30", dir_);
  expect_bad_input(r, "error: unknown option '--fsp' (see 'mobileposer synth --help')\n");

  r = run_cli("synth --amass " + dir_ + "/amass --out " + dir_ + "/y.h5 --body-model " + dir_ +
                  "/amass/SetA/subject1/broken_poses.npz",
              dir_);
  expect_bad_input(r,
                   "error: " + dir_ + "/amass/SetA/subject1/broken_poses.npz: ", {dir_ + "/y.h5"});

  fs::create_directories(dir_ + "/empty");
  r = run_cli("synth --amass " + dir_ + "/empty --out " + dir_ + "/z.h5", dir_);
  expect_bad_input(r, "no motion files", {dir_ + "/z.h5"});
}

TEST_F(SynthE2E, HelpListsOptionsWithDefaultsAndAnExample) {
  const auto r = run_cli("synth --help", dir_);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--fps"), std::string::npos);
  EXPECT_NE(r.out.find("(default: 30)"), std::string::npos);
  EXPECT_NE(r.out.find("Example:"), std::string::npos);
}

TEST_F(SynthE2E, InspectPrintsTheDatasetTable) {
  ASSERT_EQ(run_cli("synth --amass " + dir_ + "/amass --out " + dir_ + "/i.h5 --no-progress", dir_)
                .exit_code,
            0);
  const auto r = run_cli("inspect " + dir_ + "/i.h5", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("SetA/subject1/walk_poses.npz"), std::string::npos);
  EXPECT_NE(r.out.find("total: 2 sequences, 105 frames"), std::string::npos) << r.out;
  expect_bad_input(run_cli("inspect " + dir_ + "/amass/SetA/subject1/broken_poses.npz", dir_),
                   dir_ + "/amass/SetA/subject1/broken_poses.npz: ");
}

}  // namespace
}  // namespace mp::e2e

namespace mp::e2e {
namespace {

TEST_F(SynthE2E, ReadsItsConfigAndRejectsUnknownKeys) {
  const std::string config = mp::testing::source_dir() + "/configs/synth.toml";
  auto r = run_cli("synth --config " + config + " --amass " + dir_ + "/amass --out " + dir_ +
                       "/cfg.h5 --no-progress",
                   dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir_ + "/bad.toml") << "[synth]\nfps = 30\nfsp = 60\n";
  r = run_cli(
      "synth --config " + dir_ + "/bad.toml --amass " + dir_ + "/amass --out " + dir_ + "/bad.h5",
      dir_);
  expect_bad_input(r, "error: " + dir_ + "/bad.toml:3: unknown key 'synth.fsp'",
                   {dir_ + "/bad.h5"});
  r = run_cli("synth --amass " + dir_ + "/amass --out " + dir_ + "/s.h5 --set synth.fps=-3", dir_);
  expect_bad_input(r, "synth.fps = -3", {dir_ + "/s.h5"});
}

}  // namespace
}  // namespace mp::e2e
