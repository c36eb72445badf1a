// Running another program with an argument vector (no shell, so paths with spaces or quotes
// pass through unchanged), optionally redirecting its stdout/stderr to files. Used for probes
// such as `python -c 'import torch'`, reference scripts and node.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace mp::core {

struct RunOptions {
  RunOptions(std::string stdout_file = {}, std::string stderr_file = {},
             std::string stdin_file = {})
      : stdout_path(std::move(stdout_file)),
        stderr_path(std::move(stderr_file)),
        stdin_path(std::move(stdin_file)) {}
  // File that receives the program's stdout / stderr (created or truncated); "/dev/null" to
  // discard; empty = inherited from this process. The same path for both: one file holding
  // both streams in the order written.
  std::string stdout_path;
  std::string stderr_path;
  // File the program reads as stdin ("/dev/null": nothing to read); empty = inherited.
  std::string stdin_path;
};

// Runs `argv` (argv[0] looked up on PATH unless it contains '/') and waits for it. Returns its
// exit status (0..255), or 128 + N when signal N ended it. kBadInput "cannot run '<program>':
// <reason>" when the program is missing or not executable, or a redirect file cannot be opened.
int run_program(const std::vector<std::string>& argv, const RunOptions& options = {});

// True if `program` would be found by run_program (an executable file on PATH, or at that path
// when it contains '/').
bool program_exists(const std::string& program);

// True if `argv` runs and exits with status 0, its output discarded; false also when the
// program is missing. For availability probes (`python3 -c "import torch"`).
bool program_succeeds(const std::vector<std::string>& argv);

}  // namespace mp::core
