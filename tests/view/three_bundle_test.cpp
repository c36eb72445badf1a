// The ES-module -> classic-script join of three.js: on a fake build of the same layout, run in
// node; on the pinned three.js when web/node_modules is installed; unknown layouts rejected.
#include "view/detail/three_bundle.h"
#include "support/files.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/error.h"
#include "core/process.h"
#include "view/view_fixtures.h"

namespace mp::view {
namespace {

namespace fs = std::filesystem;

using mp::testing::source_dir;

bool have_node() { return core::program_succeeds({"node", "--version"}); }

// Runs `script` (a classic script) in node with a bare `window` and prints `expression`.
std::string run_in_node(const std::string& script, const std::string& expression) {
  const std::string dir = ::testing::TempDir() + "/three_bundle";
  fs::create_directories(dir);
  testing::write_text(dir + "/three.js", script);
  testing::write_text(dir + "/run.js",
                      "global.window = {};\nrequire('vm').runInThisContext(require('fs')."
                      "readFileSync(process.argv[2], 'utf8'));\nconsole.log(" +
                          expression + ");\n");
  const int status = core::run_program({"node", dir + "/run.js", dir + "/three.js"},
                                       {dir + "/out.txt", dir + "/out.txt"});
  std::ifstream in(dir + "/out.txt");
  std::stringstream s;
  s << in.rdbuf();
  return (status == 0 ? "" : "exit " + std::to_string(status) + ": ") + s.str();
}

TEST(ThreeClassicScript, DefinesEveryExportOfTheFakeBuild) {
  const auto script = detail::three_classic_script(testing::kFakeCore, testing::kFakeModule);
  EXPECT_EQ(script.find("\nexport {"), std::string::npos);
  EXPECT_EQ(script.find("\nimport {"), std::string::npos);
  EXPECT_NE(script.find("@license fake"), std::string::npos);  // the licence header stays
  if (!have_node()) GTEST_SKIP() << "node not installed";
  // WebGLRenderer.sum() = plus(1, 2) + Vector3(4).x: the renamed import reaches the core's add.
  EXPECT_EQ(run_in_node(script,
                        "JSON.stringify(Object.keys(window.THREE).sort()), "
                        "new window.THREE.WebGLRenderer().sum(), window.THREE.REVISION"),
            "[\"REVISION\",\"Vector3\",\"WebGLRenderer\"] 7 187\n");
}

TEST(ThreeClassicScript, RejectsALayoutItDoesNotKnow) {
  const std::string extra = std::string(testing::kFakeModule) + "export default 3;\n";
  EXPECT_THROW(detail::three_classic_script(testing::kFakeCore, extra), Error);
  EXPECT_THROW(detail::three_classic_script("const a = 1;\n", testing::kFakeModule), Error);
  try {
    detail::three_classic_script(testing::kFakeCore, "export { a };\n");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kInternal);
    EXPECT_NE(std::string(e.what()).find("three.module.js"), std::string::npos) << e.what();
  }
}

TEST(ThreeClassicScript, JoinsThePinnedThreeBuild) {
  const fs::path build = fs::path(source_dir()) / "web" / "node_modules" / "three" / "build";
  if (!fs::exists(build / "three.module.js")) GTEST_SKIP() << "web/node_modules not installed";
  if (!have_node()) GTEST_SKIP() << "node not installed";
  const auto read = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  const auto script =
      detail::three_classic_script(read(build / "three.core.js"), read(build / "three.module.js"));
  EXPECT_EQ(run_in_node(script,
                        "window.THREE.REVISION, typeof window.THREE.WebGLRenderer, "
                        "typeof window.THREE.InstancedMesh, new window.THREE.Vector3(1, 2, 2)."
                        "length()"),
            "187 function function 3\n");
}

}  // namespace
}  // namespace mp::view
