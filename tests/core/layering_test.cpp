// Reads every #include "X/..." under src/ and bench/ and fails on a dependency arrow
// docs/architecture.md does not draw, or on X/detail/ used outside X (and bench/X/, which times X
// as tests/X/ tests it; docs/style.md §1).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/files.h"

namespace {
namespace fs = std::filesystem;

// Direct dependencies allowed per library (docs/architecture.md "Layout"); their own dependencies
// follow. Each arrow is used by an #include (EveryArrowIsUsed), so the table and the diagram say
// what the code does.
const std::map<std::string, std::set<std::string>>& arrows() {
  static const std::map<std::string, std::set<std::string>> direct = {
      {"core", {}},
      {"io", {"core"}},
      {"body", {"io"}},
      {"data", {"body"}},
      {"motion", {"data"}},
      {"models", {"body"}},
      {"train", {"models", "data"}},
      {"physics", {"body"}},
      {"infer", {"models", "physics", "data"}},
      {"eval", {"infer"}},
      {"export", {"infer"}},
      {"live", {"infer"}},
      {"view", {"eval"}},
      {"api", {"infer"}},
      {"bench", {"data", "motion", "train", "infer", "physics", "live", "export"}},  // in bench/
      {"cli", {"train", "eval", "export", "infer", "data", "motion", "live", "view", "bench"}},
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

// A source file of a library: src/<lib>/..., or bench/<room>/... of the library bench.
struct SourceFile {
  fs::path path;
  std::string lib;
  std::string timed;  // bench/<room>/: the room it times, whose detail/ it may use
};

fs::path source_root() { return fs::path(mp::testing::source_dir()); }

std::vector<SourceFile> source_files() {
  const fs::path root = source_root();
  std::vector<SourceFile> out;
  for (const std::string top : {"src", "bench"}) {
    if (!fs::is_directory(root / top)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(root / top)) {
      const auto ext = entry.path().extension();
      if (!entry.is_regular_file() || (ext != ".h" && ext != ".cpp")) continue;
      const fs::path relative = fs::relative(entry.path(), root / top);
      const std::string first = relative.begin()->string();
      if (top == "src") {
        out.push_back({entry.path(), first, ""});
      } else {
        out.push_back({entry.path(), "bench", relative.has_parent_path() ? first : ""});
      }
    }
  }
  return out;
}

const std::regex& include_re() {
  static const std::regex re(R"re(^\s*#\s*include\s+"([a-z_]+)/([^"]+)")re");
  return re;
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Layering, IncludesFollowTheDesignArrows) {
  int files = 0;
  for (const auto& file : source_files()) {
    const auto& lib = file.lib;
    ASSERT_TRUE(arrows().count(lib))
        << "folder src/" << lib << " is not a library of docs/architecture.md";
    const auto allowed = reachable(lib);
    std::ifstream in(file.path);
    ++files;
    for (std::string line; std::getline(in, line);) {
      std::smatch m;
      if (!std::regex_search(line, m, include_re())) continue;
      const std::string target = m[1], rest = m[2];
      EXPECT_TRUE(allowed.count(target)) << file.path << " includes " << target << "/" << rest
                                         << ": " << lib << " may not depend on " << target;
      if (rest.rfind("detail/", 0) == 0) {
        EXPECT_TRUE(target == lib || target == file.timed)
            << file.path << " uses " << target << "/detail/ from outside " << target;
      }
    }
  }
  EXPECT_GT(files, 20);
}

// An allowed arrow that no #include uses would let the diagram drift from the code.
TEST(Layering, EveryArrowIsUsed) {
  std::map<std::string, std::set<std::string>> used;  // lib -> libraries its files include
  for (const auto& file : source_files()) {
    std::ifstream in(file.path);
    for (std::string line; std::getline(in, line);) {
      std::smatch m;
      if (std::regex_search(line, m, include_re())) used[file.lib].insert(m[1]);
    }
  }
  for (const auto& [lib, deps] : arrows()) {
    for (const auto& dep : deps) {
      EXPECT_TRUE(used[lib].count(dep))
          << "the arrow " << lib << " -> " << dep << " is allowed, but no #include of " << lib
          << " uses " << dep << ": remove it from the table of tests/core/layering_test.cpp and "
          << "from the diagram of docs/architecture.md \"Layout\"";
    }
  }
}

// target_link_libraries follows the same arrows (docs/style.md §1): every project library a
// library links is reachable from it, and it links each of its arrows itself.
TEST(Layering, LinksFollowTheDesignArrows) {
  const std::regex link_re(R"(\bmp::([a-z_]+)\b)");
  for (const auto& [lib, deps] : arrows()) {
    const fs::path cmake = source_root() /
                           (lib == "bench" ? fs::path("bench") : fs::path("src") / lib) /
                           "CMakeLists.txt";
    ASSERT_TRUE(fs::is_regular_file(cmake)) << cmake;
    const std::string text = read_file(cmake);
    const auto allowed = reachable(lib);
    std::set<std::string> linked;
    for (std::sregex_iterator it(text.begin(), text.end(), link_re), end; it != end; ++it) {
      const std::string target = (*it)[1];
      linked.insert(target);
      EXPECT_TRUE(allowed.count(target))
          << cmake << " links mp::" << target << ": " << lib << " may not depend on " << target;
    }
    for (const auto& dep : deps) {
      EXPECT_TRUE(linked.count(dep)) << cmake << " does not link mp::" << dep << ", an arrow of "
                                     << lib << " that its #includes use";
    }
  }
}

}  // namespace
