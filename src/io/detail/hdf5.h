// The HDF5 C API as the dataset writer and reader use it: RAII ids, errors that carry HDF5's own
// reason, numpy-style descriptions of types and shapes, string and number attributes in every
// form h5py writes, and row-wise access to extendible datasets. The dataset layout itself lives
// in dataset_fields.h. Only src/io includes it (docs/style.md §1, §11).
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

namespace mp::io::detail {

// Turns off HDF5's own printing of error stacks (once per process): errors become mp::Error.
void silence_hdf5();

// RAII for HDF5 ids.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& other) noexcept : id_(other.id_), closer_(other.closer_) { other.id_ = -1; }
  Handle& operator=(Handle&& other) noexcept {
    reset();
    id_ = other.id_;
    closer_ = other.closer_;
    other.id_ = -1;
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }
  void reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

// `what` plus " (HDF5: <reason>)" when HDF5's error stack holds the innermost reason of the call
// that just failed ("inflate() failed", "truncated file: eof = ..."); clears the stack.
std::string with_detail(const std::string& what);

// kBadInput with_detail(what) when `id` / `status` says the call failed.
hid_t check(hid_t id, const std::string& what);
void check_status(herr_t status, const std::string& what);

// numpy-style name of an HDF5 type for messages: "int32", "float64", "bool (enum)",
// "string (fixed-length 6, ASCII)", "string (variable-length, UTF-8)", "compound", ...
std::string describe_type(hid_t type);
std::vector<hsize_t> space_dims(hid_t space);
// "int32 (4,)": what a dataset or attribute holds, for "expected ..., found ..." messages.
std::string describe_object(hid_t type, hid_t space);
std::string describe_dataset(hid_t dataset);

// The signed or unsigned integer held in the low `size` bytes of `bits` (an enum's base value).
int64_t enum_integer(uint64_t bits, size_t size, bool is_signed);

// ---- Attributes ----

bool has_attribute(hid_t object, const char* name);
// Variable-length UTF-8 strings, as h5py writes str.
Handle string_type();
// Both replace an existing attribute of that name.
void write_string_attribute(hid_t object, const char* name, const std::string& value);
template <typename T>
void write_scalar_attribute(hid_t object, const char* name, hid_t type, T value) {
  const Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  if (H5Aexists(object, name) > 0) H5Adelete(object, name);
  const Handle attribute(
      check(H5Acreate2(object, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
            std::string("cannot create attribute ") + name),
      H5Aclose);
  check_status(H5Awrite(attribute.get(), type, &value),
               std::string("cannot write attribute ") + name);
}
// A scalar string attribute (or a one-element array of them, as numpy arrays give), fixed- or
// variable-length, ASCII or UTF-8. kBadInput "attribute '<name>' missing" or "...: expected one
// string, found <type shape>".
std::string read_string_attribute(hid_t object, const char* name);
// A scalar number attribute of any integer, float or enum (h5py's bool) type.
double read_double_attribute(hid_t object, const char* name);

// ---- Datasets ----

// The dataset at `path`; kBadInput "<path>: cannot open" (with HDF5's reason).
Handle open_dataset(hid_t location, const std::string& path);
// A chunked dataset of 0 rows of `frame_dims` each, extendible along rows; `level` > 0 adds
// shuffle + deflate at that level.
Handle create_extendible(hid_t group, const char* name, hid_t type,
                         const std::vector<hsize_t>& frame_dims, hsize_t chunk, int level);
std::vector<hsize_t> dataset_dims(hid_t dataset);
// Appends `count` rows from `data` (row size = product of the other dims) to an extendible
// dataset.
void append_rows(hid_t dataset, hid_t mem_type, const void* data, hsize_t count);
// Rows [begin, begin + count) into `data`; kBadInput "cannot read dataset" (with HDF5's reason).
void read_rows(hid_t dataset, hid_t mem_type, void* data, hsize_t begin, hsize_t count);
// Cuts or extends an extendible dataset to `rows` rows.
void set_rows(hid_t dataset, hsize_t rows);
// A 1-d string dataset (`path` names it in errors): variable- or fixed-length, ASCII or UTF-8.
std::vector<std::string> read_names(hid_t dataset, const std::string& path = "/sequences/names");

}  // namespace mp::io::detail
