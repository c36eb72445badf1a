// HDF5 dataset files: round trip, attributes, incremental append, resume, and bad input.
#include "io/dataset_file.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace mp::io {
namespace {
namespace fs = std::filesystem;

SequenceRecord make_record(const std::string& name, int64_t frames, float base) {
  SequenceRecord r;
  r.name = name;
  r.acc = at::arange(frames * 15, at::kFloat).reshape({frames, 5, 3}) + base;
  r.ori = at::eye(3).expand({frames, 5, 3, 3}).contiguous() * base;
  r.pose = at::eye(3).expand({frames, 24, 3, 3}).contiguous();
  r.tran = at::full({frames, 3}, base);
  r.joints = at::ones({frames, 24, 3}) * base;
  r.contact = (at::arange(frames * 2).reshape({frames, 2}) % 2).to(at::kByte);
  r.present = at::ones({frames, 5}, at::kByte);
  r.shape = at::arange(10, at::kFloat) * base;
  return r;
}

DatasetAttributes attributes() {
  DatasetAttributes a;
  a.fps = 30;
  a.source = "synthetic";
  a.body_model_sha256 = "abc123";
  return a;
}

TEST(DatasetFile, RoundTripsSequencesAndAttributes) {
  const std::string path = testing::TempDir() + "/dataset_roundtrip.h5";
  {
    DatasetWriter writer(path, attributes());
    writer.append(make_record("a/one.npz", 7, 1.f));
    writer.append(make_record("b/two.npz", 3, 2.f));
    EXPECT_TRUE(fs::exists(path + ".tmp"));
    writer.close();
  }
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const DatasetReader reader(path);
  EXPECT_EQ(reader.num_sequences(), 2);
  EXPECT_EQ(reader.num_frames(), 10);
  EXPECT_EQ(reader.offsets(), (std::vector<int64_t>{0, 7, 10}));
  EXPECT_EQ(reader.names(), (std::vector<std::string>{"a/one.npz", "b/two.npz"}));
  EXPECT_EQ(reader.attributes().source, "synthetic");
  EXPECT_EQ(reader.attributes().body_model_sha256, "abc123");
  EXPECT_DOUBLE_EQ(reader.attributes().fps, 30);
  EXPECT_TRUE(reader.attributes().has_translation);
  const auto second = reader.read_sequence(1);
  const auto expected = make_record("b/two.npz", 3, 2.f);
  EXPECT_TRUE(at::equal(second.acc, expected.acc));
  EXPECT_TRUE(at::equal(second.ori, expected.ori));
  EXPECT_TRUE(at::equal(second.contact, expected.contact));
  EXPECT_TRUE(at::equal(second.shape, expected.shape));
  EXPECT_TRUE(at::equal(reader.read_frames("tran", 6, 8).select(1, 0), at::tensor({1.f, 2.f})));
}

TEST(DatasetFile, WriterWithoutCloseLeavesNothing) {
  const std::string path = testing::TempDir() + "/dataset_abandoned.h5";
  {
    DatasetWriter writer(path, attributes());
    writer.append(make_record("x", 4, 1.f));
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(DatasetFile, RejectsMisShapedRecordNamingSequenceAndField) {
  const std::string path = testing::TempDir() + "/dataset_bad.h5";
  DatasetWriter writer(path, attributes());
  auto record = make_record("seq7", 4, 1.f);
  record.ori = at::zeros({4, 5, 9});
  try {
    writer.append(record);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "seq7: ori: expected shape [4,5,3,3], found [4,5,9]");
  }
}

TEST(DatasetFile, ResumeContinuesAndKeepsFinishedSequences) {
  const std::string path = testing::TempDir() + "/dataset_resume.h5";
  fs::remove(path);
  fs::remove(path + ".tmp");
  DatasetWriterOptions options;
  options.resume = true;
  {
    DatasetWriter writer(path, attributes(), options);
    writer.append(make_record("first", 5, 1.f));
    // Interrupted: no close(); resume keeps the temp file.
  }
  EXPECT_TRUE(fs::exists(path + ".tmp"));
  {
    DatasetWriter writer(path, attributes(), options);
    EXPECT_EQ(writer.names(), (std::vector<std::string>{"first"}));
    writer.append(make_record("second", 2, 2.f));
    writer.close();
  }
  const DatasetReader reader(path);
  EXPECT_EQ(reader.names(), (std::vector<std::string>{"first", "second"}));
  EXPECT_EQ(reader.offsets(), (std::vector<int64_t>{0, 5, 7}));
  auto other = attributes();
  other.fps = 60;
  EXPECT_THROW(DatasetWriter(path, other, options), Error);
}

TEST(DatasetFile, ReaderRejectsNonDatasetFiles) {
  const std::string path = testing::TempDir() + "/not_a_dataset.h5";
  std::ofstream(path) << "hello";
  try {
    DatasetReader reader(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": not an HDF5 file");
  }
  EXPECT_THROW(DatasetReader(testing::TempDir() + "/missing.h5"), Error);
}

}  // namespace
}  // namespace mp::io
