// Evaluation over sequences × combos on tiny generated datasets with a random network: item order,
// per-combo grouping, skips with reasons, n/a translation metrics (D8), the compat Velocity carry
// (D1) and option validation.
#include "eval/evaluate.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "core/config.h"
#include "core/error.h"
#include "infer/model.h"
#include "support/datasets.h"

namespace mp::eval {
namespace {

namespace fs = std::filesystem;

int index_of(bool compat, const std::string& key) {
  const auto& metrics = reported_metrics(compat);
  for (size_t i = 0; i < metrics.size(); ++i) {
    if (metrics[i].key == key) return static_cast<int>(i);
  }
  ADD_FAILURE() << "no metric " << key;
  return 0;
}

class Evaluate : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/eval_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    at::manual_seed(7);
    model_ = infer::random_model();
  }
  EvalOptions two_combos() const {
    EvalOptions o;
    o.combos = {"lw_rp", "rp"};
    return o;
  }
  std::string dir_;
  infer::LoadedModel model_;
};

TEST_F(Evaluate, RunsEverySequenceUnderEveryComboInOrder) {
  const std::string path = dir_ + "/data.h5";
  mp::testing::write_tiny_dataset(path, {{40, 1}, {35, 2}});
  const auto r = evaluate(model_, path, two_combos());
  ASSERT_EQ(r.items.size(), 4u);
  // seq0 lw_rp, seq0 rp, seq1 lw_rp, seq1 rp (docs/method.md §10.1).
  EXPECT_EQ(r.items[0].sequence, 0);
  EXPECT_EQ(r.items[0].combo, 0);
  EXPECT_EQ(r.items[1].combo, 1);
  EXPECT_EQ(r.items[2].sequence, 1);
  EXPECT_EQ(r.sequences, 2);
  EXPECT_EQ(r.frames, 75);
  EXPECT_EQ(r.items[2].errors.frames, 35);
  ASSERT_EQ(r.per_combo.size(), 2u);
  EXPECT_EQ(r.per_combo[1].name, "rp");
  EXPECT_EQ(r.per_combo[1].items, 2);
  EXPECT_EQ(r.mean.items, 4);
  EXPECT_TRUE(r.skipped.empty());
  EXPECT_TRUE(r.not_applicable.empty());
  // The mean is the unweighted mean over items of the per-item means (§10.1).
  const int mpjpe = index_of(false, "mpjpe_cm");
  double sum = 0;
  for (const auto& item : r.items) sum += reported_values(item.errors, false, true)[mpjpe].mean;
  EXPECT_NEAR(r.mean.values[mpjpe].mean, sum / 4, 1e-9);
  EXPECT_GT(r.mean.values[mpjpe].mean, 0);
  // Per combo: the mean over that combo's items.
  const double rp = (reported_values(r.items[1].errors, false, true)[mpjpe].mean +
                     reported_values(r.items[3].errors, false, true)[mpjpe].mean) /
                    2;
  EXPECT_NEAR(r.per_combo[1].values[mpjpe].mean, rp, 1e-9);
  EXPECT_TRUE(std::isfinite(r.mean.values[index_of(false, "translation_error_cm")].mean));
  EXPECT_TRUE(std::isfinite(r.mean.values[index_of(false, "mpjve_cm")].mean));
}

TEST_F(Evaluate, SkipsNonFiniteItemsWithReasons) {
  const std::string path = dir_ + "/data.h5";
  mp::testing::TinySequence good{40, 1}, bad_gt{40, 2}, bad_wrist{40, 3};
  bad_gt.nan_gt_pose = true;
  bad_wrist.nan_left_wrist = true;
  mp::testing::write_tiny_dataset(path, {good, bad_gt, bad_wrist});
  const auto r = evaluate(model_, path, two_combos());
  // seq1: both combos skipped (GT); seq2: lw_rp skipped (NaN left wrist), rp uses no wrist.
  ASSERT_EQ(r.skipped.size(), 3u);
  EXPECT_EQ(r.skipped[0].sequence_name, "seq1.npz");
  EXPECT_NE(r.skipped[0].reason.find("ground truth not finite (pose: 1 of 40 frames)"),
            std::string::npos)
      << r.skipped[0].reason;
  EXPECT_EQ(r.skipped[2].combo, "lw_rp");
  EXPECT_NE(r.skipped[2].reason.find("IMU input not finite (all 40 frames)"), std::string::npos)
      << r.skipped[2].reason;
  ASSERT_EQ(r.items.size(), 3u);
  EXPECT_EQ(r.items[2].sequence, 2);
  EXPECT_EQ(r.items[2].combo, 1);
  EXPECT_EQ(r.sequences, 2);
  EXPECT_EQ(r.per_combo[0].items, 1);
  EXPECT_EQ(r.per_combo[1].items, 2);
}

TEST_F(Evaluate, FailsClearlyWhenNothingCanBeEvaluated) {
  const std::string path = dir_ + "/data.h5";
  mp::testing::TinySequence bad{40, 1};
  bad.nan_gt_pose = true;
  mp::testing::write_tiny_dataset(path, {bad});
  try {
    evaluate(model_, path, two_combos());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    EXPECT_NE(std::string(e.what()).find(
                  "no item could be evaluated (2 skipped: ground truth not finite"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(Evaluate, RejectsFoldersAndMissingFiles) {
  EXPECT_THROW(evaluate(model_, dir_, two_combos()), Error);
  try {
    evaluate(model_, dir_ + "/missing.h5", two_combos());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.h5"), std::string::npos) << e.what();
  }
}

TEST_F(Evaluate, ReportsTranslationMetricsAsNotApplicableWithoutTranslation) {
  const std::string path = dir_ + "/data.h5";
  mp::testing::write_tiny_dataset(path, {{40, 1}}, /*has_translation=*/false);
  const auto r = evaluate(model_, path, two_combos());
  EXPECT_FALSE(r.has_translation);
  EXPECT_FALSE(r.not_applicable.empty());
  EXPECT_TRUE(std::isnan(r.mean.values[index_of(false, "translation_error_cm")].mean));
  EXPECT_TRUE(std::isnan(r.mean.values[index_of(false, "jitter_with_translation_100m_s3")].mean));
  EXPECT_TRUE(std::isnan(r.mean.cumulative_cm[0]));
  EXPECT_TRUE(std::isfinite(r.mean.values[index_of(false, "jitter_pose_100m_s3")].mean));
  // Compat (D8): computed as the original does (GT translation zero).
  auto compat = two_combos();
  compat.compat = true;
  const auto c = evaluate(model_, path, compat);
  EXPECT_TRUE(c.not_applicable.empty());
  EXPECT_TRUE(std::isfinite(c.mean.values[index_of(true, "translation_error_cm")].mean));
  EXPECT_DOUBLE_EQ(c.fps, 30);
}

TEST_F(Evaluate, CompatCarriesTheVelocityStateAcrossItems) {
  // Two identical sequences: with the default zero state per item both give the same
  // translation error; compat (D1) starts the second from the first's final state.
  const std::string path = dir_ + "/data.h5";
  mp::testing::write_tiny_dataset(path, {{40, 5}, {40, 5}});
  auto options = two_combos();
  options.combos = {"lw_rp"};
  options.vertices = false;
  const int te = index_of(false, "translation_error_cm");
  const auto fixed = evaluate(model_, path, options);
  ASSERT_EQ(fixed.items.size(), 2u);
  EXPECT_DOUBLE_EQ(reported_values(fixed.items[0].errors, false, true)[te].mean,
                   reported_values(fixed.items[1].errors, false, true)[te].mean);
  options.compat = true;
  const int te_compat = index_of(true, "translation_error_cm");
  const auto original = evaluate(model_, path, options);
  EXPECT_NE(reported_values(original.items[0].errors, true, true)[te_compat].mean,
            reported_values(original.items[1].errors, true, true)[te_compat].mean);
}

TEST_F(Evaluate, OnlineGivesOneOutputPerFrame) {
  const std::string path = dir_ + "/data.h5";
  mp::testing::write_tiny_dataset(path, {{30, 1}});
  auto options = two_combos();
  options.combos = {"rp"};
  options.online = true;
  options.vertices = false;
  const auto r = evaluate(model_, path, options);
  ASSERT_EQ(r.items.size(), 1u);
  EXPECT_EQ(r.items[0].errors.frames, 30);
  EXPECT_TRUE(r.online);
  EXPECT_TRUE(std::isfinite(r.mean.values[index_of(false, "mpjre_deg")].mean));
}

TEST(EvalOptions, ValidatesAndReadsConfig) {
  EvalOptions o;
  o.combos = {"lw_xx"};
  EXPECT_THROW(o.validate(), Error);
  o = EvalOptions();
  o.fps = -1;
  EXPECT_THROW(o.validate(), Error);
  o = EvalOptions();
  o.distances_m = {0};
  try {
    o.validate();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("eval: distances_m"), std::string::npos) << e.what();
  }
  auto config =
      core::Config::parse("[eval]\ncombos = [\"rp\"]\nonline = true\nfps = 25\n", "test.toml");
  const auto read = EvalOptions::from_config(config);
  EXPECT_EQ(read.combos, std::vector<std::string>{"rp"});
  EXPECT_TRUE(read.online);
  EXPECT_DOUBLE_EQ(read.fps, 25);
  auto unknown = core::Config::parse("[eval]\nbatch = 3\n", "test.toml");
  EXPECT_THROW(EvalOptions::from_config(unknown), Error);
}

TEST(Summarize, AveragesFiniteItemValuesAndCounts) {
  ItemErrors a, b;
  a.gae_deg = {10, 2};
  b.gae_deg = {20, 4};
  a.te_cm = {5, 1};  // b's te stays NaN (too short): left out of that mean only
  a.cumulative = {{0.02, 3}};
  b.cumulative = {{kNaN, 0}};
  const auto g = summarize("x", {&a, &b}, false, true);
  const int mpjre = index_of(false, "mpjre_deg"), te = index_of(false, "translation_error_cm");
  EXPECT_DOUBLE_EQ(g.values[mpjre].mean, 15);
  EXPECT_DOUBLE_EQ(g.values[mpjre].std, 3);
  EXPECT_EQ(g.counts[mpjre], 2);
  EXPECT_DOUBLE_EQ(g.values[te].mean, 5);
  EXPECT_EQ(g.counts[te], 1);
  ASSERT_EQ(g.cumulative_cm.size(), 1u);
  EXPECT_DOUBLE_EQ(g.cumulative_cm[0], 2);  // m -> cm
  EXPECT_EQ(g.cumulative_counts[0], 1);
  EXPECT_TRUE(std::isnan(summarize("x", {&a, &b}, false, false).cumulative_cm[0]));
}

}  // namespace
}  // namespace mp::eval
