// End to end through the real CLI: `mobileposer demo` (what scripts/demo.sh runs) on a tiny
// library: every stage runs and leaves its files, and the report covers the demo's combos.
#include <gtest/gtest.h>

#include <filesystem>

#include "support/cli.h"
#include "support/files.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::read_text;
using mp::testing::run_cli;

TEST(DemoE2E, RunsEveryStageAndWritesItsFiles) {
  const std::string dir = ::testing::TempDir() + "/demo_e2e";
  fs::remove_all(dir);
  const auto r = run_cli("demo --out " + dir + "/out --duration-scale 0.12 --set train.epochs=1 " +
                             "--set data.window=30 --threads 1 --no-progress",
                         dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* file : {"train.h5", "test.h5", "run/model.pth", "run/model.json",
                           "eval/metrics.md", "eval/combo_errors.svg", "prediction.npz"}) {
    EXPECT_TRUE(fs::exists(dir + "/out/" + file)) << file;
  }
  const auto metrics = read_text(dir + "/out/eval/metrics.json");
  for (const char* combo : {"\"lw_rp_h\"", "\"lw_rp\"", "\"rp\""}) {
    EXPECT_NE(metrics.find(combo), std::string::npos) << combo;
  }
  EXPECT_EQ(read_text(dir + "/out/prediction.bvh").rfind("HIERARCHY", 0), 0u);
  EXPECT_NE(r.err.find("demo: 6/6 done"), std::string::npos) << r.err;
  // The pictures: the HTML report (with its viewer of the worst items) and the viewer of the
  // held-out predictions, opened from the file:// paths the demo ends with.
  if (fs::exists(mp::testing::source_dir() + "/web/node_modules/three/build/three.module.js")) {
    for (const char* page : {"eval/report.html", "eval/view/index.html", "view/index.html"}) {
      EXPECT_TRUE(fs::exists(dir + "/out/" + page)) << page;
      const auto url = "file://" + fs::canonical(dir + "/out/" + page).string();
      if (std::string(page) != "eval/view/index.html") {
        EXPECT_NE(r.out.find(url), std::string::npos) << url << "\n" << r.out;
      }
    }
  }
  // --set reached the training recipe: one epoch per module.
  EXPECT_NE(r.out.find("| poser        |      1 |"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace mp::e2e
