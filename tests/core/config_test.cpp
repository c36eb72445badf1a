// Config parsing, typed access, unknown keys and --set overrides.
#include "core/config.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace mp::core
