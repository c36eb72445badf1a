// Config parsing, typed access, unknown keys and --set overrides.
#include "core/config.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/error.h"

namespace mp::core {
namespace {

TEST(Config, ReadsTypedValuesWithFallbacks) {
  const auto config =
      Config::parse("[train]\nlr = 1e-3\nepochs = 60\nnames = [\"a\", \"b\"]\n", "x.toml");
  EXPECT_DOUBLE_EQ(config.get_double("train.lr", 0), 1e-3);
  EXPECT_EQ(config.get_int("train.epochs", 0), 60);
  EXPECT_DOUBLE_EQ(config.get_double("train.epochs", 0), 60.0);  // an integer is a number
  EXPECT_EQ(config.get_int("train.batch_size", 256), 256);
  EXPECT_EQ(config.get_string_list("train.names", {}), (std::vector<std::string>{"a", "b"}));
}

TEST(Config, RejectsUnknownKeyNamingFileAndLine) {
  const auto config = Config::parse("[train]\nlr = 1e-3\nlrr = 2\n", "configs/base.toml");
  try {
    config.check_known_keys("train", {"lr", "epochs"});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("configs/base.toml:3: unknown key 'train.lrr'"),
              std::string::npos)
        << e.what();
  }
}

TEST(Config, RejectsWrongType) {
  const auto config = Config::parse("[train]\nlr = \"fast\"\n", "c.toml");
  EXPECT_THROW(config.get_double("train.lr", 0), Error);
  try {
    config.get_double("train.lr", 0);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("c.toml:2: train.lr = 'fast': expected a number"),
              std::string::npos)
        << e.what();
  }
}

TEST(Config, SetOverridesAndParsesTomlValues) {
  auto config = Config::parse("[train]\nlr = 1e-3\n", "c.toml");
  config.set("train.lr=5e-4");
  config.set("train.device=cpu");
  config.set("train.combos=[1, 2]");
  EXPECT_DOUBLE_EQ(config.get_double("train.lr", 0), 5e-4);
  EXPECT_EQ(config.get_string("train.device", ""), "cpu");
  EXPECT_EQ(config.get_int_list("train.combos", {}), (std::vector<int64_t>{1, 2}));
  EXPECT_THROW(config.set("nokey"), Error);
}

TEST(Config, ParseErrorNamesLine) {
  try {
    Config::parse("[train]\nlr = = 3\n", "bad.toml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("bad.toml:2:", 0), 0u) << e.what();
  }
}

TEST(Config, ToTomlRoundTrips) {
  const auto config =
      Config::parse("[a]\nx = 1.5\ny = true\n[b]\nz = \"s\"\nw = [1, 2]\n", "c.toml");
  const auto again = Config::parse(config.to_toml(), "again");
  EXPECT_DOUBLE_EQ(again.get_double("a.x", 0), 1.5);
  EXPECT_TRUE(again.get_bool("a.y", false));
  EXPECT_EQ(again.get_string("b.z", ""), "s");
  EXPECT_EQ(again.get_int_list("b.w", {}), (std::vector<int64_t>{1, 2}));
}

TEST(Config, RendersTypedEntriesThroughTomlAndReadsThemBack) {
  Config config;
  config.set_double("train.poser.lr", 5e-5);
  config.set_double("train.third", 1.0 / 3);
  config.set_string("train.device", "it's \"quoted\"\\ and\ttabbed");
  config.set_bool("train.compat", true);
  config.set_int("data.window", 125);
  config.set_int_list("train.velocity_windows", {1, 3, 9});
  config.set_string_list("data.combos", {"lw_rp", "rp"});
  const std::string text = config.to_toml();
  const auto back = Config::parse(text, "rendered");
  EXPECT_EQ(back.get_double("train.poser.lr", 0), 5e-5);
  EXPECT_EQ(back.get_double("train.third", 0), 1.0 / 3);  // 17 digits when 6 do not read back
  EXPECT_EQ(back.get_string("train.device", ""), "it's \"quoted\"\\ and\ttabbed");
  EXPECT_TRUE(back.get_bool("train.compat", false));
  EXPECT_EQ(back.get_int("data.window", 0), 125);
  EXPECT_EQ(back.get_int_list("train.velocity_windows", {}), (std::vector<int64_t>{1, 3, 9}));
  EXPECT_EQ(back.get_string_list("data.combos", {}), (std::vector<std::string>{"lw_rp", "rp"}));
  EXPECT_EQ(back.to_toml(), text);
  EXPECT_NE(text.find("[train.poser]\n"), std::string::npos) << text;
  EXPECT_EQ(config.value_toml("train.poser.lr"), "5e-05");
  EXPECT_EQ(config.value_toml("train.velocity_windows"), "[ 1, 3, 9 ]");
  // Without the one long float, every float is written with 6 digits.
  Config short_floats;
  short_floats.set_double("a.lr", 5e-5);
  short_floats.set_double("a.scale", 30);
  EXPECT_EQ(short_floats.to_toml(), "[a]\nlr = 5e-05\nscale = 30.0\n");
  EXPECT_THROW(config.value_toml("no.such"), Error);
}

}  // namespace
}  // namespace mp::core
