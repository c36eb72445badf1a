// AtomicFile leaves nothing behind unless committed.
#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace mp::core {
namespace {
namespace fs = std::filesystem;

TEST(AtomicFile, RemovesTempFileWhenNotCommitted) {
  const std::string path = testing::TempDir() + "/atomic_a.txt";
  fs::remove(path);
  {
    AtomicFile file(path);
    std::ofstream(file.temp_path()) << "partial";
    EXPECT_TRUE(fs::exists(file.temp_path()));
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(AtomicFile, CommitRenamesOverDestination) {
  const std::string path = testing::TempDir() + "/atomic_b.txt";
  std::ofstream(path) << "old";
  {
    AtomicFile file(path);
    std::ofstream(file.temp_path()) << "new";
    file.commit();
  }
  std::ifstream in(path);
  std::string text;
  in >> text;
  EXPECT_EQ(text, "new");
}

TEST(AtomicFile, RejectsMissingFolder) {
  EXPECT_THROW(AtomicFile("/nonexistent_dir_xyz/out.h5"), Error);
}

}  // namespace
}  // namespace mp::core
