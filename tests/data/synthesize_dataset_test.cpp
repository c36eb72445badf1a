// The synth job's handling of failing files: bad input (not a zip, a truncated npz) is skipped and
// counted; any other fault while processing a file stops the run, naming the file, with no output.
#include "data/synthesize_dataset.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <new>
#include <string>
#include <vector>

#include "core/error.h"
#include "data/amass.h"
#include "data/detail/synth_file_hook.h"
#include "io/dataset_file.h"
#include "support/files.h"

namespace mp::data {
namespace {
namespace fs = std::filesystem;

class SynthesizeDataset : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = mp::testing::fresh_test_dir("synthesize_dataset");
    fs::create_directories(dir_ + "/amass/SetA");
    write_clip(dir_ + "/amass/SetA/a_poses.npz", 60, 60);
    write_clip(dir_ + "/amass/SetA/b_poses.npz", 60, 60);
    write_clip(dir_ + "/amass/SetA/c_poses.npz", 60, 60);
    options_.amass_dir = dir_ + "/amass";
    options_.out = dir_ + "/train.h5";
    options_.jobs = 2;
  }
  void TearDown() override { detail::synth_file_hook() = nullptr; }

  static void write_clip(const std::string& path, double fps, int64_t frames) {
    AmassMotion m;
    m.poses = at::zeros({frames, 156}, at::kDouble);
    m.poses.select(1, 0).fill_(-M_PI / 2);  // z-up root alignment: stand upright
    m.trans = at::zeros({frames, 3}, at::kDouble);
    m.betas = at::zeros({16}, at::kDouble);
    m.mocap_framerate = fps;
    write_amass_npz(path, m);
  }

  // The error of a run that must fail.
  Error failure() {
    try {
      synthesize_dataset(options_);
    } catch (const Error& e) {
      return e;
    }
    ADD_FAILURE() << "synthesize_dataset did not fail";
    return Error::bad_input("");
  }

  void expect_no_output() {
    EXPECT_FALSE(fs::exists(options_.out));
    EXPECT_FALSE(fs::exists(options_.out + ".tmp"));
  }

  std::string dir_;
  SynthOptions options_;
};

TEST_F(SynthesizeDataset, SkipsAndCountsBadFiles) {
  std::ofstream(dir_ + "/amass/SetA/broken_poses.npz") << "not a zip file";
  const std::string truncated = dir_ + "/amass/SetA/truncated_poses.npz";
  write_clip(truncated, 60, 60);
  fs::resize_file(truncated, fs::file_size(truncated) * 2 / 3);
  const auto summary = synthesize_dataset(options_);
  EXPECT_EQ(summary.files_read, 5);
  EXPECT_EQ(summary.skipped_bad, 2);
  EXPECT_EQ(summary.sequences, 3);
  ASSERT_EQ(summary.skipped.size(), 2u);
  EXPECT_EQ(summary.skipped[0].first, "SetA/broken_poses.npz");
  EXPECT_EQ(summary.skipped[1].first, "SetA/truncated_poses.npz");
  EXPECT_EQ(summary.skipped[1].second.rfind(truncated + ": ", 0), 0u) << summary.skipped[1].second;
  EXPECT_EQ(io::DatasetReader(options_.out).num_sequences(), 3);
}

TEST_F(SynthesizeDataset, SkipsBadInputRaisedWhileProcessingAFile) {
  detail::synth_file_hook() = [](const std::string& relative) {
    if (relative == "SetA/b_poses.npz") throw Error::bad_input("poses: bad values");
  };
  const auto summary = synthesize_dataset(options_);
  EXPECT_EQ(summary.skipped_bad, 1);
  EXPECT_EQ(summary.sequences, 2);
  ASSERT_EQ(summary.skipped.size(), 1u);
  EXPECT_EQ(summary.skipped[0].second, options_.amass_dir + "/SetA/b_poses.npz: poses: bad values");
}

TEST_F(SynthesizeDataset, StopsOnAFailedCheckNamingTheFile) {
  detail::synth_file_hook() = [](const std::string& relative) {
    MP_CHECK(relative != "SetA/b_poses.npz", "synthesis invariant");
  };
  const Error e = failure();
  EXPECT_EQ(e.kind(), Error::Kind::kInternal);
  const std::string message = e.what();
  EXPECT_EQ(message.rfind(options_.amass_dir + "/SetA/b_poses.npz: internal check failed", 0), 0u)
      << message;
  expect_no_output();
}

TEST_F(SynthesizeDataset, StopsOnOutOfMemoryNamingTheFile) {
  options_.jobs = 1;
  detail::synth_file_hook() = [](const std::string& relative) {
    if (relative == "SetA/c_poses.npz") throw std::bad_alloc();
  };
  const Error e = failure();
  EXPECT_EQ(e.kind(), Error::Kind::kInternal);
  EXPECT_EQ(std::string(e.what()), options_.amass_dir + "/SetA/c_poses.npz: std::bad_alloc");
  expect_no_output();
}

// Workers finish files out of order and whichever holds the next result writes it: the file must
// not depend on the job count. 40 distinct clips of 240-500 frames (over 2 chunks of output) and a
// bad file in the middle, with 1 and 3 jobs.
TEST_F(SynthesizeDataset, AnyJobCountWritesTheSameFile) {
  fs::remove_all(dir_ + "/amass");
  fs::create_directories(dir_ + "/amass/SetB");
  for (int i = 0; i < 40; ++i) {
    AmassMotion m;
    const int64_t frames = 240 + (i * 37) % 260;
    at::manual_seed(i);
    m.poses = 0.3 * at::randn({frames, 156}, at::kDouble);
    m.poses.select(1, 0).add_(-M_PI / 2);
    m.trans = at::cumsum(0.01 * at::randn({frames, 3}, at::kDouble), 0);
    m.betas = at::zeros({16}, at::kDouble);
    m.mocap_framerate = i % 2 == 0 ? 60 : 120;
    char name[32];
    std::snprintf(name, sizeof name, "/clip%02d_poses.npz", i);
    write_amass_npz(dir_ + "/amass/SetB" + name, m);
  }
  std::ofstream(dir_ + "/amass/SetB/clip20b_poses.npz") << "not a zip file";
  std::vector<io::SequenceRecord> first;
  std::vector<std::string> first_names;
  for (const int jobs : {1, 3}) {
    options_.jobs = jobs;
    options_.out = dir_ + "/jobs" + std::to_string(jobs) + ".h5";
    const auto summary = synthesize_dataset(options_);
    EXPECT_EQ(summary.sequences, 40);
    EXPECT_EQ(summary.skipped_bad, 1);
    const io::DatasetReader reader(options_.out);
    ASSERT_EQ(reader.num_sequences(), 40);
    EXPECT_GT(reader.num_frames(), 2 * 2048);
    if (jobs == 1) {
      first_names = reader.names();
      for (int64_t s = 0; s < 40; ++s) first.push_back(reader.read_sequence(s));
      continue;
    }
    EXPECT_EQ(reader.names(), first_names);
    for (int64_t s = 0; s < 40; ++s) {
      const auto record = reader.read_sequence(s);
      EXPECT_TRUE(at::equal(record.acc, first[s].acc)) << s;
      EXPECT_TRUE(at::equal(record.pose, first[s].pose)) << s;
      EXPECT_TRUE(at::equal(record.tran, first[s].tran)) << s;
      EXPECT_TRUE(at::equal(record.contact, first[s].contact)) << s;
    }
  }
  EXPECT_EQ(first_names.front(), "SetB/clip00_poses.npz");
  EXPECT_EQ(first_names.back(), "SetB/clip39_poses.npz");
}

}  // namespace
}  // namespace mp::data
