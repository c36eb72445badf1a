// Runs the built `mobileposer` binary in a scratch folder and captures exit code, stdout and
// stderr (git's t/ style end-to-end tests, STYLE.md §8).
#pragma once

#include <sys/wait.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace mp::e2e {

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

// `args` is appended to the binary path as is (the caller quotes).
inline CommandResult run_cli(const std::string& args, const std::string& scratch) {
  std::filesystem::create_directories(scratch);
  const std::string out = scratch + "/.stdout", err = scratch + "/.stderr";
  const std::string command = binary() + " " + args + " >" + out + " 2>" + err + " </dev/null";
  const int status = std::system(command.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

}  // namespace mp::e2e
