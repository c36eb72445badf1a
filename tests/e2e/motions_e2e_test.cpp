// `motions` writes AMASS-layout clips that `synth` turns into a dataset.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "data/synthesize_dataset.h"
#include "io/dataset_file.h"
#include "support/cli.h"
#include "support/errors.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::expect_bad_input;
using mp::testing::run_cli;

TEST(MotionsE2E, WritesClipsInTheAmassLayoutAtSeveralRates) {
  const std::string dir = ::testing::TempDir() + "/motions_e2e";
  fs::remove_all(dir);
  const auto r = run_cli("motions --out " + dir + "/amass --duration-scale 0.1 --seed 3", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + dir + "/amass/Generated (10 clips"), std::string::npos) << r.out;
  const auto files = data::find_motion_files(dir + "/amass", {"_poses.npz"});
  ASSERT_EQ(files.size(), 10u);
  for (const auto& f : files)
    EXPECT_EQ(std::count(f.begin(), f.end(), '/'), 2) << f;  // Generated/<subject>/<clip>
  const auto synth =
      run_cli("synth --amass " + dir + "/amass --out " + dir + "/m.h5 --no-progress", dir);
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  EXPECT_NE(synth.out.find("|   resampled to target rate      |     1 |"), std::string::npos)
      << synth.out;
  const io::DatasetReader reader(dir + "/m.h5");
  EXPECT_EQ(reader.num_sequences(), 10);
}

TEST(MotionsE2E, RejectsBadOptions) {
  const std::string dir = ::testing::TempDir() + "/motions_e2e_bad";
  fs::create_directories(dir);
  auto r = run_cli("motions --out " + dir + "/x --duration-scale -1", dir);
  expect_bad_input(r, "error: motions.duration_scale", {dir + "/x"});
  r = run_cli("motions", dir);
  expect_bad_input(r, "motions: --out is required", {dir + "/x"});
}

}  // namespace
}  // namespace mp::e2e
