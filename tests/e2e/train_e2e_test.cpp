// End to end through the real CLI: a tiny dataset -> `mobileposer train --config
// configs/quick.toml` -> checkpoints, logs and a model.pth with the combined net's keys; a bad
// config or data file gives one error line, exit 2 and no output folder (the other bad-input
// cases are tests/train's).
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/config.h"
#include "core/json.h"
#include "io/dataset_file.h"
#include "io/state_dict.h"
#include "support/cli.h"
#include "support/datasets.h"
#include "support/errors.h"
#include "support/files.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::expect_bad_input;
using mp::testing::run_cli;
using mp::testing::source_dir;

class TrainE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = mp::testing::fresh_test_dir("train_e2e");
    write_dataset(dir_ + "/tiny.h5", 3, 40);
  }

  // Sequences of a waving, turning, walking body on the built-in model; the lower foot is in
  // contact.
  static void write_dataset(const std::string& path, int sequences, int64_t frames) {
    std::vector<io::SequenceRecord> records;
    for (int s = 0; s < sequences; ++s) {
      mp::testing::WavingSequence spec;
      spec.frames = frames;
      spec.phase = s;
      spec.turn_rate = 0.5 * (s + 1);
      spec.speed = 1;
      records.push_back(mp::testing::waving_record("seq" + std::to_string(s), spec));
    }
    mp::testing::write_builtin_dataset(path, records);
  }

  std::string train_args(const std::string& config) const {
    return "train --config " + config + " --data " + dir_ + "/tiny.h5 --out " + dir_ +
           "/run --device cpu --threads 1 --no-progress";
  }

  std::string dir_;
};

TEST_F(TrainE2E, QuickConfigTrainsAllModulesAndAssemblesModel) {
  const std::string quick = source_dir() + "/configs/quick.toml";
  const auto r = run_cli(
      train_args(quick) + " --set train.epochs=1 --set data.window=20 --set train.lr=5e-4", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* m : {"poser", "joints", "foot_contact", "velocity"}) {
    EXPECT_NE(r.out.find(std::string("| ") + m), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("wrote " + dir_ + "/run/" + m + "/best-1.pth"), std::string::npos)
        << r.out;
    EXPECT_TRUE(fs::exists(dir_ + "/run/" + m + "/log.csv")) << m;
  }
  EXPECT_NE(r.out.find("wrote " + dir_ + "/run/model.pth"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + dir_ + "/run/model.json"), std::string::npos) << r.out;

  // The combined state dict (docs/method.md §5.4): 20 keys for each bidirectional module, 12 for
  // Velocity, 6,674,994 parameters in all (§5.3).
  const auto tensors = io::load_state_dict(dir_ + "/run/model.pth");
  EXPECT_EQ(tensors.size(), 72u);
  int64_t parameters = 0;
  for (const auto& [key, tensor] : tensors) parameters += tensor.numel();
  EXPECT_EQ(parameters, 6674994);
  EXPECT_EQ(tensors.front().first, "pose.pose.linear1.weight");

  // The effective config, --set included, is in the sidecar.
  const auto json = core::read_json_file(dir_ + "/run/model.json");
  const auto config = core::Config::parse(json["config"].get<std::string>(), "model.json config");
  for (const char* m : {"poser", "joints", "foot_contact", "velocity"})
    EXPECT_EQ(config.get_double(std::string("train.") + m + ".lr", 0), 5e-4) << m;
  EXPECT_EQ(config.get_int("data.window", 0), 20);
  EXPECT_EQ(json["window"], 20);
  EXPECT_EQ(json["modules_trained"],
            core::Json::array({"poser", "joints", "foot_contact", "velocity"}));
  for (const auto& entry : fs::recursive_directory_iterator(dir_ + "/run")) {
    EXPECT_NE(entry.path().extension(), ".tmp") << entry.path();
  }
}

TEST_F(TrainE2E, BadConfigOrDataFailsWithoutOutput) {
  std::ofstream(dir_ + "/unknown.toml") << "[train]\nepochs = 1\nlrr = 2\n";
  auto r = run_cli(train_args(dir_ + "/unknown.toml"), dir_);
  expect_bad_input(r, "error: " + dir_ + "/unknown.toml:3: unknown key 'train.lrr'",
                   {dir_ + "/run"});

  r = run_cli("train --data " + dir_ + "/missing.h5 --out " + dir_ + "/run --no-progress", dir_);
  expect_bad_input(r, dir_ + "/missing.h5", {dir_ + "/run"});
}

}  // namespace
}  // namespace mp::e2e
