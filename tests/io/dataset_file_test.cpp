// HDF5 dataset files: round trip, attributes, incremental append, resume, and bad input.
#include "io/dataset_file.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/error.h"
#include "support/errors.h"
#include "support/python.h"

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
  const std::string path = ::testing::TempDir() + "/dataset_roundtrip.h5";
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
  const std::string path = ::testing::TempDir() + "/dataset_abandoned.h5";
  {
    DatasetWriter writer(path, attributes());
    writer.append(make_record("x", 4, 1.f));
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(DatasetFile, RejectsMisShapedRecordNamingSequenceAndField) {
  const std::string path = ::testing::TempDir() + "/dataset_bad.h5";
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
  const std::string path = ::testing::TempDir() + "/dataset_resume.h5";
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
  const std::string path = ::testing::TempDir() + "/not_a_dataset.h5";
  std::ofstream(path) << "hello";
  try {
    DatasetReader reader(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": not an HDF5 file");
  }
  EXPECT_THROW(DatasetReader(::testing::TempDir() + "/missing.h5"), Error);
}

}  // namespace
}  // namespace mp::io

// Chunked writing with compression on other threads, and files written the way other tools
// (h5py, the HDF5 C API with numpy's types) write them.
namespace mp::io {
namespace {

std::vector<SequenceRecord> several_records() {
  std::vector<SequenceRecord> records;
  for (int i = 0; i < 9; ++i)
    records.push_back(make_record("s" + std::to_string(i), 1 + (i * 5) % 7, 0.5f + i));
  return records;
}

void expect_records(const DatasetReader& reader, const std::vector<SequenceRecord>& records) {
  ASSERT_EQ(reader.num_sequences(), static_cast<int64_t>(records.size()));
  for (size_t i = 0; i < records.size(); ++i) {
    const auto back = reader.read_sequence(static_cast<int64_t>(i));
    EXPECT_EQ(back.name, records[i].name);
    EXPECT_TRUE(at::equal(back.acc, records[i].acc)) << i;
    EXPECT_TRUE(at::equal(back.ori, records[i].ori)) << i;
    EXPECT_TRUE(at::equal(back.pose, records[i].pose)) << i;
    EXPECT_TRUE(at::equal(back.joints, records[i].joints)) << i;
    EXPECT_TRUE(at::equal(back.contact, records[i].contact)) << i;
    EXPECT_TRUE(at::equal(back.shape, records[i].shape)) << i;
  }
}

// Chunks of 4 frames, so sequences straddle chunk boundaries; every compression level; chunks
// compressed by a second thread through compress_pending_chunk().
TEST(DatasetFile, WritesChunksCompressedOnOtherThreadsAtEveryLevel) {
  const auto records = several_records();
  for (int level : {0, 1, 6}) {
    SCOPED_TRACE(level);
    const std::string path =
        ::testing::TempDir() + "/dataset_chunks_" + std::to_string(level) + ".h5";
    DatasetWriterOptions options;
    options.compression_level = level;
    options.chunk_frames = 4;
    {
      DatasetWriter writer(path, attributes(), options);
      std::atomic<bool> done{false};
      std::thread helper([&] {
        while (!done) {
          if (!writer.compress_pending_chunk()) std::this_thread::yield();
        }
      });
      for (const auto& r : records) writer.append(r);
      done = true;
      helper.join();
      writer.close();
    }
    expect_records(DatasetReader(path), records);
  }
  EXPECT_THROW(DatasetWriter(::testing::TempDir() + "/x.h5", attributes(),
                             [] {
                               DatasetWriterOptions o;
                               o.compression_level = 10;
                               return o;
                             }()),
               Error);
}

TEST(DatasetFile, ResumeRewritesThePartialChunk) {
  const std::string path = ::testing::TempDir() + "/dataset_resume_chunks.h5";
  fs::remove(path);
  fs::remove(path + ".tmp");
  const auto records = several_records();
  DatasetWriterOptions options;
  options.resume = true;
  options.chunk_frames = 4;
  {
    DatasetWriter writer(path, attributes(), options);
    for (size_t i = 0; i < 4; ++i) writer.append(records[i]);  // 1+6+4+2 = 13 frames: 3 chunks + 1
  }
  {
    options.chunk_frames = 1000;  // the file's own chunking is kept
    DatasetWriter writer(path, attributes(), options);
    EXPECT_EQ(writer.num_frames(), 13);
    for (size_t i = 4; i < records.size(); ++i) writer.append(records[i]);
    writer.close();
  }
  expect_records(DatasetReader(path), records);
}

}  // namespace
}  // namespace mp::io

// Files written through the HDF5 C API with the types h5py gives numpy data: contiguous
// layout, float64 frames, int64 contact, bool (an int8 enum) present, int32 offsets,
// fixed-length (S) or variable-length strings, numeric attributes of other widths.
namespace mp::io {
namespace {

enum class Strings { kFixedAscii, kVariableUtf8, kVariableAscii };

struct ForeignFile {
  Strings names = Strings::kFixedAscii;
  Strings attributes = Strings::kFixedAscii;
  std::vector<std::string> sequence_names = {"walk/a_poses.npz", "run/b_poses.npz"};
  std::vector<int64_t> offsets = {0, 3, 7};
  bool names_as_int = false;     // bad: /sequences/names holds int32
  bool pose_rank_wrong = false;  // bad: pose stored as [N,24,9]
  int nan_frame = -1;            // bad: NaN in /frames/pose at this frame
};

hid_t string_type_of(Strings form, size_t fixed_size) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  if (form == Strings::kFixedAscii) {
    H5Tset_size(type, fixed_size);
    H5Tset_strpad(type, H5T_STR_NULLPAD);  // numpy's S: NUL-padded, not terminated
  } else {
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, form == Strings::kVariableUtf8 ? H5T_CSET_UTF8 : H5T_CSET_ASCII);
  }
  return type;
}

void write_strings(hid_t parent, const char* name, const std::vector<std::string>& values,
                   Strings form, bool attribute, bool scalar) {
  size_t width = 1;
  for (const auto& v : values) width = std::max(width, v.size());
  const hid_t type = string_type_of(form, width);
  const hsize_t count = values.size();
  const hid_t space = scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr);
  std::vector<char> fixed(width * values.size(), '\0');
  std::vector<const char*> pointers;
  for (size_t i = 0; i < values.size(); ++i) {
    std::memcpy(&fixed[i * width], values[i].data(), values[i].size());
    pointers.push_back(values[i].c_str());
  }
  const void* data =
      form == Strings::kFixedAscii ? static_cast<const void*>(fixed.data()) : pointers.data();
  if (attribute) {
    const hid_t a = H5Acreate2(parent, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, type, data);
    H5Aclose(a);
  } else {
    const hid_t d = H5Dcreate2(parent, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    H5Dclose(d);
  }
  H5Sclose(space);
  H5Tclose(type);
}

template <typename T>
void write_array(hid_t parent, const char* name, hid_t file_type, hid_t memory_type,
                 const std::vector<hsize_t>& dims, const std::vector<T>& values) {
  const hid_t space = dims.empty()
                          ? H5Screate(H5S_SCALAR)
                          : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(parent, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  H5Dclose(d);
  H5Sclose(space);
}

template <typename T>
void write_attribute(hid_t parent, const char* name, hid_t file_type, hid_t memory_type, T value) {
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(parent, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, memory_type, &value);
  H5Aclose(a);
  H5Sclose(space);
}

// h5py's bool: an enum of int8 with FALSE = 0, TRUE = 1.
hid_t bool_enum() {
  const hid_t type = H5Tenum_create(H5T_NATIVE_INT8);
  int8_t value = 0;
  H5Tenum_insert(type, "FALSE", &value);
  value = 1;
  H5Tenum_insert(type, "TRUE", &value);
  return type;
}

// Frame f of the fixture: pose = identity with pose[f][1][0][1] = f/100, acc = f + slot/10,
// contact = (f % 2, 1), tran = (f, 0, 0), joints = f.
void write_foreign_file(const std::string& path, const ForeignFile& spec) {
  const int64_t n = spec.offsets.back();
  const auto un = static_cast<hsize_t>(n);
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  write_strings(file, "format", {"mobileposer-dataset"}, spec.attributes, true, true);
  write_attribute<int32_t>(file, "version", H5T_STD_I32LE, H5T_NATIVE_INT32, 1);
  write_attribute<float>(file, "fps", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, 30.f);
  write_strings(file, "source", {"imuposer"}, spec.attributes, true, true);
  const hid_t boolean = bool_enum();
  write_attribute<int8_t>(file, "has_translation", boolean, boolean, 1);
  write_strings(file, "sensor_set", {"mobileposer"}, spec.attributes, true, true);
  write_strings(file, "body_model_sha256", {"cafe"}, spec.attributes, true, true);
  const hid_t frames = H5Gcreate2(file, "frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t sequences = H5Gcreate2(file, "sequences", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  std::vector<double> pose(n * 24 * 9, 0.0), acc(n * 15), tran(n * 3, 0.0), joints(n * 72);
  std::vector<float> ori(n * 45, 0.f);
  std::vector<int64_t> contact(n * 2);
  std::vector<int8_t> present(n * 5, 1);
  for (int64_t f = 0; f < n; ++f) {
    for (int j = 0; j < 24; ++j)
      for (int d = 0; d < 3; ++d) pose[((f * 24 + j) * 3 + d) * 3 + d] = 1.0;
    pose[((f * 24 + 1) * 3 + 0) * 3 + 1] = f / 100.0;
    for (int k = 0; k < 15; ++k) acc[f * 15 + k] = f + (k / 3) / 10.0;
    for (int s = 0; s < 5; ++s)
      for (int d = 0; d < 3; ++d) ori[((f * 5 + s) * 3 + d) * 3 + d] = 1.f;
    tran[f * 3] = static_cast<double>(f);
    for (int k = 0; k < 72; ++k) joints[f * 72 + k] = static_cast<double>(f);
    contact[f * 2] = f % 2;
    contact[f * 2 + 1] = 1;
  }
  if (spec.nan_frame >= 0) pose[spec.nan_frame * 24 * 9 + 4] = std::nan("");
  const std::vector<hsize_t> pose_dims =
      spec.pose_rank_wrong ? std::vector<hsize_t>{un, 24, 9} : std::vector<hsize_t>{un, 24, 3, 3};
  write_array(frames, "pose", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, pose_dims, pose);
  write_array(frames, "acc", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {un, 5, 3}, acc);
  write_array(frames, "ori", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {un, 5, 3, 3}, ori);
  write_array(frames, "tran", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {un, 3}, tran);
  write_array(frames, "joints", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {un, 24, 3}, joints);
  write_array(frames, "contact", H5T_STD_I64LE, H5T_NATIVE_INT64, {un, 2}, contact);
  write_array(frames, "present", boolean, boolean, {un, 5}, present);
  std::vector<int32_t> offsets(spec.offsets.begin(), spec.offsets.end());
  write_array(sequences, "offsets", H5T_STD_I32LE, H5T_NATIVE_INT32, {offsets.size()}, offsets);
  const hsize_t s = spec.offsets.size() - 1;
  if (spec.names_as_int) {
    write_array(sequences, "names", H5T_STD_I32LE, H5T_NATIVE_INT32, {4},
                std::vector<int32_t>{1, 2, 3, 4});
  } else {
    write_strings(sequences, "names", spec.sequence_names, spec.names, false, false);
  }
  std::vector<double> shape(s * 10);
  for (size_t i = 0; i < shape.size(); ++i) shape[i] = 0.25 * static_cast<double>(i);
  write_array(sequences, "shape", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {s, 10}, shape);
  H5Tclose(boolean);
  H5Gclose(sequences);
  H5Gclose(frames);
  H5Fclose(file);
}

void expect_foreign_contents(const DatasetReader& reader, const std::vector<std::string>& names) {
  EXPECT_EQ(reader.names(), names);
  EXPECT_EQ(reader.offsets(), (std::vector<int64_t>{0, 3, 7}));
  EXPECT_EQ(reader.attributes().source, "imuposer");
  EXPECT_EQ(reader.attributes().sensor_set, "mobileposer");
  EXPECT_EQ(reader.attributes().body_model_sha256, "cafe");
  EXPECT_DOUBLE_EQ(reader.attributes().fps, 30);
  EXPECT_TRUE(reader.attributes().has_translation);
  const auto second = reader.read_sequence(1);  // frames 3..6
  EXPECT_EQ(second.pose.scalar_type(), at::kFloat);
  EXPECT_FLOAT_EQ(second.pose[2][1][0][1].item<float>(), 0.05f);
  EXPECT_FLOAT_EQ(second.pose[2][5][2][2].item<float>(), 1.f);
  EXPECT_FLOAT_EQ(second.acc[0][4][2].item<float>(), 3.4f);
  EXPECT_FLOAT_EQ(second.tran[3][0].item<float>(), 6.f);
  EXPECT_TRUE(
      at::equal(second.contact, at::tensor({1, 1, 0, 1, 1, 1, 0, 1}, at::kByte).reshape({4, 2})));
  EXPECT_TRUE(at::equal(second.present, at::ones({4, 5}, at::kByte)));
  EXPECT_FLOAT_EQ(reader.shapes()[1][3].item<float>(), 3.25f);
}

TEST(DatasetFile, ReadsFixedAndVariableLengthStringsAndConvertsNumericTypes) {
  const std::vector<std::string> utf8_names = {
      "\xC3\x9C"
      "bung/a_poses.npz",
      "run/b_\xC3\xA9.npz"};
  const std::vector<std::pair<ForeignFile, std::vector<std::string>>> cases = [&] {
    std::vector<std::pair<ForeignFile, std::vector<std::string>>> out;
    ForeignFile fixed;  // numpy S strings everywhere (h5py: np.array([b'...']))
    out.emplace_back(fixed, fixed.sequence_names);
    ForeignFile utf8;  // h5py str: variable-length UTF-8
    utf8.names = Strings::kVariableUtf8;
    utf8.attributes = Strings::kVariableUtf8;
    utf8.sequence_names = utf8_names;
    out.emplace_back(utf8, utf8_names);
    ForeignFile ascii;
    ascii.names = Strings::kVariableAscii;
    ascii.attributes = Strings::kVariableAscii;
    out.emplace_back(ascii, ascii.sequence_names);
    return out;
  }();
  for (size_t c = 0; c < cases.size(); ++c) {
    SCOPED_TRACE(c);
    const std::string path = ::testing::TempDir() + "/foreign_" + std::to_string(c) + ".h5";
    write_foreign_file(path, cases[c].first);
    expect_foreign_contents(DatasetReader(path), cases[c].second);
  }
}

std::string reader_error(const std::string& path) {
  return mp::testing::bad_input_message([&] {
    DatasetReader reader(path);
    for (int64_t s = 0; s < reader.num_sequences(); ++s) reader.read_sequence(s);
  });
}

// Found by fuzzing under UBSan: a version of 1.76e159 was cast to int64_t (undefined).
TEST(DatasetFile, AHugeVersionIsBadInputNamingIt) {
  const std::string path = ::testing::TempDir() + "/huge_version.h5";
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  write_strings(file, "format", {"mobileposer-dataset"}, Strings::kFixedAscii, true, true);
  write_attribute<double>(file, "version", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1.75788e159);
  H5Fclose(file);
  EXPECT_NE(reader_error(path).find("dataset version 1.75788e+159 is not supported; expected 1"),
            std::string::npos)
      << reader_error(path);
}

TEST(DatasetFile, NamesFileDatasetAndWhatIsWrongForBadInput) {
  const std::string path = ::testing::TempDir() + "/foreign_bad.h5";
  ForeignFile spec;
  spec.names_as_int = true;
  write_foreign_file(path, spec);
  EXPECT_EQ(reader_error(path),
            path + ": /sequences/names: expected a 1-d string dataset, found int32 (4,)");
  spec = ForeignFile();
  spec.sequence_names = {"only_one.npz"};
  write_foreign_file(path, spec);
  EXPECT_EQ(
      reader_error(path),
      path +
          ": /sequences/names: expected 2 names (one per sequence of /sequences/offsets), found 1");
  spec = ForeignFile();
  spec.pose_rank_wrong = true;
  write_foreign_file(path, spec);
  EXPECT_EQ(
      reader_error(path),
      path + ": /frames/pose: expected shape [7,24,3,3], found [7,24,9] (float64 (7, 24, 9))");
}

// Our own compressed file with one chunk's deflate stream damaged, and the same file cut short.
TEST(DatasetFile, NamesCorruptChunksAndTruncatedFiles) {
  const std::string path = ::testing::TempDir() + "/dataset_corrupt.h5";
  DatasetWriterOptions options;
  options.chunk_frames = 4;
  {
    DatasetWriter writer(path, attributes(), options);
    writer.append(make_record("long", 12, 1.f));
    writer.close();
  }
  haddr_t address = 0;
  hsize_t stored = 0;
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t pose = H5Dopen2(file, "/frames/pose", H5P_DEFAULT);
    const hid_t space = H5Dget_space(pose);
    unsigned mask = 0;
    ASSERT_GE(H5Dget_chunk_info(pose, space, 1, nullptr, &mask, &address, &stored), 0);
    H5Sclose(space);
    H5Dclose(pose);
    H5Fclose(file);
  }
  ASSERT_GT(stored, 16u);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(address + stored / 2));
    const std::string junk(8, '\xFF');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  const std::string corrupt = reader_error(path);
  EXPECT_EQ(corrupt.rfind(
                path + ": /frames/pose: cannot read frames [0, 12); expected readable stored data, "
                       "found a truncated or corrupt chunk",
                0),
            0u)
      << corrupt;
  fs::resize_file(path, address + stored / 2);
  const std::string truncated = reader_error(path);
  EXPECT_EQ(truncated.rfind(path + ": cannot open HDF5 file (truncated or corrupt?)", 0), 0u)
      << truncated;
  EXPECT_NE(truncated.find("eof"), std::string::npos) << truncated;
}

}  // namespace
}  // namespace mp::io

namespace mp::io {
namespace {

// python3 with h5py and numpy (Debian python3-h5py), or "" when there is none.
const std::string& h5py_python() {
  static const std::string python = mp::testing::python_with("h5py, numpy");
  return python;
}

int run_python(const std::string& name, const std::string& script, const std::string& argument) {
  const std::string script_path = ::testing::TempDir() + "/" + name;
  std::ofstream(script_path) << script;
  return mp::testing::run_python(h5py_python(), script_path, {argument});
}

// What a user writes with h5py from numpy arrays: float64 frames, int64 contact, bool present,
// names as S strings (fixed-length) or as str (variable-length UTF-8), attributes as str/bytes.
TEST(DatasetInterop, ReadsFilesWrittenByH5py) {
  if (h5py_python().empty()) GTEST_SKIP() << "python3 with h5py not found";
  const std::string dir = ::testing::TempDir();
  ASSERT_EQ(run_python("h5py_write.py", R"(
import sys, h5py, numpy as np
n = 7
pose = np.tile(np.eye(3), (n, 24, 1, 1))
pose[:, 1, 0, 1] = np.arange(n) / 100
acc = np.arange(n)[:, None, None] + (np.arange(5) / 10)[None, :, None] + np.zeros((n, 5, 3))
contact = np.stack([np.arange(n) % 2, np.ones(n, dtype=np.int64)], 1)
for form in ('fixed', 'variable'):
    with h5py.File(sys.argv[1] + '/h5py_' + form + '.h5', 'w') as f:
        if form == 'fixed':
            f.attrs['format'] = np.bytes_(b'mobileposer-dataset')
            f.attrs['source'] = np.bytes_(b'imuposer')
            f.attrs['sensor_set'] = np.bytes_(b'mobileposer')
            f.attrs['body_model_sha256'] = np.bytes_(b'cafe')
        else:
            f.attrs['format'] = 'mobileposer-dataset'
            f.attrs['source'] = 'imuposer'
            f.attrs['sensor_set'] = 'mobileposer'
            f.attrs['body_model_sha256'] = 'cafe'
        f.attrs['version'] = 1
        f.attrs['fps'] = 30.0
        f.attrs['has_translation'] = True
        g = f.create_group('frames')
        g['pose'] = pose
        g['acc'] = acc
        g['ori'] = np.tile(np.eye(3, dtype=np.float32), (n, 5, 1, 1))
        g['tran'] = np.stack([np.arange(n), np.zeros(n), np.zeros(n)], 1)
        g['joints'] = np.zeros((n, 24, 3)) + np.arange(n)[:, None, None]
        g['contact'] = contact
        g['present'] = np.ones((n, 5), dtype=bool)
        s = f.create_group('sequences')
        s['offsets'] = np.array([0, 3, 7])
        if form == 'fixed':
            s['names'] = np.array([b'walk/a_poses.npz', b'run/b_poses.npz'])
        else:
            s['names'] = ['walk/a_poses.npz', 'run/b_poses.npz']
        s['shape'] = np.arange(20).reshape(2, 10) * 0.25
)",
                       dir),
            0);
  for (const char* form : {"fixed", "variable"}) {
    SCOPED_TRACE(form);
    expect_foreign_contents(DatasetReader(dir + "/h5py_" + std::string(form) + ".h5"),
                            {"walk/a_poses.npz", "run/b_poses.npz"});
  }
}

// Our chunks, compressed off the HDF5 pipeline, are an ordinary shuffle + deflate dataset.
TEST(DatasetInterop, H5pyReadsOurDirectlyWrittenChunks) {
  if (h5py_python().empty()) GTEST_SKIP() << "python3 with h5py not found";
  const std::string path = ::testing::TempDir() + "/ours_for_h5py.h5";
  DatasetWriterOptions options;
  options.chunk_frames = 4;
  {
    DatasetWriter writer(path, attributes(), options);
    for (const auto& r : several_records()) writer.append(r);
    writer.close();
  }
  EXPECT_EQ(run_python("h5py_read.py", R"(
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], 'r') as f:
    acc = f['frames/acc']
    assert acc.compression == 'gzip' and acc.shuffle and acc.chunks == (4, 5, 3), (acc.compression, acc.chunks)
    offsets = f['sequences/offsets'][:]
    names = [n.decode() for n in f['sequences/names'][:]]
    assert names[0] == 's0' and names[8] == 's8', names
    s = 3
    expected = np.arange((offsets[s + 1] - offsets[s]) * 15, dtype=np.float32).reshape(-1, 5, 3) + 3.5
    assert (acc[offsets[s]:offsets[s + 1]] == expected).all()
    assert (f['frames/contact'][offsets[s]:offsets[s + 1]] == [0, 1]).all()
)",
                       path),
            0);
}

}  // namespace
}  // namespace mp::io
