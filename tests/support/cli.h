// Test support shared by the e2e, live and install tests: runs the built `mobileposer` binary in a
// scratch folder and captures exit code, stdout and stderr (git's t/ style end-to-end tests,
// docs/style.md §8). No shell is involved: arguments reach the binary as given, so paths with
// spaces or quotes are tested as users pass them.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/process.h"

namespace mp::testing {

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

inline std::string binary() {
  const char* path = std::getenv("MP_BINARY");
  return path ? path : MP_DEFAULT_BINARY;
}

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Words of `args` split at spaces; '...' or "..." keep spaces inside one word (no escapes, no
// expansion). For the many calls whose arguments are plain words.
inline std::vector<std::string> split_words(const std::string& args) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  char quote = 0;
  for (const char c : args) {
    if (quote != 0) {
      if (c == quote) {
        quote = 0;
      } else {
        word += c;
      }
    } else if (c == '\'' || c == '"') {
      quote = c;
      in_word = true;
    } else if (c == ' ' || c == '\t' || c == '\n') {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else {
      word += c;
      in_word = true;
    }
  }
  if (in_word) words.push_back(word);
  return words;
}

// Runs `program args...` with stdin from /dev/null and both outputs captured in files under
// `scratch`. merge_streams: one stream, in the order written (a shell's 2>&1), all in `out`.
inline CommandResult run_program_captured(const std::vector<std::string>& argv,
                                          const std::string& scratch, bool merge_streams = false) {
  std::filesystem::create_directories(scratch);
  const std::string out = scratch + "/.stdout";
  const std::string err = merge_streams ? out : scratch + "/.stderr";
  CommandResult r;
  r.exit_code = core::run_program(argv, {out, err, "/dev/null"});
  r.out = read_text(out);
  if (!merge_streams) r.err = read_text(err);
  return r;
}

inline CommandResult run_cli(const std::vector<std::string>& args, const std::string& scratch) {
  std::vector<std::string> argv = {binary()};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_program_captured(argv, scratch);
}

inline CommandResult run_cli(const std::string& args, const std::string& scratch) {
  return run_cli(split_words(args), scratch);
}

}  // namespace mp::testing
