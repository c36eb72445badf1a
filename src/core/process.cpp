// run_program on posix_spawnp: glibc reports a failed exec as posix_spawnp's own error, so a
// missing program is an error here rather than exit status 127 from a shell.
#include "core/process.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "core/error.h"

extern char** environ;

namespace mp::core {
namespace {

// posix_spawn_file_actions_t owned for the call's duration.
class FileActions {
 public:
  FileActions() { posix_spawn_file_actions_init(&actions_); }
  ~FileActions() { posix_spawn_file_actions_destroy(&actions_); }
  FileActions(const FileActions&) = delete;
  FileActions& operator=(const FileActions&) = delete;
  posix_spawn_file_actions_t* get() { return &actions_; }

 private:
  posix_spawn_file_actions_t actions_;
};

bool is_executable_file(const std::string& path) {
  struct stat info {};
  return ::stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode) &&
         ::access(path.c_str(), X_OK) == 0;
}

}  // namespace

int run_program(const std::vector<std::string>& argv, const RunOptions& options) {
  MP_CHECK(!argv.empty() && !argv.front().empty(), "run_program: no program given");
  const std::string& program = argv.front();
  FileActions actions;
  const auto redirect = [&](int fd, const std::string& path, int flags) {
    if (path.empty()) return;
    // Checked here so a bad path is reported as such, not as a failure of the program.
    const int probe = ::open(path.c_str(), flags | O_CLOEXEC, 0644);
    if (probe < 0) {
      throw Error::bad_input("cannot run '" + program + "': " + path + ": " + std::strerror(errno));
    }
    ::close(probe);
    posix_spawn_file_actions_addopen(actions.get(), fd, path.c_str(), flags, 0644);
  };
  const int write_flags = O_WRONLY | O_CREAT | O_TRUNC;
  redirect(STDIN_FILENO, options.stdin_path, O_RDONLY);
  redirect(STDOUT_FILENO, options.stdout_path, write_flags);
  if (!options.stderr_path.empty() && options.stderr_path == options.stdout_path) {
    // One file for both, in the order written (a shell's >file 2>&1), not two truncations.
    posix_spawn_file_actions_adddup2(actions.get(), STDOUT_FILENO, STDERR_FILENO);
  } else {
    redirect(STDERR_FILENO, options.stderr_path, write_flags);
  }

  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int spawned =
      ::posix_spawnp(&pid, program.c_str(), actions.get(), nullptr, args.data(), environ);
  if (spawned != 0) {
    throw Error::bad_input("cannot run '" + program + "': " + std::strerror(spawned));
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    MP_CHECK(errno == EINTR, "waiting for '" + program + "': " + std::strerror(errno));
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

bool program_exists(const std::string& program) {
  if (program.empty()) return false;
  if (program.find('/') != std::string::npos) return is_executable_file(program);
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/local/bin:/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    if (is_executable_file((dir.empty() ? "." : dir) + "/" + program)) return true;
  }
  return false;
}

bool program_succeeds(const std::vector<std::string>& argv) {
  if (argv.empty() || !program_exists(argv.front())) return false;
  return run_program(argv, {"/dev/null", "/dev/null"}) == 0;
}

}  // namespace mp::core
