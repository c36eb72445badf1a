// Reads every #include "X/..." under src/ and fails on a dependency arrow docs/architecture.md does
// not draw, or on X/detail/ used outside X (docs/style.md §1).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>

#include "support/files.h"

namespace {
namespace fs = std::filesystem;

// Direct dependencies allowed per library (docs/architecture.md "Layout"); their own dependencies
// follow.
const std::map<std::string, std::set<std::string>>& arrows() {
  static const std::map<std::string, std::set<std::string>> direct = {
      {"core", {}},
      {"io", {"core"}},
      {"body", {"io"}},
      {"data", {"body"}},
      {"models", {"data"}},
      {"train", {"models"}},
      {"physics", {"body"}},
      {"infer", {"models", "physics"}},
      {"eval", {"infer"}},
      {"export", {"infer"}},
      {"live", {"infer"}},
      {"view", {"eval"}},
      {"api", {"infer"}},
      {"cli", {"train", "eval", "export", "infer", "physics", "data", "live", "view"}},
  };
  return direct;
}

std::set<std::string> reachable(const std::string& lib) {
  std::set<std::string> out{lib};
  std::vector<std::string> todo{lib};
  while (!todo.empty()) {
    const std::string next = todo.back();
    todo.pop_back();
    const auto it = arrows().find(next);
    if (it == arrows().end()) continue;
    for (const auto& dep : it->second) {
      if (out.insert(dep).second) todo.push_back(dep);
    }
  }
  return out;
}

TEST(Layering, IncludesFollowTheDesignArrows) {
  const fs::path src = fs::path(mp::testing::source_dir()) / "src";
  ASSERT_TRUE(fs::is_directory(src)) << src;
  const std::regex include_re(R"re(^\s*#\s*include\s+"([a-z_]+)/([^"]+)")re");
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(src)) {
    if (!entry.is_regular_file()) continue;
    const auto ext = entry.path().extension();
    if (ext != ".h" && ext != ".cpp") continue;
    const std::string lib = fs::relative(entry.path(), src).begin()->string();
    ASSERT_TRUE(arrows().count(lib))
        << "folder src/" << lib << " is not a library of docs/architecture.md";
    const auto allowed = reachable(lib);
    std::ifstream in(entry.path());
    ++files;
    for (std::string line; std::getline(in, line);) {
      std::smatch m;
      if (!std::regex_search(line, m, include_re)) continue;
      const std::string target = m[1], rest = m[2];
      EXPECT_TRUE(allowed.count(target)) << entry.path() << " includes " << target << "/" << rest
                                         << ": " << lib << " may not depend on " << target;
      if (rest.rfind("detail/", 0) == 0) {
        EXPECT_EQ(target, lib) << entry.path() << " uses " << target << "/detail/ from outside "
                               << target;
      }
    }
  }
  EXPECT_GT(files, 20);
}

}  // namespace
