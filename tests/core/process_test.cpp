// run_program: arguments and paths with spaces reach the program unchanged, redirects, exit
// status and signals, and a clear error for a missing program.
#include "core/process.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/error.h"

namespace mp::core {
namespace {
namespace fs = std::filesystem;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// A folder and a script whose paths both contain spaces (and a quote), which a shell command
// built by concatenation would split.
class RunProgram : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir() + "/run program's dir";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    script_ = dir_ + "/print args.sh";
    std::ofstream(script_) << "#!/bin/sh\nfor a in \"$@\"; do echo \"<$a>\"; done\n"
                           << "echo to-stderr >&2\nexit \"${EXIT_WITH:-0}\"\n";
    fs::permissions(script_, fs::perms::owner_all);
  }
  std::string dir_, script_;
};

TEST_F(RunProgram, PassesArgumentsWithSpacesAndRedirectsOutput) {
  const std::string out = dir_ + "/stdout file.txt", err = dir_ + "/stderr file.txt";
  EXPECT_EQ(run_program({script_, "a b", "it's", "$HOME", ""}, {out, err}), 0);
  EXPECT_EQ(read_text(out), "<a b>\n<it's>\n<$HOME>\n<>\n");
  EXPECT_EQ(read_text(err), "to-stderr\n");
  EXPECT_EQ(run_program({script_, "one"}, {out, out}), 0);
  EXPECT_EQ(read_text(out), "<one>\nto-stderr\n");
}

TEST_F(RunProgram, ReadsStdinFromAFile) {
  const std::string in = dir_ + "/stdin file.txt", out = dir_ + "/out.txt";
  std::ofstream(in) << "line one\nline two\n";
  RunOptions options;
  options.stdout_path = out;
  options.stdin_path = in;
  EXPECT_EQ(run_program({"sh", "-c", "wc -l"}, options), 0);
  EXPECT_EQ(read_text(out), "2\n");
  options.stdin_path = "/dev/null";
  EXPECT_EQ(run_program({"sh", "-c", "cat; echo end"}, options), 0);
  EXPECT_EQ(read_text(out), "end\n");
  options.stdin_path = dir_ + "/missing.txt";
  EXPECT_THROW(run_program({"sh", "-c", "true"}, options), Error);
}

TEST_F(RunProgram, ReturnsTheExitStatusAndSignal) {
  const std::string out = dir_ + "/out.txt";
  EXPECT_EQ(run_program({"sh", "-c", "exit 3"}), 3);
  EXPECT_EQ(run_program({"sh", "-c", "kill -TERM $$"}), 128 + 15);
  // Found on PATH by name, output discarded.
  EXPECT_EQ(run_program({"sh", script_, "x"}, {"/dev/null", "/dev/null"}), 0);
  EXPECT_EQ(run_program({"sh", "-c", "echo \"$0\" \"$1\"", "zero arg", "one arg"}, {out, ""}), 0);
  EXPECT_EQ(read_text(out), "zero arg one arg\n");
}

TEST_F(RunProgram, NamesAMissingProgram) {
  const std::string missing = dir_ + "/no such program";
  try {
    run_program({missing, "x"});
    FAIL() << "ran a missing program";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    EXPECT_EQ(std::string(e.what()), "cannot run '" + missing + "': No such file or directory");
  }
  EXPECT_THROW(run_program({"mobileposer-no-such-program"}), Error);
  EXPECT_THROW(run_program({"sh", "-c", "true"}, {dir_ + "/missing dir/out.txt", ""}), Error);
}

TEST_F(RunProgram, ProbesWhetherAProgramExistsAndSucceeds) {
  EXPECT_TRUE(program_exists("sh"));
  EXPECT_TRUE(program_exists(script_));
  EXPECT_FALSE(program_exists(dir_ + "/no such program"));
  EXPECT_FALSE(program_exists("mobileposer-no-such-program"));
  EXPECT_FALSE(program_exists(dir_));  // a folder is not a program
  EXPECT_TRUE(program_succeeds({"sh", "-c", "true"}));
  EXPECT_FALSE(program_succeeds({"sh", "-c", "false"}));
  EXPECT_FALSE(program_succeeds({"mobileposer-no-such-program"}));
}

}  // namespace
}  // namespace mp::core
