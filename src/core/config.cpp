// Config: toml++ parsing and typed access. The only file that includes toml++ (STYLE.md §4).
#include "core/config.h"

#include <toml++/toml.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"

namespace mp::core {
namespace {

std::string where_of(const toml::node& node, const std::string& source) {
  const auto& region = node.source();
  if (region.begin.line > 0) return source + ":" + std::to_string(region.begin.line);
  return source;
}

Config::Value convert(const toml::node& node, const std::string& key, const std::string& source) {
  Config::Value value;
  value.where = where_of(node, source);
  if (auto b = node.as_boolean()) {
    value.type = Config::Value::Type::kBool;
    value.boolean = b->get();
  } else if (auto i = node.as_integer()) {
    value.type = Config::Value::Type::kInt;
    value.integer = i->get();
    value.floating = static_cast<double>(value.integer);
  } else if (auto f = node.as_floating_point()) {
    value.type = Config::Value::Type::kFloat;
    value.floating = f->get();
  } else if (auto s = node.as_string()) {
    value.type = Config::Value::Type::kString;
    value.string = s->get();
  } else if (auto a = node.as_array()) {
    value.type = Config::Value::Type::kArray;
    for (const auto& element : *a) value.array.push_back(convert(element, key, source));
  } else {
    throw Error::bad_input(value.where + ": " + key + ": unsupported value type");
  }
  return value;
}

void flatten(const toml::table& table, const std::string& prefix, const std::string& source,
             std::map<std::string, Config::Value>& out) {
  for (const auto& [name, node] : table) {
    const std::string key =
        prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    if (const auto* sub = node.as_table()) {
      flatten(*sub, key, source, out);
    } else {
      out[key] = convert(node, key, source);
    }
  }
}

std::string render(const Config::Value& value) {
  std::ostringstream out;
  switch (value.type) {
    case Config::Value::Type::kBool:
      out << (value.boolean ? "true" : "false");
      break;
    case Config::Value::Type::kInt:
      out << value.integer;
      break;
    case Config::Value::Type::kFloat: {
      out.precision(17);
      out << value.floating;
      const std::string text = out.str();
      if (text.find_first_of(".eEn") == std::string::npos) out << ".0";
      break;
    }
    case Config::Value::Type::kString:
      out << toml::value<std::string>(value.string);
      break;
    case Config::Value::Type::kArray: {
      out << '[';
      for (size_t i = 0; i < value.array.size(); ++i)
        out << (i ? ", " : "") << render(value.array[i]);
      out << ']';
      break;
    }
  }
  return out.str();
}

[[noreturn]] void type_error(const std::string& key, const Config::Value& value,
                             const char* expected) {
  throw Error::bad_input(value.where + ": " + key + " = " + render(value) + ": expected " +
                         expected);
}

double as_double(const std::string& key, const Config::Value& value) {
  if (value.type != Config::Value::Type::kFloat && value.type != Config::Value::Type::kInt) {
    type_error(key, value, "a number");
  }
  return value.floating;
}
int64_t as_int(const std::string& key, const Config::Value& value) {
  if (value.type != Config::Value::Type::kInt) type_error(key, value, "an integer");
  return value.integer;
}

}  // namespace

Config Config::load_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error::bad_input(path + ": cannot open config file");
  std::stringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

Config Config::parse(const std::string& text, const std::string& source_name) {
  Config config;
  try {
    const toml::table table = toml::parse(std::string_view(text), std::string_view(source_name));
    flatten(table, "", source_name, config.entries_);
  } catch (const toml::parse_error& e) {
    throw Error::bad_input(source_name + ":" + std::to_string(e.source().begin.line) + ": " +
                           std::string(e.description()));
  }
  return config;
}

void Config::set(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw Error::bad_input("--set " + assignment + ": expected section.key=value");
  }
  std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  key.erase(std::remove(key.begin(), key.end(), ' '), key.end());
  Value value;
  try {
    const std::string document = "v = " + text;
    const toml::table table = toml::parse(std::string_view(document), std::string_view("--set"));
    value = convert(*table.get("v"), key, "--set");
  } catch (const toml::parse_error&) {
    value.type = Value::Type::kString;  // a bare word such as cpu or amass
    value.string = text;
  }
  value.where = "--set " + assignment;
  entries_[key] = value;
}

bool Config::has(const std::string& key) const { return entries_.count(key) != 0; }

double Config::get_double(const std::string& key, double fallback) const {
  const auto it = entries_.find(key);
  return it == entries_.end() ? fallback : as_double(key, it->second);
}

int64_t Config::get_int(const std::string& key, int64_t fallback) const {
  const auto it = entries_.find(key);
  return it == entries_.end() ? fallback : as_int(key, it->second);
}

bool Config::get_bool(const std::string& key, bool fallback) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) return fallback;
  if (it->second.type != Value::Type::kBool) type_error(key, it->second, "true or false");
  return it->second.boolean;
}

std::string Config::get_string(const std::string& key, const std::string& fallback) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) return fallback;
  if (it->second.type != Value::Type::kString) type_error(key, it->second, "a string");
  return it->second.string;
}

std::vector<int64_t> Config::get_int_list(const std::string& key,
                                          const std::vector<int64_t>& fallback) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) return fallback;
  if (it->second.type != Value::Type::kArray) type_error(key, it->second, "a list of integers");
  std::vector<int64_t> out;
  for (const auto& element : it->second.array) out.push_back(as_int(key, element));
  return out;
}

std::vector<double> Config::get_double_list(const std::string& key,
                                            const std::vector<double>& fallback) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) return fallback;
  if (it->second.type != Value::Type::kArray) type_error(key, it->second, "a list of numbers");
  std::vector<double> out;
  for (const auto& element : it->second.array) out.push_back(as_double(key, element));
  return out;
}

std::vector<std::string> Config::get_string_list(const std::string& key,
                                                 const std::vector<std::string>& fallback) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) return fallback;
  if (it->second.type == Value::Type::kString) {  // "a,b,c" from --set
    std::vector<std::string> out;
    std::stringstream parts(it->second.string);
    for (std::string part; std::getline(parts, part, ',');) {
      if (!part.empty()) out.push_back(part);
    }
    return out;
  }
  if (it->second.type != Value::Type::kArray) type_error(key, it->second, "a list of strings");
  std::vector<std::string> out;
  for (const auto& element : it->second.array) {
    if (element.type != Value::Type::kString) type_error(key, element, "a string");
    out.push_back(element.string);
  }
  return out;
}

void Config::check_known_keys(const std::string& section,
                              const std::vector<std::string>& known) const {
  const std::string prefix = section + ".";
  const std::set<std::string> allowed(known.begin(), known.end());
  for (const auto& [key, value] : entries_) {
    if (key.rfind(prefix, 0) != 0) continue;
    const std::string name = key.substr(prefix.size());
    if (!allowed.count(name)) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw Error::bad_input(value.where + ": unknown key '" + key + "' (known in [" + section +
                             "]: " + list + ")");
    }
  }
}

void Config::check_known_sections(const std::vector<std::string>& known) const {
  const std::set<std::string> allowed(known.begin(), known.end());
  for (const auto& [key, value] : entries_) {
    const std::string section = key.substr(0, key.find('.'));
    if (key.find('.') == std::string::npos || !allowed.count(section)) {
      throw Error::bad_input(value.where + ": unknown key '" + key + "'");
    }
  }
}

std::string Config::to_toml() const {
  std::ostringstream out;
  std::string current;
  for (const auto& [key, value] : entries_) {
    const auto dot = key.rfind('.');
    const std::string section = dot == std::string::npos ? "" : key.substr(0, dot);
    if (section != current) {
      out << "\n[" << section << "]\n";
      current = section;
    }
    out << key.substr(dot == std::string::npos ? 0 : dot + 1) << " = " << render(value) << "\n";
  }
  return out.str();
}

}  // namespace mp::core
