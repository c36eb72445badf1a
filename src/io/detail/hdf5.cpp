// HDF5 C API helpers shared by the dataset writer and reader (io/detail/hdf5.h).
#include "io/detail/hdf5.h"

#include <algorithm>

#include "core/error.h"
#include "io/npy.h"

namespace mp::io::detail {
namespace {

// The innermost message of HDF5's error stack for the call that just failed (its own
// reason, e.g. "inflate() failed" or "truncated file: eof = ..."), or "" when there is none.
std::string hdf5_error_detail() {
  std::string detail;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* error, void* out) -> herr_t {
        if (n == 0 && error->desc != nullptr) *static_cast<std::string*>(out) = error->desc;
        return 0;
      },
      &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail;
}

// A string-typed memory type for reading `file_type`'s strings: HDF5 does not convert between
// character sets, so the memory type takes the file's.
Handle string_memory_type(hid_t file_type, bool variable) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (variable) {
    H5Tset_size(type.get(), H5T_VARIABLE);
  } else {
    H5Tset_size(type.get(), H5Tget_size(file_type));
    H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  }
  H5Tset_cset(type.get(), H5Tget_cset(file_type));
  return type;
}

// Every string of a string dataset or attribute (`read(memory_type, buffer)` does the read), in
// the stored order: variable-length or fixed-length, ASCII or UTF-8, NUL- or space-padded.
template <typename Read>
std::vector<std::string> read_string_values(hid_t file_type, hid_t space, size_t count,
                                            const Read& read, const std::string& what) {
  std::vector<std::string> values;
  if (count == 0) return values;
  if (H5Tis_variable_str(file_type) > 0) {
    const Handle type = string_memory_type(file_type, true);
    std::vector<char*> raw(count, nullptr);
    check_status(read(type.get(), raw.data()), "cannot read " + what);
    for (char* value : raw) values.emplace_back(value ? value : "");
    H5Dvlen_reclaim(type.get(), space, H5P_DEFAULT, raw.data());
    return values;
  }
  const size_t size = H5Tget_size(file_type);
  const bool space_padded = H5Tget_strpad(file_type) == H5T_STR_SPACEPAD;
  const Handle type = string_memory_type(file_type, false);
  std::vector<char> raw(count * size);
  check_status(read(type.get(), raw.data()), "cannot read " + what);
  for (size_t i = 0; i < count; ++i) {
    std::string value(raw.data() + i * size, size);
    value.resize(std::min(value.size(), value.find('\0')));
    if (space_padded) value.erase(value.find_last_not_of(' ') + 1);
    values.push_back(std::move(value));
  }
  return values;
}

struct Attribute {
  Handle attribute, type, space;
  size_t count = 0;
};

Attribute open_attribute(hid_t object, const char* name) {
  if (!has_attribute(object, name))
    throw Error::bad_input(std::string("attribute '") + name + "' missing");
  Attribute a;
  a.attribute = Handle(
      check(H5Aopen(object, name, H5P_DEFAULT), std::string("cannot open attribute ") + name),
      H5Aclose);
  a.type = Handle(H5Aget_type(a.attribute.get()), H5Tclose);
  a.space = Handle(H5Aget_space(a.attribute.get()), H5Sclose);
  const hssize_t count = H5Sget_simple_extent_npoints(a.space.get());
  a.count = count > 0 ? static_cast<size_t>(count) : 0;
  return a;
}

// A selection of rows [begin, begin + count) of `dataset` (whose dims are `dims`) and the
// matching memory space.
struct RowSelection {
  Handle file_space, mem_space;
};

RowSelection select_rows(hid_t dataset, const std::vector<hsize_t>& dims, hsize_t begin,
                         hsize_t count) {
  RowSelection selection;
  selection.file_space = Handle(H5Dget_space(dataset), H5Sclose);
  std::vector<hsize_t> offset(dims.size(), 0), block = dims;
  offset[0] = begin;
  block[0] = count;
  H5Sselect_hyperslab(selection.file_space.get(), H5S_SELECT_SET, offset.data(), nullptr,
                      block.data(), nullptr);
  selection.mem_space =
      Handle(H5Screate_simple(static_cast<int>(block.size()), block.data(), nullptr), H5Sclose);
  return selection;
}

}  // namespace

void silence_hdf5() {
  static const bool once = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)once;
}

std::string with_detail(const std::string& what) {
  const std::string detail = hdf5_error_detail();
  return detail.empty() ? what : what + " (HDF5: " + detail + ")";
}

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw Error::bad_input(with_detail(what));
  return id;
}

void check_status(herr_t status, const std::string& what) {
  if (status < 0) throw Error::bad_input(with_detail(what));
}

std::string describe_type(hid_t type) {
  const H5T_class_t type_class = H5Tget_class(type);
  const size_t size = H5Tget_size(type);
  switch (type_class) {
    case H5T_INTEGER:
      return std::string(H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") +
             std::to_string(8 * size);
    case H5T_FLOAT:
      return "float" + std::to_string(8 * size);
    case H5T_STRING: {
      const std::string cset = H5Tget_cset(type) == H5T_CSET_UTF8 ? "UTF-8" : "ASCII";
      if (H5Tis_variable_str(type) > 0) return "string (variable-length, " + cset + ")";
      return "string (fixed-length " + std::to_string(size) + ", " + cset + ")";
    }
    case H5T_ENUM: {
      const Handle base(H5Tget_super(type), H5Tclose);
      return "enum of " + describe_type(base.get()) + (size == 1 ? " (h5py bool?)" : "");
    }
    case H5T_COMPOUND:
      return "compound";
    case H5T_ARRAY:
      return "array type";
    case H5T_VLEN:
      return "variable-length sequence";
    case H5T_REFERENCE:
      return "reference";
    case H5T_OPAQUE:
      return "opaque";
    case H5T_BITFIELD:
      return "bitfield";
    default:
      return "unknown type";
  }
}

std::vector<hsize_t> space_dims(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return dims;
}

std::string describe_object(hid_t type, hid_t space) {
  const auto dims = space_dims(space);
  return describe_type(type) + " " +
         shape_tuple_text(std::vector<int64_t>(dims.begin(), dims.end()));
}

std::string describe_dataset(hid_t dataset) {
  const Handle type(H5Dget_type(dataset), H5Tclose);
  const Handle space(H5Dget_space(dataset), H5Sclose);
  return describe_object(type.get(), space.get());
}

int64_t enum_integer(uint64_t bits, size_t size, bool is_signed) {
  if (size >= 8) return static_cast<int64_t>(bits);
  const int shift = static_cast<int>(64 - 8 * size);
  return is_signed ? static_cast<int64_t>(bits << shift) >> shift
                   : static_cast<int64_t>((bits << shift) >> shift);
}

// ---- Attributes ----

bool has_attribute(hid_t object, const char* name) { return H5Aexists(object, name) > 0; }

Handle string_type() {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  return type;
}

void write_string_attribute(hid_t object, const char* name, const std::string& value) {
  const Handle type = string_type();
  const char* data = value.c_str();
  write_scalar_attribute(object, name, type.get(), data);
}

std::string read_string_attribute(hid_t object, const char* name) {
  const Attribute a = open_attribute(object, name);
  const std::string found = describe_object(a.type.get(), a.space.get());
  if (H5Tget_class(a.type.get()) != H5T_STRING || a.count != 1) {
    throw Error::bad_input(std::string("attribute '") + name + "': expected one string, found " +
                           found);
  }
  const hid_t attribute = a.attribute.get();
  return read_string_values(
      a.type.get(), a.space.get(), 1,
      [&](hid_t type, void* buffer) { return H5Aread(attribute, type, buffer); },
      std::string("attribute '") + name + "'")[0];
}

double read_double_attribute(hid_t object, const char* name) {
  const Attribute a = open_attribute(object, name);
  const H5T_class_t type_class = H5Tget_class(a.type.get());
  const bool numeric =
      type_class == H5T_INTEGER || type_class == H5T_FLOAT || type_class == H5T_ENUM;
  if (!numeric || a.count != 1) {
    throw Error::bad_input(std::string("attribute '") + name + "': expected one number, found " +
                           describe_object(a.type.get(), a.space.get()));
  }
  if (type_class == H5T_ENUM) {
    // HDF5 converts enums only to enums: read the stored integer through the enum's base type.
    const Handle base(H5Tget_super(a.type.get()), H5Tclose);
    const Handle native(H5Tget_native_type(a.type.get(), H5T_DIR_ASCEND), H5Tclose);
    uint64_t raw = 0;
    check_status(H5Aread(a.attribute.get(), native.get(), &raw),
                 std::string("cannot read attribute ") + name);
    return static_cast<double>(
        enum_integer(raw, H5Tget_size(base.get()), H5Tget_sign(base.get()) != H5T_SGN_NONE));
  }
  double value = 0;
  check_status(H5Aread(a.attribute.get(), H5T_NATIVE_DOUBLE, &value),
               std::string("cannot read attribute ") + name);
  return value;
}

// ---- Datasets ----

Handle open_dataset(hid_t location, const std::string& path) {
  return Handle(check(H5Dopen2(location, path.c_str(), H5P_DEFAULT), path + ": cannot open"),
                H5Dclose);
}

Handle create_extendible(hid_t group, const char* name, hid_t type,
                         const std::vector<hsize_t>& frame_dims, hsize_t chunk, int level) {
  std::vector<hsize_t> dims{0}, max_dims{H5S_UNLIMITED}, chunk_dims{chunk};
  for (hsize_t d : frame_dims) {
    dims.push_back(d);
    max_dims.push_back(d);
    chunk_dims.push_back(d);
  }
  const Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max_dims.data()),
                     H5Sclose);
  const Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(plist.get(), static_cast<int>(chunk_dims.size()), chunk_dims.data());
  if (level > 0) {
    H5Pset_shuffle(plist.get());
    H5Pset_deflate(plist.get(), static_cast<unsigned>(level));
  }
  return Handle(
      check(H5Dcreate2(group, name, type, space.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT),
            std::string("cannot create dataset ") + name),
      H5Dclose);
}

std::vector<hsize_t> dataset_dims(hid_t dataset) {
  const Handle space(H5Dget_space(dataset), H5Sclose);
  return space_dims(space.get());
}

void append_rows(hid_t dataset, hid_t mem_type, const void* data, hsize_t count) {
  if (count == 0) return;
  auto dims = dataset_dims(dataset);
  const hsize_t start = dims[0];
  dims[0] += count;
  check_status(H5Dset_extent(dataset, dims.data()), "cannot extend dataset");
  const RowSelection rows = select_rows(dataset, dims, start, count);
  check_status(
      H5Dwrite(dataset, mem_type, rows.mem_space.get(), rows.file_space.get(), H5P_DEFAULT, data),
      "cannot write dataset");
}

void read_rows(hid_t dataset, hid_t mem_type, void* data, hsize_t begin, hsize_t count) {
  if (count == 0) return;
  const RowSelection rows = select_rows(dataset, dataset_dims(dataset), begin, count);
  check_status(
      H5Dread(dataset, mem_type, rows.mem_space.get(), rows.file_space.get(), H5P_DEFAULT, data),
      "cannot read dataset");
}

void set_rows(hid_t dataset, hsize_t rows) {
  auto dims = dataset_dims(dataset);
  dims[0] = rows;
  check_status(H5Dset_extent(dataset, dims.data()), "cannot resize dataset");
}

std::vector<std::string> read_names(hid_t dataset, const std::string& path) {
  const Handle file_type(H5Dget_type(dataset), H5Tclose);
  const Handle space(H5Dget_space(dataset), H5Sclose);
  const auto dims = space_dims(space.get());
  if (H5Tget_class(file_type.get()) != H5T_STRING || dims.size() != 1) {
    throw Error::bad_input(path + ": expected a 1-d string dataset, found " +
                           describe_object(file_type.get(), space.get()));
  }
  return read_string_values(
      file_type.get(), space.get(), dims[0],
      [&](hid_t type, void* buffer) {
        return H5Dread(dataset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer);
      },
      path);
}

}  // namespace mp::io::detail
