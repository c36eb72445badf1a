// Every citation of the documentation in the project's files names a page of docs/ and a section,
// defect or heading that page has: `docs/method.md §8.2`, `docs/method.md D3`,
// `docs/architecture.md "Layout"`. Inside docs/ pages cite each other by file name alone. No file
// cites material outside the repository. The pages themselves: docs/README.md.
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

fs::path source_root() { return mp::testing::source_dir(); }

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// What one docs page offers to cite: section numbers ("8.2", "12"), defect ids ("D3") and
// heading texts.
struct Page {
  std::set<std::string> sections, defects;
  std::vector<std::string> headings;
};

Page index_page(const std::string& text) {
  Page page;
  const std::regex heading(R"(^#{1,6}\s+(.*?)\s*$)");
  const std::regex numbered(R"(^(\d+(?:\.\d+)*)\.?\s)");
  const std::regex defect(R"(^\s*(?:[-*]\s+)?\*\*(D\d+)[.:])");
  const std::regex defect_heading(R"(^(D\d+)[.:])");
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, heading)) {
      const std::string title = m[1];
      page.headings.push_back(title);
      std::smatch n;
      if (std::regex_search(title, n, numbered)) page.sections.insert(n[1]);
      std::smatch d;
      if (std::regex_search(title, d, defect_heading)) page.defects.insert(d[1]);
    }
    if (std::regex_search(line, m, defect)) page.defects.insert(m[1]);
  }
  return page;
}

// The project's files that may cite the docs: code, tests, scripts, configs, the README and docs.
std::vector<fs::path> citing_files(const fs::path& root) {
  std::vector<fs::path> files{root / "README.md", root / "CMakeLists.txt"};
  const std::set<std::string> extensions{".h",    ".cpp", ".cmake", ".txt", ".sh",   ".py",
                                         ".toml", ".md",  ".js",    ".mjs", ".html", ".in"};
  for (const char* dir : {"src", "tests", "bench", "scripts", "configs", "docs", "examples",
                          "cmake", "web/viewer", "web/tools", ".ci"}) {
    if (!fs::is_directory(root / dir)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(root / dir)) {
      if (!entry.is_regular_file()) continue;
      const auto name = entry.path().filename().string();
      if (extensions.count(entry.path().extension().string()) || name == "run")
        files.push_back(entry.path());
    }
  }
  return files;
}

TEST(DocCitations, NameSectionsTheDocsHave) {
  const auto root = source_root();
  ASSERT_TRUE(fs::is_directory(root / "docs")) << root / "docs";
  std::map<std::string, Page> pages;
  for (const auto& entry : fs::directory_iterator(root / "docs")) {
    if (entry.path().extension() == ".md")
      pages[entry.path().filename().string()] = index_page(read_file(entry.path()));
  }
  for (const char* required :
       {"method.md", "physics.md", "formats.md", "architecture.md", "style.md", "README.md"}) {
    EXPECT_TRUE(pages.count(required)) << "docs/" << required << " is missing";
  }

  // `docs/<page>.md` (or, inside docs/, `<page>.md`), optionally followed by §N.M[–…], Dn or
  // "Heading". Section lists like "§4.3, §4.4" and "D1–D4" are checked item by item.
  const std::regex citation(
      R"re((docs/)?\b([a-z][a-z0-9_-]*)\.md\b((?:\s*(?:§\s?\d+(?:\.\d+)*|D\d+)(?:\s*(?:,|and|–|-|/)\s*(?:§\s?\d+(?:\.\d+)*|D\d+))*)|\s+"([^"]+)")?)re");
  const std::regex item(R"(§\s?(\d+(?:\.\d+)*)|(D\d+))");
  int checked = 0;
  for (const auto& file : citing_files(root)) {
    // This file names the pages it requires and the old names it rejects.
    if (file.filename() == "doc_citations_test.cpp") continue;
    const bool in_docs = fs::relative(file, root).begin()->string() == "docs";
    const auto text = read_file(file);
    const auto where = fs::relative(file, root).string();
    // Spelled in pieces so that no file of the project holds the path itself.
    const std::string beside = std::string("..") + "/shared";
    EXPECT_EQ(text.find(beside), std::string::npos) << where << " cites " << beside;
    for (const char* old_name : {"DESIGN.md", "STYLE.md"}) {
      EXPECT_EQ(text.find(old_name), std::string::npos)
          << where << " cites " << old_name << " (now docs/architecture.md, docs/style.md)";
    }
    for (std::sregex_iterator it(text.begin(), text.end(), citation), end; it != end; ++it) {
      const auto& m = *it;
      const std::string page = m[2].str() + ".md";
      if (!pages.count(page)) {
        // Only names of our docs pages are citations; other .md files (README.md of a folder,
        // a package's CHANGELOG.md) are not, unless written as docs/<name>.md outside docs/
        // (docs/style.md names other projects' docs/ files as examples).
        if (m[1].matched && !in_docs)
          ADD_FAILURE() << where << ": docs/" << page << " does not exist";
        continue;
      }
      if (!m[1].matched && !in_docs && page != "README.md") {
        ADD_FAILURE() << where << ": cites " << page << " without docs/: " << m.str();
        continue;
      }
      ++checked;
      const auto& target = pages.at(page);
      const std::string refs = m[3];
      for (std::sregex_iterator r(refs.begin(), refs.end(), item), rend; r != rend; ++r) {
        if ((*r)[1].matched) {
          EXPECT_TRUE(target.sections.count((*r)[1]))
              << where << ": " << m.str() << ": docs/" << page << " has no section " << (*r)[1];
        } else {
          EXPECT_TRUE(target.defects.count((*r)[2]))
              << where << ": " << m.str() << ": docs/" << page << " has no defect " << (*r)[2];
        }
      }
      if (m[4].matched) {
        bool found = false;
        for (const auto& heading : target.headings) found = found || heading.rfind(m[4], 0) == 0;
        EXPECT_TRUE(found) << where << ": " << m.str() << ": docs/" << page
                           << " has no heading starting \"" << m[4] << "\"";
      }
    }
  }
  EXPECT_GT(checked, 200) << "fewer citations than the code has: is the pattern still right?";
}

}  // namespace
