// The .npy format (docs/formats.md §7): header parsing, dtype mapping, Fortran reordering, byte
// swapping, string decoding, and the writer. Every length read from a file is checked against
// the buffer before use, so corrupt input gives kBadInput, never a crash.
#include "io/npy.h"

#include <ATen/ops/empty.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <utility>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/tensor_check.h"

namespace mp::io {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "NpyArray keeps data little-endian = native");

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;
constexpr size_t kMaxDims = 64;  // numpy allows 32; anything far beyond is corrupt

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw Error::bad_input(where + ": " + what);
}

bool is_numeric(DType dtype) { return dtype != DType::kUnicode && dtype != DType::kBytes; }

struct NumericType {
  DType dtype;
  char kind;
  int64_t size;
  const char* descr;
  at::ScalarType scalar_type;  // what to_tensor() returns
  bool writable;               // encode_npy writes this LibTorch dtype as `descr`
};
// LibTorch 1.13 has no uint16/32/64: those widen to the next signed type.
constexpr NumericType kNumericTypes[] = {{DType::kFloat16, 'f', 2, "<f2", at::kHalf, false},
                                         {DType::kFloat32, 'f', 4, "<f4", at::kFloat, true},
                                         {DType::kFloat64, 'f', 8, "<f8", at::kDouble, true},
                                         {DType::kInt8, 'i', 1, "|i1", at::kChar, false},
                                         {DType::kInt16, 'i', 2, "<i2", at::kShort, false},
                                         {DType::kInt32, 'i', 4, "<i4", at::kInt, true},
                                         {DType::kInt64, 'i', 8, "<i8", at::kLong, true},
                                         {DType::kUInt8, 'u', 1, "|u1", at::kByte, true},
                                         {DType::kUInt16, 'u', 2, "<u2", at::kInt, false},
                                         {DType::kUInt32, 'u', 4, "<u4", at::kLong, false},
                                         {DType::kUInt64, 'u', 8, "<u8", at::kLong, false},
                                         {DType::kBool, 'b', 1, "|b1", at::kBool, true}};

const NumericType& numeric_type(DType dtype) {
  for (const NumericType& type : kNumericTypes) {
    if (type.dtype == dtype) return type;
  }
  throw Error::internal("numeric_type: not a numeric dtype");
}

template <typename T>
T load(const uint8_t* bytes) {
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

// Inclusive range of an integer or bool LibTorch dtype.
struct IntegerRange {
  int64_t low, high;
  const char* name;
};
IntegerRange integer_range(at::ScalarType type) {
  switch (type) {
    case at::kBool:
      return {0, 1, "bool"};
    case at::kByte:
      return {0, 255, "uint8"};
    case at::kChar:
      return {-128, 127, "int8"};
    case at::kShort:
      return {INT16_MIN, INT16_MAX, "int16"};
    case at::kInt:
      return {INT32_MIN, INT32_MAX, "int32"};
    case at::kLong:
      return {INT64_MIN, INT64_MAX, "int64"};
    default:
      throw Error::internal(std::string("NpyArray::to_tensor: unsupported target dtype ") +
                            c10::toString(type));
  }
}

// Printable excerpt of header text for error messages.
std::string excerpt(const std::string& text) {
  std::string out;
  for (char c : text.substr(0, 120)) out += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
  return text.size() > 120 ? out + "..." : out;
}

struct Header {
  std::string descr;
  bool fortran_order = false;
  std::vector<int64_t> shape;
};

// The header is a Python dict literal: {'descr': '<f8', 'fortran_order': False, 'shape': (3,), }.
class HeaderParser {
 public:
  HeaderParser(const std::string& text, const std::string& where) : text_(text), where_(where) {}

  Header parse() {
    Header header;
    bool seen_descr = false, seen_order = false, seen_shape = false;
    expect('{');
    while (!eat('}')) {
      const std::string key = string_literal();
      expect(':');
      if (key == "descr") {
        if (peek() == '[') fail(where_, "structured dtypes (list-valued descr) are not supported");
        header.descr = string_literal();
        seen_descr = true;
      } else if (key == "fortran_order") {
        header.fortran_order = boolean();
        seen_order = true;
      } else if (key == "shape") {
        header.shape = shape_tuple();
        seen_shape = true;
      } else {
        error("unexpected key '" + key + "'");
      }
      if (!eat(',')) {
        expect('}');
        break;
      }
    }
    skip_space();
    if (pos_ != text_.size()) error("text after the closing brace");
    if (!seen_descr || !seen_order || !seen_shape) {
      error("missing key; expected 'descr', 'fortran_order' and 'shape'");
    }
    return header;
  }

 private:
  [[noreturn]] void error(const std::string& what) {
    fail(where_, "bad npy header: " + what + " at offset " + std::to_string(pos_) + " of \"" +
                     excerpt(text_) + "\"");
  }
  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  char peek() {
    skip_space();
    return pos_ < text_.size() ? text_[pos_] : '\0';
  }
  bool eat(char c) {
    if (peek() != c) return false;
    ++pos_;
    return true;
  }
  void expect(char c) {
    if (!eat(c)) error(std::string("expected '") + c + "'");
  }
  std::string string_literal() {
    const char quote = peek();
    if (quote != '\'' && quote != '"') error("expected a quoted string");
    const size_t end = text_.find(quote, pos_ + 1);
    if (end == std::string::npos) error("unterminated string");
    std::string value = text_.substr(pos_ + 1, end - pos_ - 1);
    pos_ = end + 1;
    return value;
  }
  bool boolean() {
    skip_space();
    for (const auto& [word, value] :
         {std::pair<const char*, bool>{"True", true}, {"False", false}}) {
      if (text_.compare(pos_, std::strlen(word), word) == 0) {
        pos_ += std::strlen(word);
        return value;
      }
    }
    error("expected True or False");
  }
  // "()", "(3,)", "(2, 3)"; Python 2 writers may add an L suffix ("(3L,)").
  std::vector<int64_t> shape_tuple() {
    std::vector<int64_t> shape;
    expect('(');
    while (!eat(')')) {
      int64_t dim = 0;
      const char* end = text_.data() + text_.size();
      const auto [next, status] = std::from_chars(text_.data() + pos_, end, dim);
      if (status == std::errc::result_out_of_range) error("dimension too large");
      if (status != std::errc()) error("expected a dimension");
      if (dim < 0) error("negative dimension");
      pos_ = static_cast<size_t>(next - text_.data());
      if (pos_ < text_.size() && (text_[pos_] == 'L' || text_[pos_] == 'l')) ++pos_;
      shape.push_back(dim);
      if (shape.size() > kMaxDims) error("more than " + std::to_string(kMaxDims) + " dimensions");
      if (!eat(',')) {
        expect(')');
        break;
      }
    }
    return shape;
  }

  const std::string& text_;
  const std::string& where_;
  size_t pos_ = 0;
};

struct DTypeInfo {
  DType dtype;
  int64_t item_size;
  bool big_endian;
};

DTypeInfo parse_descr(const std::string& descr, const std::string& where) {
  const auto unsupported = [&]() -> DTypeInfo {
    fail(where, "unsupported dtype '" + excerpt(descr) + "'" +
                    "; expected b1, i1, i2, i4, i8, u1, u2, u4, u8, f2, f4, f8 (any byte order), "
                    "U<n> or S<n>");
  };
  std::string rest = descr;
  char order = '=';
  if (!rest.empty() && std::strchr("<>|=", rest[0]) != nullptr) {
    order = rest[0];
    rest.erase(0, 1);
  }
  if (rest.empty()) return unsupported();
  const char kind = rest[0];
  if (kind == 'O') fail(where, "object arrays (|O) are not supported (they need pickle)");
  int64_t n = 0;
  const char* end = rest.data() + rest.size();
  const auto [next, status] = std::from_chars(rest.data() + 1, end, n);
  if (status != std::errc() || next != end || n <= 0 || n > (int64_t{1} << 40))
    return unsupported();
  const bool big = order == '>';
  if (kind == 'U') return {DType::kUnicode, 4 * n, big};
  if (kind == 'S') return {DType::kBytes, n, false};
  for (const NumericType& type : kNumericTypes) {
    if (type.kind == kind && type.size == n) return {type.dtype, n, big && n > 1};
  }
  return unsupported();
}

// Column-major (Fortran) element order to row-major (C) order.
std::vector<uint8_t> fortran_to_c(const std::vector<uint8_t>& data,
                                  const std::vector<int64_t>& shape, int64_t numel,
                                  int64_t item_size) {
  const size_t ndim = shape.size();
  if (ndim < 2 || numel == 0) return data;
  std::vector<int64_t> stride(ndim), index(ndim, 0);
  for (size_t d = 0; d < ndim; ++d) stride[d] = d == 0 ? 1 : stride[d - 1] * shape[d - 1];
  std::vector<uint8_t> out(data.size());
  int64_t source = 0;  // Fortran element index of the C element i
  for (int64_t i = 0; i < numel; ++i) {
    std::memcpy(&out[i * item_size], &data[source * item_size], item_size);
    for (size_t d = ndim; d-- > 0;) {
      if (++index[d] < shape[d]) {
        source += stride[d];
        break;
      }
      source -= (shape[d] - 1) * stride[d];
      index[d] = 0;
    }
  }
  return out;
}

void append_utf8(std::string& out, uint32_t code, const std::string& where) {
  if (code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) {
    fail(where, "invalid UTF-32 code point " + std::to_string(code) + " in a <U string");
  }
  if (code < 0x80) {
    out += static_cast<char>(code);
    return;
  }
  const int extra = code < 0x800 ? 1 : code < 0x10000 ? 2 : 3;  // continuation bytes
  out += static_cast<char>(((0xFF00 >> (extra + 1)) & 0xFF) | (code >> (6 * extra)));
  for (int k = extra - 1; k >= 0; --k) out += static_cast<char>(0x80 | ((code >> (6 * k)) & 0x3F));
}

std::vector<uint32_t> decode_utf8(const std::string& text) {
  std::vector<uint32_t> codes;
  for (size_t i = 0; i < text.size();) {
    const auto byte = static_cast<unsigned char>(text[i]);
    const int length = byte < 0x80         ? 1
                       : (byte >> 5) == 6  ? 2
                       : (byte >> 4) == 14 ? 3
                       : (byte >> 3) == 30 ? 4
                                           : 0;
    if (length == 0 || i + length > text.size()) {
      throw Error::bad_input("encode_npy_strings: '" + excerpt(text) + "' is not valid UTF-8");
    }
    uint32_t code = length == 1 ? byte : byte & (0x7F >> length);
    for (int k = 1; k < length; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      if ((next >> 6) != 2)
        throw Error::bad_input("encode_npy_strings: '" + excerpt(text) + "' is not valid UTF-8");
      code = (code << 6) | (next & 0x3F);
    }
    codes.push_back(code);
    i += length;
  }
  return codes;
}

// numpy's own layout: the dict, spaces, '\n', so that the data starts at a multiple of 64.
std::vector<uint8_t> encode_raw(const std::string& descr, const std::vector<int64_t>& shape,
                                const void* data, size_t size) {
  const std::string dict = "{'descr': '" + descr +
                           "', 'fortran_order': False, 'shape': " + shape_tuple_text(shape) + ", }";
  const auto padded = [&](size_t prefix) {
    return (prefix + dict.size() + 1 + 63) / 64 * 64 - prefix;
  };
  const bool v1 = padded(10) <= 65535;
  const size_t prefix = v1 ? 10 : 12;
  const size_t header_size = padded(prefix);
  std::vector<uint8_t> out(kMagic, kMagic + kMagicSize);
  out.push_back(v1 ? 1 : 2);
  out.push_back(0);
  for (size_t b = 0; b < prefix - 8; ++b)
    out.push_back(static_cast<uint8_t>(header_size >> (8 * b)));
  out.insert(out.end(), dict.begin(), dict.end());
  out.resize(prefix + header_size - 1, ' ');
  out.push_back('\n');
  const auto* bytes = static_cast<const uint8_t*>(data);
  out.insert(out.end(), bytes, bytes + size);
  return out;
}

}  // namespace

std::string descr_string(DType dtype, int64_t item_size) {
  if (dtype == DType::kUnicode) return "<U" + std::to_string(item_size / 4);
  if (dtype == DType::kBytes) return "|S" + std::to_string(item_size);
  return numeric_type(dtype).descr;
}

int64_t NpyArray::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

at::Tensor NpyArray::to_tensor() const {
  if (!is_numeric(dtype)) {
    fail(where, "expected a numeric array, found " + descr_string(dtype, item_size) + " strings");
  }
  MP_CHECK(static_cast<int64_t>(data.size()) == numel() * item_size, "NpyArray data size");
  at::Tensor tensor = at::empty(shape, at::TensorOptions().dtype(numeric_type(dtype).scalar_type));
  const int64_t n = numel();
  if (dtype == DType::kUInt16) {
    auto* out = tensor.data_ptr<int32_t>();
    for (int64_t i = 0; i < n; ++i) out[i] = load<uint16_t>(&data[2 * i]);
  } else if (dtype == DType::kUInt32) {
    auto* out = tensor.data_ptr<int64_t>();
    for (int64_t i = 0; i < n; ++i) out[i] = load<uint32_t>(&data[4 * i]);
  } else {
    if (dtype == DType::kUInt64) {
      for (int64_t i = 0; i < n; ++i) {
        const uint64_t value = load<uint64_t>(&data[8 * i]);
        if (value > static_cast<uint64_t>(INT64_MAX)) {
          fail(where, "value " + std::to_string(value) + " at index " + std::to_string(i) +
                          " does not fit int64 (found <u8)");
        }
      }
    }
    if (!data.empty()) std::memcpy(tensor.data_ptr(), data.data(), data.size());
  }
  return tensor;
}

at::Tensor NpyArray::to_tensor(at::ScalarType type) const {
  if (!is_numeric(dtype)) {
    fail(where, "expected a numeric array, found " + descr_string(dtype, item_size) + " strings");
  }
  const NumericType& source = numeric_type(dtype);
  if (at::isFloatingType(type)) {
    if (dtype != DType::kUInt64) return to_tensor().to(type);
    at::Tensor wide = at::empty(shape, at::TensorOptions().dtype(at::kDouble));
    auto* out = wide.data_ptr<double>();
    for (int64_t i = 0, n = numel(); i < n; ++i)
      out[i] = static_cast<double>(load<uint64_t>(&data[8 * i]));
    return wide.to(type);
  }
  const IntegerRange range = integer_range(type);
  const auto out_of_range = [&](int64_t index, const std::string& value) {
    fail(where, "value " + value + " at index " + std::to_string(index) + " does not fit " +
                    range.name + " (found " + source.descr + ")");
  };
  const int64_t n = numel();
  if (source.kind == 'f') {
    const at::Tensor values = to_tensor().to(at::kDouble).contiguous();
    const double* v = values.data_ptr<double>();
    // 2^63 is exact as a double; int64 holds [-2^63, 2^63).
    const double high =
        range.high == INT64_MAX ? 9223372036854775808.0 : static_cast<double>(range.high) + 1;
    for (int64_t i = 0; i < n; ++i) {
      if (!(v[i] >= static_cast<double>(range.low) && v[i] < high && v[i] == std::trunc(v[i]))) {
        out_of_range(i, std::to_string(v[i]));
      }
    }
    return values.to(type);
  }
  for (int64_t i = 0; i < n; ++i) {
    const uint8_t* item = &data[i * item_size];
    if (source.kind == 'u') {
      const uint64_t value = item_size == 1   ? item[0]
                             : item_size == 2 ? load<uint16_t>(item)
                             : item_size == 4 ? load<uint32_t>(item)
                                              : load<uint64_t>(item);
      if (value > static_cast<uint64_t>(range.high)) out_of_range(i, std::to_string(value));
    } else if (source.kind == 'i') {
      const int64_t value = item_size == 1   ? static_cast<int8_t>(item[0])
                            : item_size == 2 ? load<int16_t>(item)
                            : item_size == 4 ? load<int32_t>(item)
                                             : load<int64_t>(item);
      if (value < range.low || value > range.high) out_of_range(i, std::to_string(value));
    }  // b1: 0 or 1, fits every target
  }
  return to_tensor().to(type);
}

at::Tensor NpyArray::to_float() const { return to_tensor(at::kFloat); }

double NpyArray::scalar() const {
  if (!is_numeric(dtype) || numel() != 1) {
    fail(where, "expected one number, found " + descr_string(dtype, item_size) + " of shape " +
                    core::shape_string(shape));
  }
  return to_tensor(at::kDouble).item<double>();
}

std::string NpyArray::to_string() const {
  if (is_numeric(dtype) || numel() != 1) {
    fail(where, "expected one string, found " + descr_string(dtype, item_size) + " of shape " +
                    core::shape_string(shape));
  }
  return to_strings().front();
}

std::vector<std::string> NpyArray::to_strings() const {
  if (is_numeric(dtype)) {
    fail(where, "expected strings, found " + descr_string(dtype, item_size));
  }
  std::vector<std::string> values;
  for (int64_t i = 0, n = numel(); i < n; ++i) {
    const uint8_t* item = data.data() + i * item_size;
    std::string value;
    if (dtype == DType::kBytes) {
      value.assign(reinterpret_cast<const char*>(item), item_size);
    } else {
      for (int64_t k = 0; k < item_size; k += 4) {
        uint32_t code;
        std::memcpy(&code, item + k, 4);
        append_utf8(value, code, where);
      }
    }
    value.erase(value.find_last_not_of('\0') + 1);  // npos + 1 == 0 clears an all-NUL value
    values.push_back(std::move(value));
  }
  return values;
}

NpyArray parse_npy(const uint8_t* bytes, size_t size, const std::string& where) {
  if (size < 10 || std::memcmp(bytes, kMagic, kMagicSize) != 0) {
    fail(where, "not an npy array (bad magic or shorter than 10 bytes)");
  }
  const int major = bytes[6];
  if (major < 1 || major > 3) {
    fail(where, "unsupported npy version " + std::to_string(major) + "." +
                    std::to_string(bytes[7]) + "; expected 1.0, 2.0 or 3.0");
  }
  const size_t prefix = major == 1 ? 10 : 12;
  if (size < prefix) fail(where, "truncated npy header");
  size_t header_size = 0;
  for (size_t b = 0; b < prefix - 8; ++b)
    header_size |= static_cast<size_t>(bytes[8 + b]) << (8 * b);
  if (header_size > size - prefix) {
    fail(where, "npy header length " + std::to_string(header_size) +
                    " runs past the end of the data (" + std::to_string(size) + " bytes)");
  }
  // v3 headers are UTF-8, v1/v2 latin-1; the structure we accept is ASCII in both.
  const std::string text(reinterpret_cast<const char*>(bytes + prefix), header_size);
  const Header header = HeaderParser(text, where).parse();
  const DTypeInfo info = parse_descr(header.descr, where);

  NpyArray array;
  array.dtype = info.dtype;
  array.shape = header.shape;
  array.item_size = info.item_size;
  array.where = where;
  int64_t numel = 1, expected = 0;
  for (int64_t d : header.shape) {
    if (__builtin_mul_overflow(numel, d, &numel))
      fail(where, "shape " + core::shape_string(header.shape) + " is too large");
  }
  if (__builtin_mul_overflow(numel, info.item_size, &expected)) {
    fail(where, "shape " + core::shape_string(header.shape) + " is too large");
  }
  const size_t found = size - prefix - header_size;
  if (static_cast<uint64_t>(expected) != found) {
    fail(where, "data size does not match shape " + core::shape_string(header.shape) + " of " +
                    header.descr + "; expected " + std::to_string(expected) + " bytes, found " +
                    std::to_string(found));
  }
  array.data.assign(bytes + prefix + header_size, bytes + size);
  if (info.big_endian) {
    const int64_t unit = info.dtype == DType::kUnicode ? 4 : info.item_size;
    for (size_t i = 0; i < array.data.size(); i += unit)
      std::reverse(&array.data[i], &array.data[i] + unit);
  }
  if (header.fortran_order)
    array.data = fortran_to_c(array.data, array.shape, numel, array.item_size);
  if (info.dtype == DType::kBool) {
    for (uint8_t& b : array.data) b = b != 0;  // at::kBool must hold 0 or 1
  }
  return array;
}

NpyArray read_npy_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "cannot read: no such file");
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  if (in.bad()) fail(path, "cannot read");
  return parse_npy(bytes.data(), bytes.size(), path);
}

std::vector<uint8_t> encode_npy(const at::Tensor& tensor) {
  const at::Tensor t = tensor.cpu().contiguous();
  for (const NumericType& type : kNumericTypes) {
    if (type.writable && type.scalar_type == t.scalar_type()) {
      return encode_raw(type.descr, t.sizes().vec(), t.data_ptr(), t.numel() * t.element_size());
    }
  }
  throw Error::bad_input(std::string("encode_npy: unsupported tensor dtype ") +
                         c10::toString(t.scalar_type()) +
                         "; expected float32, float64, int32, int64, uint8 or bool");
}

std::vector<uint8_t> encode_npy_strings(const std::vector<std::string>& values, bool as_bytes,
                                        std::vector<int64_t> shape) {
  if (shape.empty() && values.size() != 1) shape = {static_cast<int64_t>(values.size())};
  int64_t numel = 1;
  for (int64_t d : shape) numel *= d;
  if (numel != static_cast<int64_t>(values.size())) {
    throw Error::bad_input("encode_npy_strings: shape " + core::shape_string(shape) + " holds " +
                           std::to_string(numel) + " values, found " +
                           std::to_string(values.size()));
  }
  std::vector<std::vector<uint32_t>> codes;
  size_t width = 1;
  for (const std::string& value : values) {
    if (!as_bytes) codes.push_back(decode_utf8(value));
    width = std::max(width, as_bytes ? value.size() : codes.back().size());
  }
  const size_t item_size = as_bytes ? width : 4 * width;
  std::vector<uint8_t> data(item_size * values.size(), 0);
  for (size_t i = 0; i < values.size(); ++i) {
    if (as_bytes) {
      std::memcpy(&data[i * item_size], values[i].data(), values[i].size());
    } else if (!codes[i].empty()) {
      std::memcpy(&data[i * item_size], codes[i].data(), 4 * codes[i].size());
    }
  }
  const std::string descr = (as_bytes ? "|S" : "<U") + std::to_string(width);
  return encode_raw(descr, shape, data.data(), data.size());
}

void write_npy_file(const std::string& path, const at::Tensor& tensor) {
  const std::vector<uint8_t> bytes = encode_npy(tensor);
  core::AtomicFile file(path);
  std::ofstream out(file.temp_path(), std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) fail(path, "cannot write " + file.temp_path());
  file.commit();
}

std::string shape_tuple_text(const std::vector<int64_t>& shape) {
  std::string text = "(";
  for (size_t d = 0; d < shape.size(); ++d) text += (d ? ", " : "") + std::to_string(shape[d]);
  return text + (shape.size() == 1 ? ",)" : ")");
}

}  // namespace mp::io
