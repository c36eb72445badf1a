// `body --export` writes the built-in body in the SMPL npz layout; `synth --body-model` reads it
// back and gives the same data as the built-in body.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "io/dataset_file.h"
#include "support/cli.h"
#include "support/errors.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::expect_bad_input;
using mp::testing::run_cli;

TEST(BodyE2E, ExportedBuiltinBodySynthesizesIdentically) {
  const std::string dir = ::testing::TempDir() + "/body_e2e";
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto r = run_cli("body --export " + dir + "/builtin.npz", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("body model builtin: 1318 vertices"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + dir + "/builtin.npz"), std::string::npos);
  EXPECT_NE(r.out.find("| left_thigh"), std::string::npos);

  ASSERT_EQ(
      run_cli("motions --out " + dir + "/amass --clips walking,jumping --duration-scale 0.2", dir)
          .exit_code,
      0);
  ASSERT_EQ(run_cli("synth --amass " + dir + "/amass --out " + dir + "/a.h5 --no-progress", dir)
                .exit_code,
            0);
  r = run_cli("synth --amass " + dir + "/amass --out " + dir + "/b.h5 --body-model " + dir +
                  "/builtin.npz --no-progress",
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const io::DatasetReader a(dir + "/a.h5"), b(dir + "/b.h5");
  ASSERT_EQ(a.num_frames(), b.num_frames());
  EXPECT_TRUE(at::allclose(a.read_frames("acc", 0, a.num_frames()),
                           b.read_frames("acc", 0, b.num_frames()), 1e-5, 1e-4));
  EXPECT_NE(a.attributes().body_model_sha256,
            b.attributes().body_model_sha256);  // the file's own hash
}

TEST(BodyE2E, MissingModelFileIsBadInput) {
  const std::string dir = ::testing::TempDir() + "/body_e2e_bad";
  fs::create_directories(dir);
  const auto r = run_cli("body --body-model " + dir + "/nope.npz", dir);
  expect_bad_input(r, "error: " + dir + "/nope.npz: ");
}

}  // namespace
}  // namespace mp::e2e
