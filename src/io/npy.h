// The .npy array format (docs/formats.md §7): parsing whole .npy buffers into NpyArray, encoding
// tensors and strings as .npy. The zip layer of .npz files lives in npz.h and detail/zip.h.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mp::io {

// Every dtype numpy writes for numbers, bools and fixed-width strings (docs/formats.md §7).
enum class DType {
  kFloat16,
  kFloat32,
  kFloat64,
  kInt8,
  kInt16,
  kInt32,
  kInt64,
  kUInt8,
  kUInt16,
  kUInt32,
  kUInt64,
  kBool,
  kUnicode,
  kBytes
};

// One array as stored in a .npy file, converted to C order and little-endian.
struct NpyArray {
  DType dtype = DType::kFloat64;
  std::vector<int64_t> shape;  // {} = 0-d (one element)
  int64_t item_size = 0;       // bytes per element (U<n>: 4n, S<n>: n)
  std::vector<uint8_t> data;   // C order, little-endian; bool bytes are 0 or 1
  std::string where;           // names the source in errors, e.g. "file.npz: poses"

  int64_t numel() const;
  // Numeric dtypes only; a copy in the nearest LibTorch dtype: f2/f4/f8, i1/i2/i4/i8, u1 and b1
  // keep theirs (b1 -> kBool, u1 -> kByte); LibTorch has no u2/u4/u8, so u2 -> int32 and
  // u4 -> int64 (exact), u8 -> int64 (kBadInput for values above 2^63-1). kBadInput for strings.
  at::Tensor to_tensor() const;
  // Numeric dtypes only, converted to `type` (float16/32/64, int8/16/32/64, uint8 or bool).
  // Integer and bool targets are range-checked: every value must be representable (floats:
  // integral and in range), else kBadInput "<where>: value <v> at index <i> does not fit
  // <type>". Float targets take any numeric source (float64 -> float32 rounds).
  at::Tensor to_tensor(at::ScalarType type) const;
  // to_tensor(at::kFloat).
  at::Tensor to_float() const;
  // Exactly one numeric element (0-d or size 1), as double; kBadInput otherwise.
  double scalar() const;
  // Exactly one U or S element, trailing NULs stripped, U decoded from UTF-32LE to UTF-8.
  std::string to_string() const;
  // Every element of a U or S array, in C order.
  std::vector<std::string> to_strings() const;
};

// "<f8", "|i1", "<U4", "|S6", ... as numpy spells the dtype.
std::string descr_string(DType dtype, int64_t item_size);
// numpy's spelling of a shape: "()", "(4,)", "(812, 24, 9)".
std::string shape_tuple_text(const std::vector<int64_t>& shape);

// Parses a whole .npy buffer (header versions 1-3; descr b1, i1 i2 i4 i8, u1 u2 u4 u8, f2 f4 f8,
// U<n>, S<n> with any byte order '<' '>' '|' '=' or none; big-endian data is byte-swapped;
// Fortran order is reordered). Object (|O), complex, datetime and structured dtypes are
// kBadInput. `where` names the source in errors ("file.npz: poses"). Never reads outside the
// buffer.
NpyArray parse_npy(const uint8_t* bytes, size_t size, const std::string& where);
NpyArray read_npy_file(const std::string& path);

// .npy v1.0 bytes (v2.0 only if the header exceeds 65535 bytes), header padded to 64 bytes.
// Dtypes float32, float64, int32, int64, uint8, bool; kBadInput for others.
std::vector<uint8_t> encode_npy(const at::Tensor& tensor);
// U<n> (UTF-8 input stored as UTF-32LE) or, with as_bytes, S<n>; n is the longest value (>= 1).
// `shape` {} means 0-d for one value and (values.size(),) otherwise; else its product must
// equal values.size().
std::vector<uint8_t> encode_npy_strings(const std::vector<std::string>& values, bool as_bytes,
                                        std::vector<int64_t> shape = {});
// Writes encode_npy(tensor) through core::AtomicFile.
void write_npy_file(const std::string& path, const at::Tensor& tensor);

}  // namespace mp::io
