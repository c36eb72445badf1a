// Training options: the method's defaults (§6.1–6.5), TOML precedence and errors, the shipped
// configs.
#include "train/train_options.h"
#include "support/files.h"

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "core/config.h"
#include "core/error.h"
#include "support/errors.h"

namespace mp::train {
namespace {

using mp::testing::bad_input_message;

TEST(TrainOptions, DefaultsAreTheMethods) {
  const TrainOptions o;
  EXPECT_EQ(o.modules, (std::vector<ModuleKind>{ModuleKind::kPoser, ModuleKind::kJoints,
                                                ModuleKind::kFootContact, ModuleKind::kVelocity}));
  for (const auto m : training_order()) {
    EXPECT_EQ(o.module(m).epochs, 60);
    EXPECT_EQ(o.module(m).batch_size, 256);
    EXPECT_DOUBLE_EQ(o.module(m).lr, 1e-3);
    EXPECT_DOUBLE_EQ(o.module(m).grad_clip_norm, 1.0);
    EXPECT_EQ(o.module(m).keep_best, 3);
  }
  // §6.1: Joints on AdamW with decay 0.01; §6.2–6.4: Adam and noise 0.04 / 0.04 / 0.025.
  EXPECT_EQ(o.module(ModuleKind::kJoints).optimizer, OptimizerKind::kAdamW);
  EXPECT_DOUBLE_EQ(o.module(ModuleKind::kJoints).weight_decay, 0.01);
  EXPECT_DOUBLE_EQ(o.module(ModuleKind::kJoints).noise_std, 0.0);
  EXPECT_EQ(o.module(ModuleKind::kPoser).optimizer, OptimizerKind::kAdam);
  EXPECT_DOUBLE_EQ(o.module(ModuleKind::kPoser).noise_std, 0.04);
  EXPECT_DOUBLE_EQ(o.module(ModuleKind::kFootContact).noise_std, 0.04);
  EXPECT_DOUBLE_EQ(o.module(ModuleKind::kVelocity).noise_std, 0.025);
  EXPECT_EQ(o.seed, 42u);
  EXPECT_FALSE(o.compat);
  EXPECT_EQ(o.data_options.window, 125);
}

TEST(TrainOptions, ModuleSectionOverridesSharedValue) {
  const auto config = core::Config::parse(
      "[train]\nlr = 2e-3\nepochs = 5\nmodules = [\"velocity\", \"poser\"]\n"
      "[train.joints]\nlr = 5e-4\noptimizer = \"adam\"\n[data]\nwindow = 30\ncombos = [\"lp\"]\n",
      "c.toml");
  const auto o = TrainOptions::from_config(config);
  EXPECT_DOUBLE_EQ(o.module(ModuleKind::kPoser).lr, 2e-3);
  EXPECT_DOUBLE_EQ(o.module(ModuleKind::kJoints).lr, 5e-4);
  EXPECT_EQ(o.module(ModuleKind::kJoints).optimizer, OptimizerKind::kAdam);
  EXPECT_DOUBLE_EQ(o.module(ModuleKind::kJoints).weight_decay, 0.01);  // kept from the default
  EXPECT_EQ(o.module(ModuleKind::kVelocity).epochs, 5);
  // Training order, whatever the order given (§6.6).
  EXPECT_EQ(o.modules, (std::vector<ModuleKind>{ModuleKind::kPoser, ModuleKind::kVelocity}));
  EXPECT_EQ(o.data_options.window, 30);
  EXPECT_EQ(o.data_options.combos, (std::vector<std::string>{"lp"}));
}

TEST(TrainOptions, SetOverridesConfigFile) {
  auto config = core::Config::parse("[train]\nlr = 1e-3\n", "c.toml");
  config.set("train.lr=5e-4");
  config.set("train.poser.noise_std=0");
  const auto o = TrainOptions::from_config(config);
  EXPECT_DOUBLE_EQ(o.module(ModuleKind::kFootContact).lr, 5e-4);
  EXPECT_DOUBLE_EQ(o.module(ModuleKind::kPoser).noise_std, 0.0);
}

TEST(TrainOptions, RejectsUnknownKeysWithFileAndLine) {
  EXPECT_NE(
      bad_input_message([] {
        TrainOptions::from_config(core::Config::parse("[train]\nepochs = 1\nlrr = 2\n", "b.toml"));
      }).find("b.toml:3: unknown key 'train.lrr'"),
      std::string::npos);
  EXPECT_NE(bad_input_message([] {
              TrainOptions::from_config(
                  core::Config::parse("[train.joints]\nnoise_std = 0.1\n", "j.toml"));
            }).find("j.toml:2: unknown key 'train.joints.noise_std'"),
            std::string::npos);
  EXPECT_NE(bad_input_message([] {
              TrainOptions::from_config(core::Config::parse("[trian]\nlr = 1\n", "s.toml"));
            }).find("s.toml:2: unknown key 'trian.lr'"),
            std::string::npos);
  EXPECT_NE(bad_input_message([] {
              TrainOptions::from_config(core::Config::parse("[data]\nwindw = 1\n", "d.toml"));
            }).find("d.toml:2: unknown key 'data.windw'"),
            std::string::npos);
}

TEST(TrainOptions, RejectsWrongTypesAndValues) {
  EXPECT_NE(
      bad_input_message([] {
        TrainOptions::from_config(core::Config::parse("[train]\nepochs = \"two\"\n", "t.toml"));
      }).find("t.toml:2: train.epochs = 'two': expected an integer"),
      std::string::npos);
  EXPECT_NE(bad_input_message([] {
              TrainOptions::from_config(
                  core::Config::parse("[train.poser]\noptimizer = \"sgd\"\n", "o.toml"));
            }).find("train.poser.optimizer = \"sgd\": expected \"adam\" or \"adamw\""),
            std::string::npos);
  EXPECT_NE(
      bad_input_message([] {
        TrainOptions::from_config(core::Config::parse("[train]\nmodules = [\"pose\"]\n", "m.toml"));
      }).find("unknown module 'pose'"),
      std::string::npos);
  TrainOptions o;
  o.data = {"x.h5"};
  o.out = "run";
  o.module(ModuleKind::kVelocity).lr = -1e-3;
  EXPECT_NE(
      bad_input_message([&] { o.validate(); }).find("train.velocity.lr = -0.001: must be > 0"),
      std::string::npos);
  o.module(ModuleKind::kVelocity).lr = 1e-3;
  o.device = "gpu";
  EXPECT_NE(bad_input_message([&] { o.validate(); }).find("train.device = \"gpu\""),
            std::string::npos);
  o.device = "cuda:1";
  EXPECT_NO_THROW(o.validate());
  o.data.clear();
  EXPECT_NE(bad_input_message([&] { o.validate(); }).find("--data"), std::string::npos);
}

TEST(TrainOptions, RendersTomlThatReadsBack) {
  TrainOptions o;
  o.module(ModuleKind::kPoser).lr = 5e-5;
  o.module(ModuleKind::kVelocity).noise_std = 0.03;
  o.modules = {ModuleKind::kJoints};
  o.velocity_loss.windows = {1, 3, 9, 27};
  o.data_options.combos = {"lp", "rp"};
  const auto back = TrainOptions::from_config(core::Config::parse(o.to_toml(), "rendered"));
  EXPECT_EQ(back.to_toml(), o.to_toml());
  EXPECT_DOUBLE_EQ(back.module(ModuleKind::kPoser).lr, 5e-5);
  EXPECT_EQ(back.modules, o.modules);
}

// Every option the TOML carries, away from its default, survives to_toml -> parse -> from_config
// exactly: doubles needing all 17 digits, strings needing escapes, lists and booleans.
TEST(TrainOptions, TomlRoundTripKeepsEveryOption) {
  TrainOptions o;
  o.modules = {ModuleKind::kPoser, ModuleKind::kVelocity};
  for (const auto m : training_order()) {
    auto& mo = o.module(m);
    mo.epochs = 7 + static_cast<int>(m);
    mo.batch_size = 33 + static_cast<int>(m);
    mo.lr = 1.0 / (3000 + static_cast<int>(m));  // 17 significant digits
    mo.optimizer = m == ModuleKind::kJoints ? OptimizerKind::kAdam : OptimizerKind::kAdamW;
    mo.weight_decay = 0.015;
    mo.grad_clip_norm = 0.1 + 0.2;  // 0.30000000000000004
    mo.keep_best = 5;
    if (m != ModuleKind::kJoints) mo.noise_std = 0.031;
  }
  o.drop_last = true;
  o.dropout = 0.25;
  o.device = "cuda:1";
  o.seed = 123456789012345;
  o.compat = true;
  o.body_model = "models/my \"SMPL\" \\ body.npz";
  o.velocity_loss.form = VelocityLossForm::kWindowedMse;
  o.velocity_loss.windows = {2, 4, 8, 16};
  o.data_options.window = 64;
  o.data_options.acc_scale = 29.5;
  o.data_options.vel_scale = 2.5;
  o.data_options.combos = {"lw_rp", "rw_lp_h"};
  o.data_options.val_fraction = 0.2;
  o.data_options.split_seed = 7;
  o.data_options.by_sequence = false;

  const std::string text = o.to_toml();
  const auto back = TrainOptions::from_config(core::Config::parse(text, "rendered"));
  EXPECT_EQ(back.modules, o.modules);
  for (const auto m : training_order()) {
    SCOPED_TRACE(module_name(m));
    const auto &a = back.module(m), &b = o.module(m);
    EXPECT_EQ(a.epochs, b.epochs);
    EXPECT_EQ(a.batch_size, b.batch_size);
    EXPECT_EQ(a.lr, b.lr);  // exact, not approximately
    EXPECT_EQ(a.optimizer, b.optimizer);
    EXPECT_EQ(a.weight_decay, b.weight_decay);
    EXPECT_EQ(a.grad_clip_norm, b.grad_clip_norm);
    EXPECT_EQ(a.keep_best, b.keep_best);
    EXPECT_EQ(a.noise_std, b.noise_std);
  }
  EXPECT_EQ(back.drop_last, o.drop_last);
  EXPECT_EQ(back.dropout, o.dropout);
  EXPECT_EQ(back.device, o.device);
  EXPECT_EQ(back.seed, o.seed);
  EXPECT_EQ(back.compat, o.compat);
  EXPECT_EQ(back.body_model, o.body_model);
  EXPECT_EQ(back.velocity_loss.form, o.velocity_loss.form);
  EXPECT_EQ(back.velocity_loss.windows, o.velocity_loss.windows);
  EXPECT_EQ(back.data_options.window, o.data_options.window);
  EXPECT_EQ(back.data_options.acc_scale, o.data_options.acc_scale);
  EXPECT_EQ(back.data_options.vel_scale, o.data_options.vel_scale);
  EXPECT_EQ(back.data_options.combos, o.data_options.combos);
  EXPECT_EQ(back.data_options.val_fraction, o.data_options.val_fraction);
  EXPECT_EQ(back.data_options.split_seed, o.data_options.split_seed);
  EXPECT_EQ(back.data_options.by_sequence, o.data_options.by_sequence);
  EXPECT_EQ(back.to_toml(), text);
  // Each module's fingerprint is TOML too and reads back to the same values.
  const auto fingerprint =
      core::Config::parse(o.module_fingerprint(ModuleKind::kVelocity), "fingerprint");
  EXPECT_EQ(fingerprint.get_double("train.velocity.lr", 0), o.module(ModuleKind::kVelocity).lr);
  EXPECT_EQ(fingerprint.get_string("train.velocity_loss", ""), "windowed_mse");
  EXPECT_FALSE(fingerprint.has("train.velocity.epochs"));
}

// Defaults are short decimals, so the rendered TOML shows them as written in configs/.
TEST(TrainOptions, RendersDefaultsReadably) {
  const std::string text = TrainOptions().to_toml();
  for (const char* line :
       {"[train]\n", "[train.poser]\n", "[data]\n", "lr = 0.001\n", "noise_std = 0.04\n",
        "acc_scale = 30.0\n", "dropout = 0.4\n", "velocity_windows = [ 1, 3, 9 ]\n"}) {
    EXPECT_NE(text.find(line), std::string::npos) << line << text;
  }
}

TEST(TrainOptions, FingerprintIgnoresEpochsOnly) {
  TrainOptions a, b;
  b.module(ModuleKind::kPoser).epochs = 80;
  EXPECT_EQ(a.module_fingerprint(ModuleKind::kPoser), b.module_fingerprint(ModuleKind::kPoser));
  b.module(ModuleKind::kPoser).lr = 1e-4;
  EXPECT_NE(a.module_fingerprint(ModuleKind::kPoser), b.module_fingerprint(ModuleKind::kPoser));
}

TEST(TrainOptions, ReadsDropoutAndRejectsItOutsideUnitInterval) {
  auto o = TrainOptions::from_config(core::Config::parse("[train]\ndropout = 0.0\n", "d.toml"));
  EXPECT_EQ(o.dropout, 0.0);
  EXPECT_NE(o.module_fingerprint(ModuleKind::kJoints),
            TrainOptions().module_fingerprint(ModuleKind::kJoints));
  o.data = {"x.h5"};
  o.out = "run";
  EXPECT_NO_THROW(o.validate());
  o.dropout = 1.0;
  try {
    o.validate();
    FAIL() << "accepted dropout 1";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "train.dropout = 1.0: must be in [0, 1)");
  }
}

std::string config_path(const std::string& name) {
  return mp::testing::source_dir() + "/configs/" + name;
}

TEST(ShippedConfigs, LoadAndValidate) {
  for (const char* name :
       {"base.toml", "finetune_dip.toml", "finetune_imuposer.toml", "quick.toml"}) {
    SCOPED_TRACE(name);
    auto o = TrainOptions::from_config(core::Config::load_file(config_path(name)));
    o.data = {"x.h5"};
    o.out = "run";
    EXPECT_NO_THROW(o.validate());
  }
  // base.toml spells out the defaults.
  auto base = TrainOptions::from_config(core::Config::load_file(config_path("base.toml")));
  EXPECT_EQ(base.to_toml(), TrainOptions().to_toml());
  // §6.5 fine-tuning: lr 5e-5, batch 32, 15 epochs; §6.6: Joints and Poser only.
  for (const char* name : {"finetune_dip.toml", "finetune_imuposer.toml"}) {
    const auto o = TrainOptions::from_config(core::Config::load_file(config_path(name)));
    EXPECT_EQ(o.modules, (std::vector<ModuleKind>{ModuleKind::kPoser, ModuleKind::kJoints}));
    for (const auto m : o.modules) {
      EXPECT_DOUBLE_EQ(o.module(m).lr, 5e-5);
      EXPECT_EQ(o.module(m).batch_size, 32);
      EXPECT_EQ(o.module(m).epochs, 15);
    }
    EXPECT_EQ(o.module(ModuleKind::kJoints).optimizer, OptimizerKind::kAdamW);
  }
}

}  // namespace
}  // namespace mp::train
