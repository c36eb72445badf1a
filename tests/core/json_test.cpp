// JSON unit: non-finite numbers become null, parse errors name where, typed member access.
#include "core/json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"
#include "support/errors.h"

namespace mp::core {
namespace {

using mp::testing::bad_input_message;

TEST(JsonText, WritesNonFiniteNumbersAsNullAndKeepsOrder) {
  Json j;
  j["b"] = 1.5;
  j["a"] = std::nan("");
  j["c"] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(json_text(j), R"({"b":1.5,"a":null,"c":null})");
  const auto back = parse_json(json_text(j), "test");
  EXPECT_TRUE(back["a"].is_null());
  EXPECT_DOUBLE_EQ(back["b"].get<double>(), 1.5);
}

TEST(ParseJson, NamesWhereAndWhyOnBadText) {
  const auto message = bad_input_message([] { parse_json("{\"a\": }", "report.json"); });
  EXPECT_EQ(message.rfind("report.json: invalid JSON: parse error at line 1, column 7", 0), 0u)
      << message;
  EXPECT_NE(bad_input_message([] {
              read_json_file("/nonexistent/x.json");
            }).find("/nonexistent/x.json: cannot open"),
            std::string::npos);
}

// Found by fuzzing: nlohmann's out_of_range (not a parse_error) escaped as a foreign exception.
TEST(ParseJson, NumberBeyondDoubleIsBadInputNamingTheFile) {
  const auto message = bad_input_message([] { parse_json("{\"a\": 5E550}", "cal.json"); });
  EXPECT_EQ(message.rfind("cal.json: invalid JSON: number overflow", 0), 0u) << message;
}

TEST(JsonMembers, CheckPresenceAndType) {
  const auto j = parse_json(R"({"fps": 30, "name": "lw_rp"})", "model.json");
  EXPECT_DOUBLE_EQ(json_number(j, "fps", "model.json"), 30.0);
  EXPECT_EQ(json_string(j, "name", "model.json"), "lw_rp");
  EXPECT_EQ(bad_input_message([&] { json_number(j, "name", "model.json"); }),
            "model.json: name: expected a number, found string");
  EXPECT_EQ(bad_input_message([&] { json_string(j, "seed", "model.json"); }),
            "model.json: seed: missing");
}

}  // namespace
}  // namespace mp::core
