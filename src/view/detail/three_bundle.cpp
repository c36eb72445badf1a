// Joins three.js's two ES-module build files into one classic script (see three_bundle.h).
#include "view/detail/three_bundle.h"

#include <regex>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"

namespace mp::view::detail {

namespace {

struct Specifier {
  std::string name;   // the name in the module that exports it
  std::string alias;  // the name it is bound to / exported as
};

// "a, b as c" -> {a,a}, {b,c}.
std::vector<Specifier> parse_specifiers(const std::string& list, const std::string& where) {
  std::vector<Specifier> out;
  static const std::regex item(R"(^\s*([A-Za-z_$][\w$]*)(?:\s+as\s+([A-Za-z_$][\w$]*))?\s*$)");
  size_t begin = 0;
  while (begin <= list.size()) {
    size_t end = list.find(',', begin);
    if (end == std::string::npos) end = list.size();
    const std::string part = list.substr(begin, end - begin);
    begin = end + 1;
    if (part.find_first_not_of(" \t\r\n") == std::string::npos) continue;
    std::smatch m;
    if (!std::regex_match(part, m, item)) {
      throw Error::internal(where + ": unexpected export/import specifier '" + part + "'");
    }
    out.push_back({m[1].str(), m[2].matched ? m[2].str() : m[1].str()});
  }
  return out;
}

// Finds the statement `<keyword> { ... }<tail>` starting at a line start; returns its position
// and length and the specifier list, or npos when absent. `last` picks the last occurrence.
struct Statement {
  size_t begin = std::string::npos, length = 0;
  std::string specifiers;
};
Statement find_statement(const std::string& source, const std::string& keyword,
                         const std::string& tail, bool last) {
  Statement s;
  const std::string head = keyword + " {";
  size_t pos = last ? source.rfind("\n" + head) : source.find("\n" + head);
  if (pos == std::string::npos) {
    if (source.rfind(head, 0) != 0) return s;
    pos = 0;
  } else {
    ++pos;
  }
  const size_t close = source.find('}', pos);
  if (close == std::string::npos || source.compare(close + 1, tail.size(), tail) != 0) return s;
  s.begin = pos;
  s.length = close + 1 + tail.size() - pos;
  s.specifiers = source.substr(pos + head.size(), close - pos - head.size());
  return s;
}

// No `import`/`export` statement may be left once the known ones are taken out (a line scan:
// std::regex over three's 1.4 MB would be slow).
void check_no_module_syntax(const std::string& source, const std::string& where) {
  size_t line = 0;
  while (line < source.size()) {
    size_t p = source.find_first_not_of(" \t", line);
    if (p == std::string::npos) break;
    for (const char* keyword : {"import", "export"}) {
      const size_t n = std::char_traits<char>::length(keyword);
      if (source.compare(p, n, keyword) == 0 && p + n < source.size() &&
          (source[p + n] == ' ' || source[p + n] == '{' || source[p + n] == '*')) {
        throw Error::internal(where +
                              ": an import/export statement this three.js joiner does "
                              "not know; the pinned three version (web/package.json) "
                              "changed?");
      }
    }
    const size_t next = source.find('\n', p);
    if (next == std::string::npos) break;
    line = next + 1;
  }
}

std::string object_literal(const std::vector<std::pair<std::string, std::string>>& entries) {
  std::string out = "{";
  for (size_t i = 0; i < entries.size(); ++i) {
    out += (i ? ", " : " ") + entries[i].first + ": " + entries[i].second;
  }
  return out + " }";
}

}  // namespace

std::string three_classic_script(const std::string& core_source, const std::string& module_source) {
  const std::string core_where = "three.core.js", module_where = "three.module.js";
  constexpr const char* kFrom = " from './three.core.js';";

  std::string core = core_source;
  const auto core_export = find_statement(core, "export", ";", true);
  if (core_export.begin == std::string::npos) {
    throw Error::internal(core_where + ": no final export list (three.js build layout changed?)");
  }
  std::vector<std::pair<std::string, std::string>> core_entries;
  for (const auto& s : parse_specifiers(core_export.specifiers, core_where))
    core_entries.emplace_back(s.alias, s.name);
  core.erase(core_export.begin, core_export.length);
  check_no_module_syntax(core, core_where);

  std::string module = module_source;
  const auto imports = find_statement(module, "import", kFrom, false);
  const auto reexports = find_statement(module, "export", kFrom, false);
  if (imports.begin == std::string::npos || reexports.begin == std::string::npos) {
    throw Error::internal(
        module_where +
        ": no import/export from './three.core.js' (three.js build layout changed?)");
  }
  std::vector<std::pair<std::string, std::string>> bindings, exports;
  for (const auto& s : parse_specifiers(imports.specifiers, module_where))
    bindings.emplace_back(s.name, s.alias);
  for (const auto& s : parse_specifiers(reexports.specifiers, module_where))
    exports.emplace_back(s.alias, "__threeCore." + s.name);
  // Erase the later statement first so the earlier one's position stays valid.
  const auto& first = imports.begin < reexports.begin ? imports : reexports;
  const auto& second = imports.begin < reexports.begin ? reexports : imports;
  module.erase(second.begin, second.length);
  module.erase(first.begin, first.length);
  const auto own_exports = find_statement(module, "export", ";", true);
  if (own_exports.begin == std::string::npos) {
    throw Error::internal(module_where + ": no final export list (three.js build layout changed?)");
  }
  for (const auto& s : parse_specifiers(own_exports.specifiers, module_where))
    exports.emplace_back(s.alias, s.name);
  module.erase(own_exports.begin, own_exports.length);
  check_no_module_syntax(module, module_where);

  std::string out;
  out.reserve(core.size() + module.size() + 64 * 1024);
  out +=
      "// three.js (MIT licence, see the headers below): build/three.core.js and "
      "build/three.module.js\n// joined by `mobileposer view` into one classic script that sets "
      "window.THREE.\n(function () {\n'use strict';\nconst __threeCore = (function () {\n";
  out += core;
  out += "\nreturn " + object_literal(core_entries) + ";\n})();\n";
  out += "const " + object_literal(bindings) + " = __threeCore;\n";
  out += module;
  out += "\nwindow.THREE = Object.freeze(" + object_literal(exports) + ");\n})();\n";
  return out;
}

}  // namespace mp::view::detail
