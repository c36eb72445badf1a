// `cmake --install` into a prefix that is then moved, and everything run from there as a user of
// the installed tool would: demo, view and eval --html from an unrelated folder with
// MP_SOURCE_DIR unset and, where the process may (root), the source and build trees hidden
// behind empty mounts in a private mount namespace. examples/embed is built against the moved
// prefix and must write what `mobileposer stream --out` writes.
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/mount.h>
#include <unistd.h>

#include <ATen/ATen.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "io/npz.h"
#include "support/cli.h"
#include "support/errors.h"
#include "support/files.h"

namespace mp::install {
namespace {
namespace fs = std::filesystem;
using mp::testing::CommandResult;
using mp::testing::read_text;
using mp::testing::run_program_captured;
using mp::testing::source_dir;

// Hides `dir` behind an empty tmpfs for this process and its children. Needs CAP_SYS_ADMIN.
std::string hide(const std::string& dir) {
  if (mount("tmpfs", dir.c_str(), "tmpfs", MS_RDONLY, "size=4k") != 0)
    return "mount over " + dir + ": " + std::strerror(errno);
  return "";
}

class InstalledPrefix : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Outside the build tree, which is hidden below (TempDir() lies inside it), and of this
    // process's own, so a second build's install suite can run at the same time.
    root_ =
        (fs::temp_directory_path() / ("mobileposer_install_" + std::to_string(getpid()))).string();
    fs::remove_all(root_);
    fs::create_directories(root_ + "/work");
    const std::string staged = root_ + "/staged";
    const auto installed = run_program_captured(
        {MP_CMAKE_COMMAND, "--install", MP_BUILD_DIR, "--prefix", staged}, root_ + "/logs/install");
    ASSERT_EQ(installed.exit_code, 0) << installed.out << installed.err;
    // Relocated: the prefix works wherever it is copied to, nothing in it names the old path.
    prefix_ = root_ + "/moved/elsewhere";
    fs::create_directories(root_ + "/moved");
    fs::rename(staged, prefix_);
    fs::copy(source_dir() + "/examples/embed", root_ + "/embed-src", fs::copy_options::recursive);

    // From here on nothing may come from the source or build tree.
    unsetenv("MP_SOURCE_DIR");
    unsetenv("MP_DATA_DIR");
    unsetenv("MP_BINARY");
    if (unshare(CLONE_NEWNS) != 0) {
      hidden_ = std::string("unshare: ") + std::strerror(errno);
    } else if (mount("none", "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) {
      hidden_ = std::string("private mounts: ") + std::strerror(errno);
    } else {
      // The build tree first: it may lie inside the source tree.
      hidden_ = hide(MP_BUILD_DIR);
      if (hidden_.empty()) hidden_ = hide(source_dir());
    }
    ASSERT_EQ(chdir((root_ + "/work").c_str()), 0);
  }

  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(root_, ignored);
  }

  void SetUp() override {
    if (!hidden_.empty()) std::cerr << "note: source tree not hidden (" << hidden_ << ")\n";
  }

  static CommandResult run(const std::vector<std::string>& args, const std::string& log) {
    std::vector<std::string> argv{prefix_ + "/bin/mobileposer"};
    argv.insert(argv.end(), args.begin(), args.end());
    return run_program_captured(argv, root_ + "/logs/" + log);
  }

  // The demo's outputs, made once for the tests that read them.
  static const std::string& demo() {
    static const std::string out = [] {
      const std::string dir = root_ + "/work/demo";
      const auto r =
          run({"demo", "--out", dir, "--duration-scale", "0.12", "--set", "train.epochs=1", "--set",
               "data.window=30", "--threads", "1", "--no-progress"},
              "demo");
      EXPECT_EQ(r.exit_code, 0) << r.err;
      demo_stdout_ = r.out;
      return dir;
    }();
    return out;
  }

  static bool has_three() {
    return fs::exists(prefix_ + "/share/mobileposer/web/node_modules/three/build/three.module.js");
  }

  static std::string root_, prefix_, hidden_, demo_stdout_;
};
std::string InstalledPrefix::root_, InstalledPrefix::prefix_, InstalledPrefix::hidden_,
    InstalledPrefix::demo_stdout_;

TEST_F(InstalledPrefix, HidesTheTreesWhenAllowed) {
  if (geteuid() != 0) GTEST_SKIP() << "not root: " << hidden_;
  EXPECT_EQ(hidden_, "");
  EXPECT_FALSE(fs::exists(source_dir() + "/CMakeLists.txt"));
  EXPECT_FALSE(fs::exists(std::string(MP_BUILD_DIR) + "/mobileposer"));
}

TEST_F(InstalledPrefix, HasTheLayoutOfAnInstalledTool) {
  for (const char* file :
       {"bin/mobileposer", "bin/mobileposer-convert-pickle", "share/mobileposer/configs/quick.toml",
        "share/mobileposer/configs/base.toml", "share/mobileposer/web/viewer/index.html",
        "share/mobileposer/scripts/convert_pickle.py", "include/mobileposer/mobileposer.h",
        "include/mobileposer/core/error.h", "share/doc/mobileposer/LICENSE",
        "share/doc/mobileposer/docs/method.md"}) {
    EXPECT_TRUE(fs::exists(prefix_ + "/" + file)) << file;
  }
  EXPECT_TRUE(fs::exists(prefix_ + "/lib/cmake/MobilePoser/MobilePoserConfig.cmake") ||
              fs::exists(prefix_ + "/lib64/cmake/MobilePoser/MobilePoserConfig.cmake"));
  // The public headers include only standard headers and the error type: an app never compiles
  // LibTorch through them.
  const std::regex include_line("#include\\s*([<\"])([^>\"]+)[>\"]");
  for (const char* header : {"mobileposer.h", "core/error.h"}) {
    const auto text = read_text(prefix_ + "/include/mobileposer/" + header);
    for (std::sregex_iterator it(text.begin(), text.end(), include_line), end; it != end; ++it) {
      const std::string name = (*it)[2];
      const bool standard = (*it)[1] == "<" && name.find('/') == std::string::npos &&
                            name.find('.') == std::string::npos;
      EXPECT_TRUE(standard || name == "core/error.h") << header << " includes " << name;
    }
  }
}

TEST_F(InstalledPrefix, PrintsVersionAndCommit) {
  const auto r = run({"--version"}, "version");
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_TRUE(std::regex_search(r.out, std::regex("^mobileposer [0-9]+\\.[0-9]+\\.[0-9]+ \\(commit "
                                                  "([0-9a-f]{12}(-dirty)?|unknown)\\)\n$")))
      << r.out;
}

TEST_F(InstalledPrefix, RunsTheDemoWithItsPictures) {
  const auto& dir = demo();
  for (const char* file : {"run/model.pth", "eval/metrics.md", "prediction.bvh", "prediction.npz"})
    EXPECT_TRUE(fs::exists(dir + "/" + file)) << file;
  if (!has_three()) GTEST_SKIP() << "three.js was not installed (no web/node_modules at install)";
  for (const char* page : {"eval/report.html", "view/index.html"}) {
    EXPECT_TRUE(fs::exists(dir + "/" + page)) << page;
    EXPECT_NE(demo_stdout_.find("file://" + fs::canonical(dir + "/" + page).string()),
              std::string::npos)
        << demo_stdout_;
  }
}

TEST_F(InstalledPrefix, ViewsAndReportsFromAnotherFolder) {
  const auto& dir = demo();
  if (!has_three()) GTEST_SKIP() << "three.js was not installed (no web/node_modules at install)";
  const auto view = run({"view", "--data", dir + "/test.h5", "--pred", dir + "/prediction.npz",
                         "--out", root_ + "/work/view"},
                        "view");
  ASSERT_EQ(view.exit_code, 0) << view.err;
  EXPECT_TRUE(fs::exists(root_ + "/work/view/index.html"));
  const auto eval = run({"eval", "--weights", dir + "/run/model.pth", "--data", dir + "/test.h5",
                         "--out", root_ + "/work/report", "--html", "--no-progress"},
                        "eval");
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_TRUE(fs::exists(root_ + "/work/report/report.html"));
  EXPECT_TRUE(fs::exists(root_ + "/work/report/view/index.html"));
}

TEST_F(InstalledPrefix, EmbeddedStreamEqualsStreamCommand) {
  const auto& dir = demo();
  const std::string build = root_ + "/embed-build";
  const auto configured = run_program_captured(
      // The build's own compiler: the static libraries are its objects (clang's sanitizer
      // runtime in the fuzz preset).
      {MP_CMAKE_COMMAND, "-S", root_ + "/embed-src", "-B", build, "-DCMAKE_PREFIX_PATH=" + prefix_,
       std::string("-DCMAKE_CXX_COMPILER=") + MP_CXX_COMPILER},
      root_ + "/logs/embed-configure");
  ASSERT_EQ(configured.exit_code, 0) << configured.out << configured.err;
  const auto built =
      run_program_captured({MP_CMAKE_COMMAND, "--build", build}, root_ + "/logs/embed-build");
  ASSERT_EQ(built.exit_code, 0) << built.out << built.err;

  const std::string weights = dir + "/run/model.pth", data = dir + "/test.h5";
  const std::string embedded = root_ + "/work/embed.npz", streamed = root_ + "/work/stream.npz";
  const auto app = run_program_captured(
      {build + "/embed_stream", weights, data, "1", "lw_rp", embedded}, root_ + "/logs/embed-run");
  ASSERT_EQ(app.exit_code, 0) << app.err;
  EXPECT_NE(app.out.find("wrote " + embedded), std::string::npos) << app.out;
  const auto stream = run({"stream", "--weights", weights, "--data", data, "--sequence", "1",
                           "--combo", "lw_rp", "--every", "0", "--out", streamed},
                          "stream");
  ASSERT_EQ(stream.exit_code, 0) << stream.err;

  const io::NpzReader a(embedded), b(streamed);
  ASSERT_EQ(a.keys(), b.keys());
  for (const auto& key : {"pose_local", "joints", "tran", "contact_prob", "fps"}) {
    const auto x = a.tensor(key), y = b.tensor(key);
    ASSERT_EQ(x.sizes(), y.sizes()) << key;
    EXPECT_LE((x.to(at::kDouble) - y.to(at::kDouble)).abs().max().item<double>(), 1e-5) << key;
  }
  EXPECT_GT(a.tensor("tran").size(0), 10);

  // Bad input reaches the app as mp::Error with the file named, exit 2 in this program.
  const auto bad =
      run_program_captured({build + "/embed_stream", weights, root_ + "/work/missing.h5", "0",
                            "lw_rp", root_ + "/work/bad.npz"},
                           root_ + "/logs/embed-bad");
  mp::testing::expect_bad_input(bad, "missing.h5", {root_ + "/work/bad.npz"});
}

}  // namespace
}  // namespace mp::install
