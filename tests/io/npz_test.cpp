// NpzReader/NpzWriter and the zip layer: round trips (stored and deflated), errors, the
// zip64-in-local-header-only layout of numpy >= 1.24, and interoperability with real numpy.
#include "io/npz.h"

#include <ATen/ops/arange.h>
#include <ATen/ops/equal.h>
#include <ATen/ops/tensor.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/detail/zip.h"
#include "support/errors.h"
#include "support/python.h"

namespace mp::io {
namespace {
namespace fs = std::filesystem;

std::string temp_path(const std::string& name) { return ::testing::TempDir() + "/" + name; }

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
}

using mp::testing::bad_input_message;

uint32_t crc32(const std::vector<uint8_t>& data) {  // zip's CRC-32, polynomial 0xEDB88320
  uint32_t crc = 0xFFFFFFFF;
  for (uint8_t byte : data) {
    crc ^= byte;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320 & (0 - (crc & 1)));
  }
  return ~crc;
}

void put(std::vector<uint8_t>& out, uint64_t value, int bytes) {
  for (int b = 0; b < bytes; ++b) out.push_back(static_cast<uint8_t>(value >> (8 * b)));
}

void write_sample(const std::string& path, bool compress) {
  NpzWriter writer(path, compress);
  writer.add("poses", at::arange(12, at::kDouble).reshape({3, 4}).div(4));
  writer.add("ids", at::arange(-2, 3, at::kLong));
  writer.add("counts", at::arange(5, at::kInt));
  writer.add("weights", at::arange(6, at::kFloat).reshape({2, 3}));
  writer.add("pixels", at::arange(250, 256, at::kLong).to(at::kByte));
  writer.add("mask", at::arange(4, at::kLong).remainder(2).to(at::kBool));
  writer.add("nested/path", at::arange(2, at::kFloat));
  writer.add_string("gender", "male");
  writer.add_string("label", "female", true);
  writer.close();
}

void expect_sample(const NpzReader& reader) {
  EXPECT_EQ(reader.keys(), (std::vector<std::string>{"counts", "gender", "ids", "label", "mask",
                                                     "nested/path", "pixels", "poses", "weights"}));
  EXPECT_TRUE(reader.has("poses"));
  EXPECT_FALSE(reader.has("trans"));
  EXPECT_TRUE(
      at::equal(reader.tensor("poses"), at::arange(12, at::kDouble).reshape({3, 4}).div(4)));
  EXPECT_TRUE(at::equal(reader.tensor("ids"), at::arange(-2, 3, at::kLong)));
  EXPECT_EQ(reader.tensor("counts").scalar_type(), at::kInt);
  EXPECT_EQ(reader.tensor("pixels").scalar_type(), at::kByte);
  EXPECT_EQ(reader.tensor("pixels")[5].item<uint8_t>(), 255);
  EXPECT_EQ(reader.tensor("mask").scalar_type(), at::kBool);
  EXPECT_EQ(reader.tensor("mask").sum().item<int64_t>(), 2);
  const at::Tensor f = reader.float_tensor("poses");
  EXPECT_EQ(f.scalar_type(), at::kFloat);
  EXPECT_EQ(f[2][3].item<float>(), 2.75f);
  EXPECT_EQ(reader.read("nested/path").numel(), 2);
  EXPECT_EQ(reader.read("gender").to_string(), "male");
  EXPECT_EQ(reader.read("gender").dtype, DType::kUnicode);
  EXPECT_EQ(reader.read("label").to_string(), "female");
  EXPECT_EQ(reader.read("label").dtype, DType::kBytes);
}

TEST(Npz, RoundTripsStoredAndDeflatedMembers) {
  for (bool compress : {false, true}) {
    const std::string path = temp_path(compress ? "npz_deflated.npz" : "npz_stored.npz");
    write_sample(path, compress);
    EXPECT_FALSE(fs::exists(path + ".tmp"));
    expect_sample(NpzReader(path));
    // Compression method of the first local header (offset 8): 0 stored, 8 deflate.
    const std::vector<uint8_t> bytes = read_bytes(path);
    EXPECT_EQ(bytes[8], compress ? 8 : 0);
  }
  // The same content gives the same bytes (fixed member times).
  write_sample(temp_path("npz_again.npz"), false);
  EXPECT_EQ(read_bytes(temp_path("npz_again.npz")), read_bytes(temp_path("npz_stored.npz")));
}

TEST(NpzWriter, LeavesNothingWithoutCloseAndRejectsDuplicates) {
  const std::string path = temp_path("npz_unclosed.npz");
  fs::remove(path);
  {
    NpzWriter writer(path);
    writer.add("a", at::arange(3, at::kFloat));
    EXPECT_NE(bad_input_message([&] {
                writer.add("a", at::arange(2, at::kFloat));
              }).find("a.npy: added twice"),
              std::string::npos);
    EXPECT_THROW(writer.add("", at::arange(2, at::kFloat)), Error);
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_THROW(NpzWriter(temp_path("no_such_dir/x.npz")), Error);
  // An archive without members is valid (np.savez() with no arrays).
  NpzWriter empty(temp_path("npz_empty.npz"));
  empty.close();
  EXPECT_TRUE(NpzReader(temp_path("npz_empty.npz")).keys().empty());
}

TEST(NpzReader, ReportsMissingKeysObjectArraysAndNonZipFiles) {
  const std::string path = temp_path("npz_errors.npz");
  {
    NpzWriter writer(path);
    writer.add("poses", at::arange(3, at::kFloat));
    // An object array: numpy pickles the payload (docs/formats.md §7).
    const std::string header = "{'descr': '|O', 'fortran_order': False, 'shape': (1,), }";
    std::vector<uint8_t> object = {
        0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, static_cast<uint8_t>(header.size()), 0};
    object.insert(object.end(), header.begin(), header.end());
    object.insert(object.end(), {0x80, 3, ']', 'q', 0, '.'});
    writer.add_npy("names", object);
    writer.close();
  }
  const NpzReader reader(path);
  EXPECT_EQ(reader.path(), path);
  EXPECT_EQ(bad_input_message([&] { reader.read("trans"); }),
            path + ": trans: missing; found keys [names, poses]");
  EXPECT_EQ(bad_input_message([&] {
              reader.read("names");
            }).rfind(path + ": names: object arrays (|O) are not supported", 0),
            0u);
  EXPECT_EQ(bad_input_message([&] { reader.tensor("names"); }).rfind(path + ": names: ", 0), 0u);

  const std::string garbage = temp_path("npz_garbage.npz");
  write_bytes(garbage, {'n', 'o', 't', ' ', 'a', ' ', 'z', 'i', 'p'});
  EXPECT_EQ(
      bad_input_message([&] { NpzReader r(garbage); }).rfind(garbage + ": not a zip/npz file (", 0),
      0u);
  EXPECT_EQ(bad_input_message([&] { NpzReader r(temp_path("npz_missing.npz")); }),
            temp_path("npz_missing.npz") + ": cannot read: no such file");
}

TEST(ZipReader, ReadsZip64ExtraFieldInLocalHeaderOnly) {
  // numpy >= 1.24 writes members with force_zip64: local sizes 0xFFFFFFFF plus a 20-byte zip64
  // extra field, while the central directory has plain sizes and no extra (docs/formats.md §1.3).
  const std::vector<std::pair<std::string, std::vector<uint8_t>>> members = {
      {"a.npy", encode_npy(at::arange(5, at::kDouble))},
      {"b.npy", encode_npy_strings({"female"}, true)}};
  std::vector<uint8_t> zip, central;
  for (const auto& [name, data] : members) {
    const uint64_t offset = zip.size();
    const uint32_t crc = crc32(data);
    put(zip, 0x04034b50, 4);
    put(zip, 45, 2);    // version needed: zip64
    put(zip, 0, 2);     // flags
    put(zip, 0, 2);     // stored
    put(zip, 0, 2);     // time
    put(zip, 0x21, 2);  // date 1980-01-01
    put(zip, crc, 4);
    put(zip, 0xFFFFFFFF, 4);
    put(zip, 0xFFFFFFFF, 4);
    put(zip, name.size(), 2);
    put(zip, 20, 2);
    zip.insert(zip.end(), name.begin(), name.end());
    put(zip, 0x0001, 2);  // zip64 extended information
    put(zip, 16, 2);
    put(zip, data.size(), 8);
    put(zip, data.size(), 8);
    zip.insert(zip.end(), data.begin(), data.end());

    put(central, 0x02014b50, 4);
    put(central, 45, 2);
    put(central, 45, 2);
    put(central, 0, 2);
    put(central, 0, 2);
    put(central, 0, 2);
    put(central, 0x21, 2);
    put(central, crc, 4);
    put(central, data.size(), 4);
    put(central, data.size(), 4);
    put(central, name.size(), 2);
    put(central, 0, 2);  // no extra field here
    put(central, 0, 2);  // comment
    put(central, 0, 2);  // disk
    put(central, 0, 2);  // internal attributes
    put(central, 0, 4);  // external attributes
    put(central, offset, 4);
    central.insert(central.end(), name.begin(), name.end());
  }
  const uint64_t central_offset = zip.size();
  zip.insert(zip.end(), central.begin(), central.end());
  put(zip, 0x06054b50, 4);
  put(zip, 0, 4);  // disk numbers
  put(zip, members.size(), 2);
  put(zip, members.size(), 2);
  put(zip, central.size(), 4);
  put(zip, central_offset, 4);
  put(zip, 0, 2);
  const std::string path = temp_path("npz_zip64_local.npz");
  write_bytes(path, zip);

  const detail::ZipReader raw(path);
  EXPECT_EQ(raw.names(), (std::vector<std::string>{"a.npy", "b.npy"}));
  EXPECT_EQ(raw.read("a.npy"), members[0].second);
  const NpzReader reader(path);
  EXPECT_TRUE(at::equal(reader.tensor("a"), at::arange(5, at::kDouble)));
  EXPECT_EQ(reader.read("b").to_string(), "female");
}

// python3 with numpy (Debian python3-numpy), or "" when there is none. The first python3 on
// PATH may be another installation without numpy, so the system one is tried too.
const std::string& numpy_python() {
  static const std::string python = mp::testing::python_with("numpy");
  return python;
}

int run_python(const std::string& python, const std::string& name, const std::string& script) {
  const std::string script_path = temp_path(name);
  std::ofstream(script_path) << script;
  return mp::testing::run_python(python, script_path, {::testing::TempDir()});
}

TEST(NpzInterop, ReadsFilesWrittenByNumpy) {
  const std::string python = numpy_python();
  if (python.empty()) GTEST_SKIP() << "python3 with numpy not found";
  ASSERT_EQ(run_python(python, "npz_numpy_write.py", R"(
import sys, numpy as np
arrays = dict(
    poses=np.arange(6, dtype='<f8').reshape(2, 3) / 8,
    ids=np.array([-3, 0, 1 << 40], dtype='<i8'),
    gender=np.array('male'),
    label=np.array(b'female'),
    fortran=np.asfortranarray(np.arange(24, dtype='<i4').reshape(2, 3, 4)),
    pixels=np.array([0, 7, 255], dtype=np.uint8),
    rate=np.array(120.00004577636719),
)
assert np.isfortran(arrays['fortran'])
np.savez(sys.argv[1] + '/numpy_plain.npz', **arrays)
np.savez_compressed(sys.argv[1] + '/numpy_compressed.npz', **arrays)
)"),
            0);
  for (const char* name : {"numpy_plain.npz", "numpy_compressed.npz"}) {
    SCOPED_TRACE(name);
    const NpzReader reader(temp_path(name));
    EXPECT_EQ(reader.keys(), (std::vector<std::string>{"fortran", "gender", "ids", "label",
                                                       "pixels", "poses", "rate"}));
    EXPECT_TRUE(
        at::equal(reader.tensor("poses"), at::arange(6, at::kDouble).reshape({2, 3}).div(8)));
    EXPECT_EQ(reader.tensor("ids")[2].item<int64_t>(), int64_t{1} << 40);
    EXPECT_EQ(reader.read("gender").dtype, DType::kUnicode);
    EXPECT_EQ(reader.read("gender").to_string(), "male");
    EXPECT_EQ(reader.read("label").dtype, DType::kBytes);
    EXPECT_EQ(reader.read("label").to_string(), "female");
    EXPECT_TRUE(at::equal(reader.tensor("fortran"), at::arange(24, at::kInt).reshape({2, 3, 4})));
    EXPECT_TRUE(at::equal(reader.tensor("pixels"), at::tensor({0, 7, 255}, at::kByte)));
    EXPECT_EQ(reader.read("rate").scalar(), 120.00004577636719);
  }
}

TEST(NpzInterop, ReadsEveryNumericDtypeNumpyWritesInBothByteOrders) {
  const std::string python = numpy_python();
  if (python.empty()) GTEST_SKIP() << "python3 with numpy not found";
  ASSERT_EQ(run_python(python, "npz_numpy_dtypes.py", R"(
import sys, numpy as np
values = [0, 1, 5, 100]
arrays = {}
for t in ['b1', 'i1', 'i2', 'i4', 'i8', 'u1', 'u2', 'u4', 'u8', 'f2', 'f4', 'f8']:
    for order in '<>':
        v = [0, 1, 1, 1] if t == 'b1' else values
        arrays[t + ('_big' if order == '>' else '_little')] = np.array(v).astype(order + t).reshape(2, 2)
arrays['faces'] = np.array([[0, 1, 2], [4294967295, 3, 2]], dtype=np.uint32)
arrays['objects'] = np.array([{'a': 1}, None], dtype=object)
np.savez(sys.argv[1] + '/numpy_dtypes.npz', **arrays)
)"),
            0);
  const NpzReader reader(temp_path("numpy_dtypes.npz"));
  for (const char* type :
       {"b1", "i1", "i2", "i4", "i8", "u1", "u2", "u4", "u8", "f2", "f4", "f8"}) {
    for (const char* order : {"_little", "_big"}) {
      const std::string key = std::string(type) + order;
      SCOPED_TRACE(key);
      const at::Tensor expected = std::string(type) == "b1"
                                      ? at::tensor({0., 1., 1., 1.}).reshape({2, 2})
                                      : at::tensor({0., 1., 5., 100.}).reshape({2, 2});
      EXPECT_TRUE(at::equal(reader.read(key).to_tensor(at::kDouble), expected));
      EXPECT_TRUE(at::equal(reader.float_tensor(key), expected.to(at::kFloat)));
      if (type[0] != 'f') {
        EXPECT_TRUE(at::equal(reader.read(key).to_tensor(at::kLong), expected.to(at::kLong)));
      }
    }
  }
  EXPECT_EQ(reader.read("faces").to_tensor(at::kLong)[1][0].item<int64_t>(), 4294967295);
  try {
    reader.read("objects");
    ADD_FAILURE() << "object array read";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(
                  temp_path("numpy_dtypes.npz") + ": objects: object arrays (|O)", 0),
              0u)
        << e.what();
  }
}

TEST(NpzInterop, NumpyReadsOurFiles) {
  const std::string python = numpy_python();
  if (python.empty()) GTEST_SKIP() << "python3 with numpy not found";
  write_sample(temp_path("ours_stored.npz"), false);
  write_sample(temp_path("ours_deflated.npz"), true);
  EXPECT_EQ(run_python(python, "npz_numpy_read.py", R"(
import sys, numpy as np
for name in ('ours_stored.npz', 'ours_deflated.npz'):
    z = np.load(sys.argv[1] + '/' + name)
    assert sorted(z.files) == ['counts', 'gender', 'ids', 'label', 'mask', 'nested/path', 'pixels',
                               'poses', 'weights'], z.files
    assert z['poses'].dtype == np.float64 and (z['poses'] == np.arange(12).reshape(3, 4) / 4).all()
    assert z['ids'].dtype == np.int64 and list(z['ids']) == [-2, -1, 0, 1, 2]
    assert z['counts'].dtype == np.int32 and z['weights'].dtype == np.float32
    assert z['weights'].shape == (2, 3) and z['weights'][1, 2] == 5
    assert z['pixels'].dtype == np.uint8 and z['pixels'][5] == 255
    assert z['mask'].dtype == np.bool_ and list(z['mask']) == [False, True, False, True]
    assert z['gender'].dtype == np.dtype('<U4') and z['gender'].shape == () and z['gender'][()] == 'male'
    assert z['label'].dtype == np.dtype('S6') and z['label'][()] == b'female'
)"),
            0);
}

}  // namespace
}  // namespace mp::io
