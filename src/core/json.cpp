// JSON writing and reading on nlohmann-json.
#include "core/json.h"

#include <fstream>
#include <sstream>

#include "core/error.h"

namespace mp::core {

std::string json_text(const Json& value, int indent) {
  return value.dump(indent, ' ', /*ensure_ascii=*/false, Json::error_handler_t::replace);
}

Json parse_json(const std::string& text, const std::string& where) {
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {
    // e.what() reads "[json.exception.parse_error.101] parse error at line 1, column 2: ...";
    // out_of_range.406 (a number beyond double, "1e999") is bad input too (found by fuzzing).
    std::string reason = e.what();
    const auto bracket = reason.find("] ");
    if (bracket != std::string::npos) reason = reason.substr(bracket + 2);
    throw Error::bad_input(where + ": invalid JSON: " + reason);
  }
}

Json read_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  MP_CHECK_INPUT(in.good(), path + ": cannot open");
  std::stringstream text;
  text << in.rdbuf();
  return parse_json(text.str(), path);
}

namespace {
const Json& member(const Json& object, const std::string& key, const std::string& where) {
  MP_CHECK_INPUT(object.is_object(),
                 where + ": expected a JSON object, found " + object.type_name());
  const auto it = object.find(key);
  MP_CHECK_INPUT(it != object.end(), where + ": " + key + ": missing");
  return *it;
}
}  // namespace

double json_number(const Json& object, const std::string& key, const std::string& where) {
  const auto& v = member(object, key, where);
  MP_CHECK_INPUT(v.is_number(), where + ": " + key + ": expected a number, found " + v.type_name());
  return v.get<double>();
}

std::string json_string(const Json& object, const std::string& key, const std::string& where) {
  const auto& v = member(object, key, where);
  MP_CHECK_INPUT(v.is_string(), where + ": " + key + ": expected a string, found " + v.type_name());
  return v.get<std::string>();
}

}  // namespace mp::core
