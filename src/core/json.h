// JSON through one library (nlohmann-json): the value type, writing with non-finite numbers as
// null, and reading a file with errors that name it. Everything that reads or writes JSON uses it.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace mp::core {

// Insertion-ordered, so files keep the order their writer chose (readable diffs, stable tests).
using Json = nlohmann::ordered_json;

// Text of `value`; indent < 0: one line. NaN and ±Inf are written as null (JSON has no such
// numbers); strings must be UTF-8 (invalid bytes are replaced by U+FFFD rather than thrown).
std::string json_text(const Json& value, int indent = -1);

// Parses `text`; kBadInput "<where>: invalid JSON: <reason>" when it is not one JSON value.
Json parse_json(const std::string& text, const std::string& where);

// Reads and parses a file; kBadInput naming the file when it is missing or not JSON.
Json read_json_file(const std::string& path);

// Members of an object read with the expected type; kBadInput "<where>: <key>: expected <type>,
// found <json type>" otherwise. `where` is usually the file.
double json_number(const Json& object, const std::string& key, const std::string& where);
std::string json_string(const Json& object, const std::string& key, const std::string& where);

}  // namespace mp::core
