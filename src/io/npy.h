// The .npy array format (formats.md §7): parsing whole .npy buffers into NpyArray, encoding
// tensors and strings as .npy. The zip layer of .npz files lives in npz.h and detail/zip.h.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mp::io {

enum class DType { kFloat32, kFloat64, kInt32, kInt64, kUInt8, kBool, kUnicode, kBytes };

// One array as stored in a .npy file, converted to C order and little-endian.
struct NpyArray {
  DType dtype = DType::kFloat64;
  std::vector<int64_t> shape;  // {} = 0-d (one element)
  int64_t item_size = 0;       // bytes per element (U<n>: 4n, S<n>: n)
  std::vector<uint8_t> data;   // C order, little-endian; bool bytes are 0 or 1
  std::string where;           // names the source in errors, e.g. "file.npz: poses"

  int64_t numel() const;
  // Numeric dtypes only; a copy with the dtype kept (b1 -> kBool, u1 -> kByte). kBadInput else.
  at::Tensor to_tensor() const;
  // Numeric dtypes only; a float32 copy.
  at::Tensor to_float() const;
  // Exactly one numeric element (0-d or size 1), as double; kBadInput otherwise.
  double scalar() const;
  // Exactly one U or S element, trailing NULs stripped, U decoded from UTF-32LE to UTF-8.
  std::string to_string() const;
  // Every element of a U or S array, in C order.
  std::vector<std::string> to_strings() const;
};

// "<f8", "<U4", "|S6", ... as numpy spells the dtype.
std::string descr_string(DType dtype, int64_t item_size);

// Parses a whole .npy buffer (header versions 1-3; descr <f4 <f8 <i4 <i8 |u1 |b1 <U<n> |S<n>,
// also with '=' or '|'; big-endian '>' is byte-swapped; Fortran order is reordered). `where`
// names the source in kBadInput errors ("file.npz: poses"). Never reads outside the buffer.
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
