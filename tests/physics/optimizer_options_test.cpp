// Options of the per-frame optimizer (docs/physics.md §4.3, §9 items 12 and 15; docs/method.md
// D18): the Δt-derived gains, PIP's values under compat, the offline stiffness, the foot bound,
// validation and the [physics] section with its error messages.
#include "physics/optimizer_options.h"

#include <gtest/gtest.h>

#include <optional>
#include <set>
#include <string>
#include <utility>

#include "core/config.h"
#include "core/error.h"
#include "physics/optimizer.h"
#include "physics/physics_fixtures.h"
#include "support/files.h"

namespace mp::physics {
namespace {

using testing::test_character;

TEST(OptimizerOptions, DefaultGainsAt30FpsKeepUnitLinearServoGain) {
  // docs/physics.md §9 item 15: kp_linear·Δt = kd_linear; gains per-frame-equivalent to PIP at 60
  // fps: kd = 60·(30/60) = 30, kp_linear = 30·30 = 900, kp_angular = 2400·(30/60)² = 600.
  const OptimizerOptions o;
  EXPECT_DOUBLE_EQ(o.effective_delta_t(), 1.0 / 30);
  EXPECT_NEAR(o.effective_kp_linear() * o.effective_delta_t(), o.effective_kd_linear(), 1e-12);
  EXPECT_NEAR(o.effective_kp_angular(), 600, 1e-9);
  EXPECT_DOUBLE_EQ(o.coeff_virtual, 0.01);  // PIP: 0.1 (optimizer_options.h)
  EXPECT_NEAR(o.effective_kd_angular(), 30, 1e-12);
  EXPECT_NEAR(o.effective_kd_linear(), 30, 1e-12);
  EXPECT_NEAR(o.effective_kp_linear(), 900, 1e-9);
  OptimizerOptions at60;
  at60.fps = 60;  // PIP's own rate: PIP's gains exactly
  EXPECT_NEAR(at60.effective_kp_angular(), 2400, 1e-9);
  EXPECT_NEAR(at60.effective_kd_angular(), 60, 1e-12);
  EXPECT_NEAR(at60.effective_kp_linear(), 3600, 1e-9);
  // floor_y defaults to the lowest rest foot joint: about −0.94 m on the built-in body.
  EXPECT_DOUBLE_EQ(o.effective_floor_y(test_character()), testing::test_foot_y());
  EXPECT_NEAR(o.effective_floor_y(test_character()), -0.94, 0.02);
}

TEST(OptimizerOptions, CompatReproducesPipParameters) {
  const OptimizerOptions o = OptimizerOptions::pip_compat();
  EXPECT_DOUBLE_EQ(o.effective_delta_t(), 0.0166667);
  EXPECT_DOUBLE_EQ(o.effective_kp_angular(), 2400);
  EXPECT_DOUBLE_EQ(o.effective_kd_angular(), 60);
  EXPECT_DOUBLE_EQ(o.effective_kp_linear(), 3600);
  EXPECT_DOUBLE_EQ(o.effective_kd_linear(), 60);
  EXPECT_DOUBLE_EQ(o.effective_floor_y(test_character()), -0.87);
  EXPECT_FALSE(o.reset_per_sequence);
  EXPECT_FALSE(o.global_joint_velocity);
  EXPECT_EQ(o.physics_translation, TranslationSource::kFused);
  EXPECT_DOUBLE_EQ(o.coeff_jvel, 1);
  EXPECT_FALSE(o.coeff_jvel_root.has_value());  // the root row weighs as the others
  EXPECT_DOUBLE_EQ(o.effective_coeff_jvel_root(), 1);
  EXPECT_FALSE(o.offline_backward_pass);  // PIP is causal
  EXPECT_EQ(o.online_lag_frames, 0);
  EXPECT_DOUBLE_EQ(o.foot_prob_pin, 0.85);
  EXPECT_DOUBLE_EQ(o.foot_prob_clamp, 0.84999);
  EXPECT_DOUBLE_EQ(o.coeff_lambda, 10);
  EXPECT_DOUBLE_EQ(o.coeff_virtual, 0.1);
  EXPECT_DOUBLE_EQ(o.coeff_tau, 0.01);
  EXPECT_DOUBLE_EQ(o.friction_mu, 0.6);
}

TEST(OptimizerOptions, OfflineOptionsSoftenTheAngleServoOnlyWithTheBackwardPass) {
  OptimizerOptions o;
  EXPECT_DOUBLE_EQ(o.for_offline().effective_kp_angular(), 0.9 * 600);
  EXPECT_DOUBLE_EQ(o.for_offline().effective_kd_angular(), 30);
  o.kp_angular = 1000;
  o.offline_kp_scale = 0.5;
  EXPECT_DOUBLE_EQ(o.for_offline().effective_kp_angular(), 500);
  o.offline_backward_pass = false;  // one causal pass: the streaming servo as it is
  EXPECT_DOUBLE_EQ(o.for_offline().effective_kp_angular(), 1000);
  EXPECT_DOUBLE_EQ(OptimizerOptions::pip_compat().for_offline().effective_kp_angular(), 2400);
}

TEST(OptimizerOptions, FootBoundMatchesPublishedValues) {
  // docs/physics.md §9 item 12: th = −ln(min(p, 0.84999)/0.85) with PIP's values.
  const OptimizerOptions o = OptimizerOptions::pip_compat();
  EXPECT_NEAR(foot_velocity_bound(0.9, o), 1.1765e-5, 1e-8);
  EXPECT_NEAR(foot_velocity_bound(0.85, o), 1.1765e-5, 1e-8);
  EXPECT_NEAR(foot_velocity_bound(0.5, o), 0.5306, 1e-4);
  EXPECT_NEAR(foot_velocity_bound(0.1, o), 2.1401, 1e-4);
  // Defaults (no pin): −ln(1e-6) = 13.8155 m/s whatever the probability.
  const OptimizerOptions d;
  for (const double p : {0.99, 0.5, 0.01}) EXPECT_NEAR(foot_velocity_bound(p, d), 13.8155, 1e-4);
}

TEST(OptimizerOptions, RejectsNonPositiveWeights) {
  OptimizerOptions o;
  o.coeff_tau = 0;
  try {
    o.validate();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    EXPECT_EQ(std::string(e.what()), "physics.coeff_tau = 0: must be finite and > 0");
  }
  o = OptimizerOptions();
  o.delta_t = 0.5;
  EXPECT_THROW(o.validate(), Error);
  o = OptimizerOptions();
  o.foot_prob_clamp = o.foot_prob_pin;  // must be below the pin
  EXPECT_THROW(o.validate(), Error);
  o = OptimizerOptions();
  o.max_qp_iterations = 0;
  EXPECT_THROW(PhysicsOptimizer(test_character(), o), Error);
}

TEST(OptimizerOptions, ReadsPhysicsSectionOfConfig) {
  const auto config = core::Config::parse(
      "[physics]\nfps = 60\nkp_angular = 1000\nkd_linear = \"auto\"\nfloor_y = -0.9\ncoeff_tau = "
      "0.02\n"
      "physics_translation = \"physics\"\nreset_per_sequence = false\nmax_qp_iterations = 50\n"
      "coeff_jvel_root = \"auto\"\ncoeff_jvel = 0.5\noffline_backward_pass = false\n",
      "p.toml");
  const OptimizerOptions o = OptimizerOptions::from_config(config);
  EXPECT_DOUBLE_EQ(o.fps, 60);
  EXPECT_DOUBLE_EQ(*o.kp_angular, 1000);
  EXPECT_FALSE(o.kd_linear.has_value());
  EXPECT_DOUBLE_EQ(*o.floor_y, -0.9);
  EXPECT_DOUBLE_EQ(o.coeff_tau, 0.02);
  EXPECT_EQ(o.physics_translation, TranslationSource::kPhysics);
  EXPECT_FALSE(o.reset_per_sequence);
  EXPECT_EQ(o.max_qp_iterations, 50);
  EXPECT_FALSE(o.coeff_jvel_root.has_value());
  EXPECT_DOUBLE_EQ(o.effective_coeff_jvel_root(), 0.5);
  EXPECT_FALSE(o.offline_backward_pass);
  // compat = true starts from PIP's values; keys still override.
  const auto compat = core::Config::parse("[physics]\ncompat = true\ncoeff_jvel = 2\n", "c.toml");
  const OptimizerOptions oc = OptimizerOptions::from_config(compat);
  EXPECT_DOUBLE_EQ(oc.effective_delta_t(), 0.0166667);
  EXPECT_DOUBLE_EQ(oc.coeff_jvel, 2);
  EXPECT_DOUBLE_EQ(
      OptimizerOptions::from_config(core::Config::parse("", "e.toml"), true).effective_kp_linear(),
      3600);
}

TEST(OptimizerOptions, ReadsEachTranslationSourceAndNamesTheChoicesOfAWrongOne) {
  const auto source = [](const std::string& value) {
    return OptimizerOptions::from_config(
               core::Config::parse("[physics]\nphysics_translation = \"" + value + "\"\n",
                                   "t.toml"))
        .physics_translation;
  };
  EXPECT_EQ(source("fused"), TranslationSource::kFused);
  EXPECT_EQ(source("physics"), TranslationSource::kPhysics);
  EXPECT_EQ(source("refined"), TranslationSource::kRefined);
  try {
    source("root");
    FAIL() << "accepted an unknown source";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected 'fused', 'physics' or 'refined', found 'root'"),
              std::string::npos)
        << e.what();
  }
}

TEST(OptimizerOptions, ShippedConfigListsEveryKeyWithItsDefault) {
  const auto config = core::Config::load_file(mp::testing::source_dir() + "/configs/physics.toml");
  for (const auto& key : OptimizerOptions::config_keys()) {
    EXPECT_EQ(config.entries().count("physics." + key), 1u) << key;
  }
  const OptimizerOptions o = OptimizerOptions::from_config(config), d;
  EXPECT_EQ(o.delta_t.has_value(), d.delta_t.has_value());
  EXPECT_EQ(o.floor_y.has_value(), d.floor_y.has_value());
  EXPECT_DOUBLE_EQ(o.effective_delta_t(), d.effective_delta_t());
  EXPECT_DOUBLE_EQ(o.effective_kp_angular(), d.effective_kp_angular());
  EXPECT_DOUBLE_EQ(o.effective_kd_angular(), d.effective_kd_angular());
  EXPECT_DOUBLE_EQ(o.effective_kp_linear(), d.effective_kp_linear());
  EXPECT_DOUBLE_EQ(o.effective_kd_linear(), d.effective_kd_linear());
  EXPECT_EQ(o.coeff_jvel_root.has_value(), d.coeff_jvel_root.has_value());
  EXPECT_DOUBLE_EQ(o.effective_coeff_jvel_root(), d.effective_coeff_jvel_root());
  for (auto [a, b] : {std::pair{o.coeff_jvel, d.coeff_jvel},
                      {o.coeff_lambda, d.coeff_lambda},
                      {o.coeff_virtual, d.coeff_virtual},
                      {o.coeff_tau, d.coeff_tau},
                      {o.friction_mu, d.friction_mu},
                      {o.support_half_side_m, d.support_half_side_m},
                      {o.foot_contact_margin_m, d.foot_contact_margin_m},
                      {o.foot_contact_probability, d.foot_contact_probability},
                      {o.min_contact_height_m, d.min_contact_height_m},
                      {o.nonfoot_max_slide_mps, d.nonfoot_max_slide_mps},
                      {o.nonfoot_max_rise_mps, d.nonfoot_max_rise_mps},
                      {o.foot_prob_pin, d.foot_prob_pin},
                      {o.foot_prob_clamp, d.foot_prob_clamp},
                      {o.foot_bound_eps_mps, d.foot_bound_eps_mps},
                      {o.blowup_norm, d.blowup_norm},
                      {o.vel_scale, d.vel_scale},
                      {o.offline_kp_scale, d.offline_kp_scale},
                      {o.fps, d.fps}}) {
    EXPECT_DOUBLE_EQ(a, b);
  }
  EXPECT_EQ(o.max_qp_iterations, d.max_qp_iterations);
  EXPECT_EQ(o.reset_per_sequence, d.reset_per_sequence);
  EXPECT_EQ(o.initial_velocity_from_input, d.initial_velocity_from_input);
  EXPECT_EQ(o.physics_translation, d.physics_translation);
  EXPECT_EQ(o.global_joint_velocity, d.global_joint_velocity);
  EXPECT_EQ(o.offline_backward_pass, d.offline_backward_pass);
  EXPECT_EQ(o.online_lag_frames, d.online_lag_frames);
}

TEST(OptimizerOptions, ConfigErrorsNameFileAndLine) {
  const auto unknown = core::Config::parse("[physics]\nkp_angualr = 3\n", "p.toml");
  EXPECT_THROW(OptimizerOptions::from_config(unknown), Error);
  const auto bad = core::Config::parse("[physics]\nfps = 30\ncoeff_lambda = -1\n", "p.toml");
  try {
    OptimizerOptions::from_config(bad);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "p.toml:3: physics.coeff_lambda = -1: must be finite and > 0");
  }
  const auto source = core::Config::parse("[physics]\nphysics_translation = \"gps\"\n", "p.toml");
  try {
    OptimizerOptions::from_config(source);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("p.toml:2: physics.physics_translation"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("found 'gps'"), std::string::npos) << e.what();
  }
}

TEST(OptimizerOptions, EveryCheckedKeyNamesItsConfigLine) {
  // -1 breaks every numeric rule but floor_y's (finite); the booleans and the source have none.
  const std::set<std::string> unchecked{"compat",
                                        "floor_y",
                                        "initial_velocity_from_input",
                                        "reset_per_sequence",
                                        "physics_translation",
                                        "offline_backward_pass",
                                        "global_joint_velocity"};
  int checked = 0;
  for (const auto& key : OptimizerOptions::config_keys()) {
    if (unchecked.count(key)) continue;
    ++checked;
    const auto config =
        core::Config::parse("[physics]\ncompat = false\n" + key + " = -1\n", "p.toml");
    try {
      OptimizerOptions::from_config(config);
      ADD_FAILURE() << key << " = -1 accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
      EXPECT_EQ(std::string(e.what()).rfind("p.toml:3: physics." + key + " = -1: must ", 0), 0u)
          << e.what();
    }
  }
  EXPECT_EQ(checked, 26);
  // A default broken by another key has no line of its own: the clamp by a lower pin.
  try {
    OptimizerOptions::from_config(
        core::Config::parse("[physics]\nfoot_prob_pin = 1e-7\n", "p.toml"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "physics.foot_prob_clamp = 1e-06: must be in (0, foot_prob_pin)");
  }
}

TEST(TranslationSource, NamesRoundTrip) {
  EXPECT_EQ(translation_source_names("'"), "'fused', 'physics' or 'refined'");
  EXPECT_EQ(translation_source_from_name("fused"), TranslationSource::kFused);
  EXPECT_EQ(translation_source_from_name("physics"), TranslationSource::kPhysics);
  EXPECT_EQ(translation_source_from_name("refined"), TranslationSource::kRefined);
  EXPECT_FALSE(translation_source_from_name("gps").has_value());
}

}  // namespace
}  // namespace mp::physics
