// The .npy codec: header versions and syntax, dtypes, byte order, Fortran order, strings, errors
// on malformed input, and the writer's exact layout.
#include "io/npy.h"

#include <ATen/ops/arange.h>
#include <ATen/ops/equal.h>
#include <ATen/ops/ones.h>
#include <ATen/ops/zeros.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "support/errors.h"

namespace mp::io {
namespace {

// A .npy buffer with `header` used verbatim (no padding), so tests control every byte.
std::vector<uint8_t> make_npy(const std::string& header, const std::vector<uint8_t>& data,
                              int major = 1) {
  std::vector<uint8_t> out = {0x93, 'N', 'U', 'M', 'P', 'Y', static_cast<uint8_t>(major), 0};
  const size_t length_bytes = major == 1 ? 2 : 4;
  for (size_t b = 0; b < length_bytes; ++b) out.push_back((header.size() >> (8 * b)) & 0xFF);
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

template <typename T>
std::vector<uint8_t> bytes_of(const std::vector<T>& values) {
  std::vector<uint8_t> out(values.size() * sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), values.data(), out.size());
  return out;
}

NpyArray parse(const std::vector<uint8_t>& bytes) {
  return parse_npy(bytes.data(), bytes.size(), "test.npz: x");
}

// The kBadInput message of parsing `bytes`, or "" if it parses.
std::string parse_error(const std::vector<uint8_t>& bytes) {
  return mp::testing::bad_input_message([&] { parse(bytes); });
}

const char kF8Pair[] = "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }\n";

TEST(ParseNpy, ReadsFloat64MatrixInCOrder) {
  const std::vector<double> values = {0.5, 1, 2, 3, 4, -5.25};
  const NpyArray a = parse(
      make_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }\n", bytes_of(values)));
  EXPECT_EQ(a.dtype, DType::kFloat64);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(a.item_size, 8);
  EXPECT_EQ(a.numel(), 6);
  const at::Tensor t = a.to_tensor();
  EXPECT_EQ(t.scalar_type(), at::kDouble);
  EXPECT_EQ(t.sizes().vec(), (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(t[1][2].item<double>(), -5.25);
  EXPECT_EQ(a.to_float().scalar_type(), at::kFloat);
  EXPECT_EQ(a.to_float()[0][1].item<float>(), 1.0f);
}

TEST(ParseNpy, AcceptsHeaderVersionsOneTwoAndThree) {
  const std::vector<double> values = {1.5, -2};
  for (int major : {1, 2, 3}) {
    const NpyArray a = parse(make_npy(kF8Pair, bytes_of(values), major));
    EXPECT_EQ(a.shape, (std::vector<int64_t>{2})) << major;
    EXPECT_EQ(a.to_tensor()[1].item<double>(), -2) << major;
  }
  EXPECT_NE(parse_error(make_npy(kF8Pair, bytes_of(values), 4)).find("unsupported npy version 4.0"),
            std::string::npos);
}

TEST(ParseNpy, ToleratesWhitespaceKeyOrderAndDoubleQuotes) {
  const std::vector<int32_t> values = {7, -8, 9};
  const NpyArray a =
      parse(make_npy("{ \"shape\" :( 3 , ) ,'fortran_order':False,\n  'descr'  :  '<i4'   }   \n",
                     bytes_of(values)));
  EXPECT_EQ(a.dtype, DType::kInt32);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{3}));
  EXPECT_EQ(a.to_tensor()[1].item<int32_t>(), -8);
  // Python 2 writers spell dimensions as longs.
  const NpyArray b =
      parse(make_npy("{'descr': '<i4', 'fortran_order': False, 'shape': (3L,)}", bytes_of(values)));
  EXPECT_EQ(b.shape, (std::vector<int64_t>{3}));
}

TEST(ParseNpy, ReadsZeroDimensionalScalar) {
  // AMASS dmpl_sample mocap_framerate (docs/formats.md §1.2).
  const std::vector<double> value = {120.00004577636719};
  const NpyArray a =
      parse(make_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (), }", bytes_of(value)));
  EXPECT_TRUE(a.shape.empty());
  EXPECT_EQ(a.numel(), 1);
  EXPECT_EQ(a.scalar(), 120.00004577636719);
  EXPECT_EQ(a.to_tensor().dim(), 0);
}

TEST(ParseNpy, ReadsZeroSizeArray) {
  const NpyArray a =
      parse(make_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (0, 3), }", {}));
  EXPECT_EQ(a.numel(), 0);
  EXPECT_EQ(a.to_tensor().sizes().vec(), (std::vector<int64_t>{0, 3}));
}

TEST(ParseNpy, ReordersFortranOrderToCOrder) {
  // Fortran data of A[i][j][k] = 100i + 10j + k, shape (2,3,4): i varies fastest.
  std::vector<int64_t> fortran;
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 2; ++i) fortran.push_back(100 * i + 10 * j + k);
  const NpyArray a = parse(
      make_npy("{'descr': '<i8', 'fortran_order': True, 'shape': (2, 3, 4), }", bytes_of(fortran)));
  const at::Tensor t = a.to_tensor();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 4; ++k) ASSERT_EQ(t[i][j][k].item<int64_t>(), 100 * i + 10 * j + k);
  // 1-d Fortran data is already in C order.
  const NpyArray b = parse(make_npy("{'descr': '<f8', 'fortran_order': True, 'shape': (2,), }",
                                    bytes_of(std::vector<double>{1, 2})));
  EXPECT_EQ(b.to_tensor()[1].item<double>(), 2);
}

TEST(ParseNpy, AcceptsNativeAndNotApplicableByteOrders) {
  const std::vector<float> f = {1.5f, 2.5f};
  EXPECT_EQ(parse(make_npy("{'descr': '=f4', 'fortran_order': False, 'shape': (2,)}", bytes_of(f)))
                .to_tensor()[1]
                .item<float>(),
            2.5f);
  EXPECT_EQ(
      parse(make_npy("{'descr': 'f4', 'fortran_order': False, 'shape': (2,)}", bytes_of(f))).dtype,
      DType::kFloat32);
  const std::vector<uint8_t> u = {0, 255};
  for (const char* descr : {"|u1", "<u1", "=u1"}) {
    const NpyArray a = parse(make_npy(
        std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (2,)}", u));
    EXPECT_EQ(a.to_tensor().scalar_type(), at::kByte) << descr;
    EXPECT_EQ(a.to_tensor()[1].item<uint8_t>(), 255) << descr;
  }
}

TEST(ParseNpy, ByteSwapsBigEndian) {
  // 1.0 as big-endian IEEE double: 3F F0 00 .. 00; 258 as big-endian int32: 00 00 01 02.
  const NpyArray d = parse(make_npy("{'descr': '>f8', 'fortran_order': False, 'shape': ()}",
                                    {0x3F, 0xF0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(d.scalar(), 1.0);
  const NpyArray i =
      parse(make_npy("{'descr': '>i4', 'fortran_order': False, 'shape': ()}", {0, 0, 1, 2}));
  EXPECT_EQ(i.scalar(), 258.0);
  const NpyArray s = parse(make_npy("{'descr': '>U2', 'fortran_order': False, 'shape': ()}",
                                    {0, 0, 0, 'o', 0, 0, 0, 'k'}));
  EXPECT_EQ(s.to_string(), "ok");
}

TEST(ParseNpy, NormalizesBoolBytes) {
  const NpyArray a =
      parse(make_npy("{'descr': '|b1', 'fortran_order': False, 'shape': (3,)}", {0, 1, 2}));
  const at::Tensor t = a.to_tensor();
  EXPECT_EQ(t.scalar_type(), at::kBool);
  EXPECT_EQ(t.sum().item<int64_t>(), 2);
  EXPECT_EQ(a.data[2], 1);
}

TEST(ParseNpy, DecodesFixedWidthStrings) {
  // <U4 'male' (UTF-32LE) and |S6 'female' as in the AMASS samples (docs/formats.md §1.2).
  std::vector<uint8_t> male;
  for (char c : std::string("male")) male.insert(male.end(), {static_cast<uint8_t>(c), 0, 0, 0});
  const NpyArray u =
      parse(make_npy("{'descr': '<U4', 'fortran_order': False, 'shape': (), }", male));
  EXPECT_EQ(u.dtype, DType::kUnicode);
  EXPECT_EQ(u.item_size, 16);
  EXPECT_EQ(u.to_string(), "male");
  const NpyArray s = parse(make_npy("{'descr': '|S6', 'fortran_order': False, 'shape': (), }",
                                    {'f', 'e', 'm', 'a', 'l', 'e'}));
  EXPECT_EQ(s.dtype, DType::kBytes);
  EXPECT_EQ(s.to_string(), "female");
  // Two NUL-padded |S3 values; U+00E9 and U+1F600 decode to 2- and 4-byte UTF-8.
  const NpyArray pair = parse(make_npy("{'descr': '|S3', 'fortran_order': False, 'shape': (2,)}",
                                       {'a', 0, 0, 'b', 'c', 0}));
  EXPECT_EQ(pair.to_strings(), (std::vector<std::string>{"a", "bc"}));
  const NpyArray wide = parse(make_npy("{'descr': '<U2', 'fortran_order': False, 'shape': ()}",
                                       {0xE9, 0, 0, 0, 0x00, 0xF6, 0x01, 0}));
  EXPECT_EQ(wide.to_string(), "\xC3\xA9\xF0\x9F\x98\x80");
  EXPECT_THROW(pair.to_string(), Error);  // two elements
  EXPECT_THROW(pair.to_tensor(), Error);
  EXPECT_THROW(pair.scalar(), Error);
  const NpyArray bad = parse(make_npy("{'descr': '<U1', 'fortran_order': False, 'shape': ()}",
                                      {0, 0, 0x11, 0}));  // 0x110000 is past Unicode
  EXPECT_THROW(bad.to_string(), Error);
}

TEST(ParseNpy, NumericAccessorsRejectWrongKinds) {
  const NpyArray a = parse(make_npy(kF8Pair, bytes_of(std::vector<double>{1, 2})));
  EXPECT_THROW(a.scalar(), Error);  // two elements
  EXPECT_THROW(a.to_string(), Error);
  EXPECT_THROW(a.to_strings(), Error);
  try {
    a.scalar();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "test.npz: x: expected one number, found <f8 of shape [2]");
  }
}

TEST(ParseNpy, RejectsObjectAndStructuredArraysNamingTheSource) {
  const std::string object = parse_error(
      make_npy("{'descr': '|O', 'fortran_order': False, 'shape': (2,), }", {0x80, 3, 'N', '.'}));
  EXPECT_EQ(object.rfind("test.npz: x: object arrays (|O) are not supported", 0), 0u) << object;
  const std::string structured = parse_error(
      make_npy("{'descr': [('a', '<f4'), ('b', '<i4')], 'fortran_order': False, 'shape': (1,), }",
               std::vector<uint8_t>(8)));
  EXPECT_EQ(structured.rfind("test.npz: x: structured dtypes", 0), 0u) << structured;
}

TEST(ParseNpy, RejectsMalformedInputWithClearErrors) {
  const std::vector<uint8_t> two = bytes_of(std::vector<double>{1, 2});
  const auto expect_error = [&](const std::vector<uint8_t>& bytes, const std::string& part) {
    const std::string message = parse_error(bytes);
    EXPECT_NE(message.find(part), std::string::npos)
        << "'" << message << "' lacks '" << part << "'";
    EXPECT_EQ(message.rfind("test.npz: x: ", 0), 0u) << message;
  };
  expect_error({'P', 'K', 3, 4, 0, 0, 0, 0, 0, 0, 0}, "not an npy array");
  std::vector<uint8_t> long_header = make_npy(kF8Pair, two);
  long_header[8] = 0xFF;  // header length 0x??FF > what follows
  long_header[9] = 0x7F;
  expect_error(long_header, "runs past the end");
  expect_error(make_npy(kF8Pair, bytes_of(std::vector<double>{1})), "expected 16 bytes, found 8");
  expect_error(make_npy(kF8Pair, bytes_of(std::vector<double>{1, 2, 3})),
               "expected 16 bytes, found 24");
  expect_error(make_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (-2,)}", two),
               "negative dimension");
  expect_error(
      make_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999999999,)}", two),
      "dimension too large");
  expect_error(
      make_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296)}", two),
      "too large");
  expect_error(
      make_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1152921504606846976,)}", two),
      "too large");  // 2^60 elements of 8 bytes overflow int64
  expect_error(make_npy("{'descr': '<c8', 'fortran_order': False, 'shape': (2,)}", two),
               "unsupported dtype '<c8'; expected b1, i1, i2, i4, i8, u1, u2, u4, u8, f2, f4, f8");
  expect_error(make_npy("{'descr': '<U0', 'fortran_order': False, 'shape': (2,)}", two),
               "unsupported dtype");
  expect_error(make_npy("{'descr': '<f8', 'shape': (2,)}", two), "missing key");
  expect_error(make_npy("{'descr': '<f8', 'fortran_order': Maybe, 'shape': (2,)}", two),
               "True or False");
  expect_error(make_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2,), 'x': 1}", two),
               "unexpected key 'x'");
  expect_error(make_npy("{'descr': '<f8, 'fortran_order': False, 'shape': (2,)}", two),
               "bad npy header");
  expect_error(make_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2,)} junk", two),
               "text after the closing brace");
  expect_error(make_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2,", two),
               "bad npy header");
  // Every proper prefix of a valid buffer is an error, never a crash.
  const std::vector<uint8_t> valid = make_npy(kF8Pair, two);
  for (size_t n = 0; n < valid.size(); ++n) {
    EXPECT_THROW(parse_npy(valid.data(), n, "prefix"), Error) << n;
  }
}

// The header as numpy's np.save writes it: the dict, spaces, '\n', data at a multiple of 64.
std::vector<uint8_t> numpy_layout(const std::string& descr, const std::string& shape,
                                  const std::vector<uint8_t>& data) {
  std::string header =
      "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
  header.resize((10 + header.size() + 1 + 63) / 64 * 64 - 10 - 1, ' ');
  return make_npy(header + "\n", data);
}

// Little-endian bytes of `value` in `size` bytes (two's complement for negatives), reversed
// for big-endian.
std::vector<uint8_t> int_bytes(int64_t value, int size, bool big) {
  std::vector<uint8_t> out;
  for (int b = 0; b < size; ++b)
    out.push_back(static_cast<uint8_t>(static_cast<uint64_t>(value) >> (8 * b)));
  if (big) std::reverse(out.begin(), out.end());
  return out;
}

TEST(ParseNpy, ReadsEveryIntegerDtypeInEveryByteOrder) {
  struct Case {
    char kind;
    int size;
    std::vector<int64_t> values;
    at::ScalarType natural;
  };
  const std::vector<Case> cases = {{'i', 1, {-128, 0, 127}, at::kChar},
                                   {'i', 2, {-32768, 1, 32767}, at::kShort},
                                   {'i', 4, {INT32_MIN, 2, INT32_MAX}, at::kInt},
                                   {'i', 8, {INT64_MIN, 3, INT64_MAX}, at::kLong},
                                   {'u', 1, {0, 1, 255}, at::kByte},
                                   {'u', 2, {0, 2, 65535}, at::kInt},
                                   {'u', 4, {0, 3, 4294967295}, at::kLong},
                                   {'u', 8, {0, 4, INT64_MAX}, at::kLong},
                                   {'b', 1, {0, 1, 1}, at::kBool}};
  for (const Case& c : cases) {
    for (const char order : {'<', '>', '|', '='}) {
      const bool big = order == '>' && c.size > 1;
      std::vector<uint8_t> data;
      for (int64_t v : c.values) {
        const auto bytes = int_bytes(v, c.size, big);
        data.insert(data.end(), bytes.begin(), bytes.end());
      }
      const std::string descr = std::string(1, order) + c.kind + std::to_string(c.size);
      SCOPED_TRACE(descr);
      const NpyArray a = parse(numpy_layout(descr, "(3,)", data));
      EXPECT_EQ(a.item_size, c.size);
      const at::Tensor t = a.to_tensor();
      EXPECT_EQ(t.scalar_type(), c.natural);
      const at::Tensor wide = a.to_tensor(at::kLong);
      for (int i = 0; i < 3; ++i) EXPECT_EQ(wide[i].item<int64_t>(), c.values[i]) << i;
      EXPECT_EQ(t.to(at::kLong)[2].item<int64_t>(), c.values[2]);
      EXPECT_EQ(a.to_tensor(at::kDouble)[1].item<double>(), static_cast<double>(c.values[1]));
    }
  }
}

TEST(ParseNpy, ReadsEveryFloatDtypeInEveryByteOrder) {
  // 1.5 and -0.25 as IEEE binary16 (0x3E00, 0xB400), binary32 and binary64.
  const std::vector<std::pair<std::string, std::vector<uint8_t>>> little = {
      {"f2", {0x00, 0x3E, 0x00, 0xB4}},
      {"f4", {0, 0, 0xC0, 0x3F, 0, 0, 0x80, 0xBE}},
      {"f8", {0, 0, 0, 0, 0, 0, 0xF8, 0x3F, 0, 0, 0, 0, 0, 0, 0xD0, 0xBF}}};
  for (const auto& [type, bytes] : little) {
    const size_t size = bytes.size() / 2;
    for (const char order : {'<', '>', '='}) {
      std::vector<uint8_t> data = bytes;
      if (order == '>') {
        for (size_t i = 0; i < data.size(); i += size) std::reverse(&data[i], &data[i] + size);
      }
      SCOPED_TRACE(order + type);
      const NpyArray a = parse(numpy_layout(order + type, "(2,)", data));
      const at::Tensor d = a.to_tensor(at::kDouble);
      EXPECT_EQ(d[0].item<double>(), 1.5);
      EXPECT_EQ(d[1].item<double>(), -0.25);
      EXPECT_EQ(a.to_float().scalar_type(), at::kFloat);
      EXPECT_EQ(a.to_float()[1].item<float>(), -0.25f);
    }
  }
  EXPECT_EQ(parse(numpy_layout("<f2", "(2,)", little[0].second)).to_tensor().scalar_type(),
            at::kHalf);
}

TEST(ParseNpy, ConvertsToTheCallersDtypeWithRangeChecks) {
  const auto error_of = [](const NpyArray& a, at::ScalarType type) {
    return mp::testing::bad_input_message([&] { a.to_tensor(type); });
  };
  // SMPL faces as uint32: fit int64, not int32 once a value passes 2^31-1.
  const NpyArray faces =
      parse(numpy_layout("<u4", "(3,)", bytes_of(std::vector<uint32_t>{0, 4294967295u, 6889})));
  EXPECT_EQ(faces.to_tensor(at::kLong)[1].item<int64_t>(), 4294967295);
  EXPECT_EQ(error_of(faces, at::kInt),
            "test.npz: x: value 4294967295 at index 1 does not fit int32 (found <u4)");
  const NpyArray negative =
      parse(numpy_layout("<i8", "(2,)", bytes_of(std::vector<int64_t>{3, -1})));
  EXPECT_EQ(error_of(negative, at::kByte),
            "test.npz: x: value -1 at index 1 does not fit uint8 (found <i8)");
  EXPECT_EQ(error_of(negative, at::kBool),
            "test.npz: x: value 3 at index 0 does not fit bool (found <i8)");
  const NpyArray huge =
      parse(numpy_layout("<u8", "(2,)", bytes_of(std::vector<uint64_t>{1, 18446744073709551615u})));
  EXPECT_NE(
      error_of(huge, at::kLong).find("value 18446744073709551615 at index 1 does not fit int64"),
      std::string::npos);
  EXPECT_THROW(huge.to_tensor(), Error);
  EXPECT_EQ(huge.to_tensor(at::kDouble)[1].item<double>(), 18446744073709551615.0);
  // Floats become integers only when integral and in range.
  const NpyArray whole = parse(numpy_layout("<f8", "(2,)", bytes_of(std::vector<double>{3, -7})));
  EXPECT_EQ(whole.to_tensor(at::kLong)[1].item<int64_t>(), -7);
  const NpyArray fraction =
      parse(numpy_layout("<f8", "(2,)", bytes_of(std::vector<double>{3, 1.5})));
  EXPECT_NE(error_of(fraction, at::kLong).find("value 1.5"), std::string::npos);
  const NpyArray nan = parse(numpy_layout("<f4", "(1,)", bytes_of(std::vector<float>{NAN})));
  EXPECT_NE(error_of(nan, at::kInt).find("does not fit int32 (found <f4)"), std::string::npos);
  // Strings are not numbers.
  EXPECT_NE(error_of(parse(numpy_layout("|S2", "()", {'o', 'k'})), at::kLong)
                .find("expected a numeric array"),
            std::string::npos);
}

TEST(EncodeNpy, WritesNumpyLayoutWithHeaderPaddedTo64) {
  // AMASS poses (601,156) <f8: numpy writes a 118-byte header, data at byte 128 (docs/formats.md
  // §1.3).
  const std::vector<uint8_t> bytes = encode_npy(at::zeros({601, 156}, at::kDouble));
  ASSERT_EQ(bytes.size(), 128u + 601 * 156 * 8);
  EXPECT_EQ(bytes[6], 1);
  EXPECT_EQ(bytes[7], 0);
  EXPECT_EQ(bytes[8] | (bytes[9] << 8), 118);
  const std::string header(bytes.begin() + 10, bytes.begin() + 128);
  EXPECT_EQ(header.substr(0, 63),
            "{'descr': '<f8', 'fortran_order': False, 'shape': (601, 156), }");
  EXPECT_EQ(header.find_first_not_of(' ', 63), 117u);
  EXPECT_EQ(header.back(), '\n');
  // 0-d and 1-d shapes are spelled () and (n,).
  const std::vector<uint8_t> scalar = encode_npy(at::ones({}, at::kFloat));
  EXPECT_EQ(std::string(scalar.begin() + 10, scalar.begin() + 70).substr(0, 59),
            "{'descr': '<f4', 'fortran_order': False, 'shape': (), }    ");
  EXPECT_EQ((scalar.size() - 4) % 64, 0u);
}

TEST(EncodeNpy, RoundTripsEveryDtype) {
  const at::Tensor base = at::arange(-6, 6, at::kDouble).reshape({3, 4});
  for (at::ScalarType type : {at::kFloat, at::kDouble, at::kInt, at::kLong, at::kByte, at::kBool}) {
    const at::Tensor t = (type == at::kByte ? base.add(6) : base).to(type);
    const std::vector<uint8_t> bytes = encode_npy(t);
    const NpyArray a = parse(bytes);
    const at::Tensor back = a.to_tensor();
    EXPECT_EQ(back.scalar_type(), type);
    EXPECT_TRUE(at::equal(back, t)) << c10::toString(type);
  }
  // A transposed view is written in its logical C order.
  const at::Tensor view = at::arange(6, at::kFloat).reshape({2, 3}).t();
  EXPECT_TRUE(at::equal(parse(encode_npy(view)).to_tensor(), view.contiguous()));
  EXPECT_THROW(encode_npy(at::zeros({2}, at::kShort)), Error);
}

TEST(EncodeNpyStrings, WritesUnicodeAndBytesArrays) {
  const NpyArray u = parse(encode_npy_strings({"male"}, false));
  EXPECT_EQ(u.dtype, DType::kUnicode);
  EXPECT_TRUE(u.shape.empty());
  EXPECT_EQ(u.item_size, 16);
  EXPECT_EQ(u.to_string(), "male");
  const NpyArray s = parse(encode_npy_strings({"female"}, true));
  EXPECT_EQ(descr_string(s.dtype, s.item_size), "|S6");
  EXPECT_EQ(s.to_string(), "female");
  // Width is the longest value in code points; "é" is one code point, two UTF-8 bytes.
  const NpyArray list = parse(encode_npy_strings({"\xC3\xA9", "abc", ""}, false));
  EXPECT_EQ(list.shape, (std::vector<int64_t>{3}));
  EXPECT_EQ(list.item_size, 12);
  EXPECT_EQ(list.to_strings(), (std::vector<std::string>{"\xC3\xA9", "abc", ""}));
  const NpyArray grid = parse(encode_npy_strings({"a", "b", "c", "d"}, true, {2, 2}));
  EXPECT_EQ(grid.shape, (std::vector<int64_t>{2, 2}));
  EXPECT_EQ(grid.to_strings()[2], "c");
  EXPECT_THROW(encode_npy_strings({"a", "b"}, true, {3}), Error);
  EXPECT_THROW(encode_npy_strings({"\xFF"}, false), Error);  // not UTF-8
}

TEST(NpyFile, WritesAtomicallyAndReadsBack) {
  const std::string path = ::testing::TempDir() + "/npy_file_roundtrip.npy";
  const at::Tensor t = at::arange(12, at::kInt).reshape({3, 4});
  write_npy_file(path, t);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const NpyArray a = read_npy_file(path);
  EXPECT_EQ(a.where, path);
  EXPECT_TRUE(at::equal(a.to_tensor(), t));
  EXPECT_THROW(read_npy_file(::testing::TempDir() + "/no_such_file.npy"), Error);
  EXPECT_THROW(write_npy_file(::testing::TempDir() + "/no_such_dir/x.npy", t), Error);
}

}  // namespace
}  // namespace mp::io
