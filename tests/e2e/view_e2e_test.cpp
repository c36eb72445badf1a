// End to end through the real CLI: random weights + a tiny dataset -> `infer` -> `view` writes a
// self-contained viewer folder that headless Chromium opens from file:// and http://127.0.0.1
// (tests/view/browser_check.js); `eval --html` adds report.html with links into its viewer; bad
// input (prediction length or sequence count, a missing sequence) gives one error line naming
// both files, exit 2 and no folder.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "support/cli.h"
#include "support/datasets.h"
#include "support/errors.h"
#include "support/files.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::CommandResult;
using mp::testing::expect_bad_input;
using mp::testing::read_text;
using mp::testing::run_cli;
using mp::testing::run_program_captured;
using mp::testing::source_dir;
using mp::testing::split_words;

class ViewE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = ::testing::TempDir() + "/view_e2e";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    at::manual_seed(5);
    models::MobilePoserNet net;
    models::save_weights(*net, dir_ + "/model.pth");
    mp::testing::write_tiny_dataset(dir_ + "/test.h5", {{40, 1}, {36, 2}});
    mp::testing::write_tiny_dataset(dir_ + "/other.h5", {{40, 1}, {30, 2}});
    mp::testing::write_tiny_dataset(dir_ + "/three.h5", {{40, 1}, {36, 2}, {20, 3}});
    const auto r = run_cli("infer --weights " + dir_ + "/model.pth --data " + dir_ +
                               "/test.h5 --combo lw_rp --out " + dir_ + "/pred.npz --no-progress",
                           dir_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  // Runs the browser check on `view_dir`; skips when chromium, node or web/node_modules is absent.
  static CommandResult browser_check(const std::string& view_dir, int64_t frames,
                                     const std::string& extra) {
    const std::string script = source_dir() + "/tests/view/browser_check.js";
    std::vector<std::string> argv = {"timeout", "300",    "node",     script,
                                     "--dir",   view_dir, "--frames", std::to_string(frames)};
    for (auto& word : split_words(extra)) argv.push_back(word);
    return run_program_captured(argv, dir_ + "/browser", /*merge_streams=*/true);
  }
  static bool have_node() { return core::program_succeeds({"node", "--version"}); }
  static std::string dir_;
};
std::string ViewE2E::dir_;

TEST_F(ViewE2E, WritesASelfContainedFolder) {
  const auto r = run_cli("view --data " + dir_ + "/test.h5 --pred " + dir_ + "/pred.npz --out " +
                             dir_ + "/view --no-progress",
                         dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + dir_ + "/view (2 sequences, 76 frames"), std::string::npos)
      << r.out;
  for (const char* f :
       {"index.html", "viewer.js", "three.js", "data/index.js", "data/item_0.js", "data/item_1.js"})
    EXPECT_TRUE(fs::is_regular_file(dir_ + "/view/" + f)) << f;
  EXPECT_FALSE(fs::exists(dir_ + "/view.tmp"));
  // The page references only files in the folder.
  const std::string page = read_text(dir_ + "/view/index.html");
  EXPECT_EQ(page.find("http"), std::string::npos);
  EXPECT_NE(page.find("<script src=\"three.js\"></script>"), std::string::npos);
  // infer recorded the combo; the data marks its slots (lw = 0, rp = 3).
  const std::string item = read_text(dir_ + "/view/data/item_0.js");
  EXPECT_NE(item.find("\"combo\":\"lw_rp\""), std::string::npos);
  EXPECT_NE(item.find("\"slots\":[0,3]"), std::string::npos);
  EXPECT_NE(item.find("\"joints_pred\":{\"offset\":"), std::string::npos);
}

TEST_F(ViewE2E, ShowsTheBodiesInHeadlessChromium) {
  if (!have_node()) GTEST_SKIP() << "node not installed";
  // With a body model file: the mesh is drawn too.
  auto r = run_cli("body --export " + dir_ + "/body.npz", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("view --data " + dir_ + "/test.h5 --pred " + dir_ + "/pred.npz --out " + dir_ +
                  "/view_mesh --body-model " + dir_ + "/body.npz --no-progress",
              dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ + "/view_mesh/data/mesh.js"));
  const auto check =
      browser_check(dir_ + "/view_mesh", 36, "--item item_1 --screenshot " + dir_ + "/viewer.png");
  if (check.exit_code == 77) GTEST_SKIP() << check.out;
  EXPECT_EQ(check.exit_code, 0) << check.out;
  EXPECT_NE(check.out.find("browser_check: file: ok (36 frames, item item_1"), std::string::npos)
      << check.out;
  EXPECT_NE(check.out.find("browser_check: http: ok (36 frames"), std::string::npos) << check.out;
}

TEST_F(ViewE2E, ShowsOneSequenceOfAOneSequencePrediction) {
  auto r =
      run_cli("infer --weights " + dir_ + "/model.pth --data " + dir_ +
                  "/test.h5 --combo rp --sequence 1 --out " + dir_ + "/pred1.npz --no-progress",
              dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("view --data " + dir_ + "/test.h5 --pred " + dir_ + "/pred1.npz --sequence 1 --out " +
                  dir_ + "/view1 --no-progress",
              dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("(1 sequence, 36 frames"), std::string::npos) << r.out;
  // The full prediction, one sequence picked.
  r = run_cli("view --data " + dir_ + "/test.h5 --pred " + dir_ + "/pred.npz --sequence 0 --out " +
                  dir_ + "/view0 --no-progress",
              dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("(1 sequence, 40 frames"), std::string::npos) << r.out;
}

TEST_F(ViewE2E, BadInputNamesBothFilesExitsTwoAndWritesNoFolder) {
  struct Case {
    std::string args, expected;
  };
  const Case cases[] = {
      // Per-sequence length differs (36 vs 30 frames in sequence 1).
      {"--data " + dir_ + "/other.h5 --pred " + dir_ + "/pred.npz",
       "sequence 1 (seq1.npz): the prediction has 36 frames, the dataset 30"},
      // Sequence count differs.
      {"--data " + dir_ + "/three.h5 --pred " + dir_ + "/pred.npz",
       "the prediction holds 2 sequences, the dataset 3"},
      // A sequence index the dataset lacks.
      {"--data " + dir_ + "/test.h5 --pred " + dir_ + "/pred.npz --sequence 5",
       "--sequence 5: out of range; the dataset has 2 sequences"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli("view " + c.args + " --out " + dir_ + "/bad_view --no-progress", dir_);
    SCOPED_TRACE(c.args);
    expect_bad_input(r, c.expected, {dir_ + "/bad_view"});
    EXPECT_NE(r.err.find(dir_ + "/pred.npz"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(".h5"), std::string::npos) << r.err;
    EXPECT_EQ(r.out, "");
  }
}

TEST_F(ViewE2E, EvalHtmlLinksIntoAViewerOfTheWorstItems) {
  const auto r =
      run_cli("eval --weights " + dir_ + "/model.pth --data " + dir_ + "/test.h5 --out " + dir_ +
                  "/report --combos lw_rp,rp --html --html-worst 1 --no-mesh "
                  "--no-progress",
              dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + dir_ + "/report/report.html"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + dir_ + "/report/view (2 items"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir_ + "/report/metrics.json"));  // eval's own files still there
  const std::string html = read_text(dir_ + "/report/report.html");
  EXPECT_NE(html.find("data-key=\"mpjpe_cm\""), std::string::npos);
  EXPECT_NE(html.find("href=\"view/index.html#item=item_0\""), std::string::npos);
  EXPECT_NE(html.find("href=\"view/index.html#item=item_1\""), std::string::npos);
  EXPECT_NE(html.find("<td>lw_rp</td>"), std::string::npos);
  if (!have_node()) GTEST_SKIP() << "node not installed";
  const std::string index = read_text(dir_ + "/report/view/data/index.js");
  // The page opens item_0, the first of "items" (keys sorted, so its "frames" comes first).
  const size_t at = index.find("\"frames\":", index.find("\"items\":["));
  ASSERT_NE(at, std::string::npos) << index;
  const int64_t frames = std::stoll(index.substr(at + 9));
  EXPECT_TRUE(frames == 40 || frames == 36) << frames;
  const auto check = browser_check(dir_ + "/report/view", frames,
                                   "--http no --report " + dir_ + "/report/report.html");
  if (check.exit_code == 77) GTEST_SKIP() << check.out;
  EXPECT_EQ(check.exit_code, 0) << check.out;
  EXPECT_NE(check.out.find("browser_check: report: ok"), std::string::npos) << check.out;
}

}  // namespace
}  // namespace mp::e2e
