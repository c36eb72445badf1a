// The HDF5 dataset reader (docs/formats.md §11.2) on files the input describes: every root
// attribute and every dataset is absent, right, or of another type, rank, shape or length, with
// values (NaN, huge offsets, odd strings) from the input, written through the HDF5 C API as h5py
// or MATLAB would write them. The fuzzer so explores what our reader decides: which attributes,
// types, shapes and offsets it accepts. Byte-level corruption of HDF5's own structures is
// libhdf5's to check: fed raw bytes, libhdf5 1.10.8 hangs within seconds in its global heap
// (H5HG_read under H5Aread of a variable-length string), which no reader of ours can prevent
// (docs/fuzzing.md).
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "fuzz_support.h"
#include "io/dataset_file.h"

namespace {

// Writes `dims` elements of `type` (any fixed-size type) filled from the input, zeros once it runs
// out; rank 0 is a scalar.
void write_values(hid_t where, const char* name, hid_t type, const std::vector<hsize_t>& dims,
                  FuzzedDataProvider& in, bool attribute) {
  const hid_t space = dims.empty()
                          ? H5Screate(H5S_SCALAR)
                          : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  size_t count = 1;
  for (const hsize_t d : dims) count *= d;
  std::vector<uint8_t> bytes = in.ConsumeBytes<uint8_t>(count * H5Tget_size(type));
  bytes.resize(count * H5Tget_size(type));
  if (attribute) {
    const hid_t a = H5Acreate2(where, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (a >= 0) H5Awrite(a, type, bytes.data());
    if (a >= 0) H5Aclose(a);
  } else {
    const hid_t d = H5Dcreate2(where, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (d >= 0) H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
    if (d >= 0) H5Dclose(d);
  }
  H5Sclose(space);
}

// Strings as h5py writes them: variable-length UTF-8 (str) or fixed-length bytes (np.bytes_).
void write_strings(hid_t where, const char* name, const std::vector<std::string>& values,
                   bool scalar, bool fixed, bool attribute) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  std::vector<const char*> pointers;
  std::vector<char> packed;
  size_t width = 1;
  for (const auto& v : values) width = std::max(width, v.size());
  if (fixed) {
    H5Tset_size(type, width);
    packed.assign(values.size() * width, '\0');
    for (size_t i = 0; i < values.size(); ++i) {
      std::memcpy(packed.data() + i * width, values[i].data(), values[i].size());
    }
  } else {
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    for (const auto& v : values) pointers.push_back(v.c_str());
  }
  const hsize_t n = values.size();
  const hid_t space = scalar && n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  const void* buffer =
      fixed ? static_cast<const void*>(packed.data()) : static_cast<const void*>(pointers.data());
  if (attribute) {
    const hid_t a = H5Acreate2(where, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (a >= 0) H5Awrite(a, type, buffer);
    if (a >= 0) H5Aclose(a);
  } else {
    const hid_t d = H5Dcreate2(where, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (d >= 0) H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer);
    if (d >= 0) H5Dclose(d);
  }
  H5Sclose(space);
  H5Tclose(type);
}

hid_t numeric_type(FuzzedDataProvider& in, hid_t usual) {
  const hid_t types[] = {usual,
                         H5T_NATIVE_FLOAT,
                         H5T_NATIVE_DOUBLE,
                         H5T_NATIVE_INT64,
                         H5T_NATIVE_INT32,
                         H5T_NATIVE_UINT8,
                         H5T_NATIVE_INT8,
                         H5T_STD_I64BE};
  return in.ConsumeBool() ? usual : types[in.ConsumeIntegralInRange<size_t>(0, 7)];
}

// The usual shape, or one with a dimension changed, added or dropped.
std::vector<hsize_t> shape_like(FuzzedDataProvider& in, std::vector<hsize_t> dims) {
  switch (in.ConsumeIntegralInRange(0, 5)) {
    case 0:
      if (!dims.empty())
        dims[in.ConsumeIntegralInRange<size_t>(0, dims.size() - 1)] =
            in.ConsumeIntegralInRange<hsize_t>(0, 7);
      break;
    case 1:
      dims.push_back(in.ConsumeIntegralInRange<hsize_t>(0, 3));
      break;
    case 2:
      if (!dims.empty()) dims.pop_back();
      break;
    default:
      break;
  }
  return dims;
}

std::string some_string(FuzzedDataProvider& in, const char* usual) {
  return in.ConsumeBool() ? std::string(usual) : in.ConsumeRandomLengthString(24);
}

// A root attribute: absent, as written, or another type (strings fixed or variable, numbers).
void root_attribute(hid_t file, const char* name, const char* usual_text, double usual_number,
                    FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 5)) {
    case 0:
      return;
    case 1:
      if (usual_text) {
        write_strings(file, name, {usual_text}, true, false, true);
      } else {
        const hid_t t = H5T_NATIVE_DOUBLE;
        const hid_t space = H5Screate(H5S_SCALAR);
        const hid_t a = H5Acreate2(file, name, t, space, H5P_DEFAULT, H5P_DEFAULT);
        H5Awrite(a, t, &usual_number);
        H5Aclose(a);
        H5Sclose(space);
      }
      return;
    case 2:
      write_strings(file, name, {some_string(in, usual_text ? usual_text : "1")}, true,
                    in.ConsumeBool(), true);
      return;
    case 3:
      write_strings(file, name, {some_string(in, usual_text ? usual_text : "1"), "x"}, false,
                    in.ConsumeBool(), true);
      return;
    default: {
      std::vector<hsize_t> dims;
      if (in.ConsumeBool()) dims.push_back(in.ConsumeIntegralInRange<hsize_t>(0, 3));
      write_values(file, name, numeric_type(in, H5T_NATIVE_INT64), dims, in, true);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool quiet = [] { return H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0; }();
  (void)quiet;
  FuzzedDataProvider in(data, size);
  const std::string path = mp::fuzz::scratch_path(".h5");
  {
    const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file < 0) return 0;
    root_attribute(file, "format", "mobileposer-dataset", 0, in);
    root_attribute(file, "version", nullptr, 1, in);
    root_attribute(file, "fps", nullptr, 30, in);
    root_attribute(file, "source", "amass", 0, in);
    root_attribute(file, "has_translation", nullptr, 1, in);
    root_attribute(file, "sensor_set", "mobileposer", 0, in);
    root_attribute(file, "body_model_sha256", "0123456789abcdef", 0, in);
    root_attribute(file, "body_model", "builtin", 0, in);

    const int sequences = in.ConsumeIntegralInRange(0, 3);
    std::vector<int64_t> offsets{0};
    for (int s = 0; s < sequences; ++s)
      offsets.push_back(offsets.back() + in.ConsumeIntegralInRange(0, 4));
    const hsize_t n = static_cast<hsize_t>(offsets.back());
    const hsize_t count = static_cast<hsize_t>(sequences);

    const hid_t frames = H5Gcreate2(file, "frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const struct {
      const char* name;
      std::vector<hsize_t> dims;
      hid_t type;
    } fields[] = {
        {"acc", {n, 5, 3}, H5T_NATIVE_FLOAT},      {"ori", {n, 5, 3, 3}, H5T_NATIVE_FLOAT},
        {"pose", {n, 24, 3, 3}, H5T_NATIVE_FLOAT}, {"tran", {n, 3}, H5T_NATIVE_FLOAT},
        {"joints", {n, 24, 3}, H5T_NATIVE_FLOAT},  {"contact", {n, 2}, H5T_NATIVE_UINT8},
        {"present", {n, 5}, H5T_NATIVE_UINT8}};
    for (const auto& f : fields) {
      if (in.ConsumeIntegralInRange(0, 9) == 0) continue;  // absent
      write_values(frames, f.name, numeric_type(in, f.type), shape_like(in, f.dims), in, false);
    }
    H5Gclose(frames);

    const hid_t seqs = H5Gcreate2(file, "sequences", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    switch (in.ConsumeIntegralInRange(0, 3)) {
      case 0:
        break;
      case 1: {  // as written, or with one offset replaced
        if (in.ConsumeBool())
          offsets[in.ConsumeIntegralInRange<size_t>(0, offsets.size() - 1)] =
              in.ConsumeIntegral<int64_t>();
        const hsize_t len = offsets.size();
        const hid_t space = H5Screate_simple(1, &len, nullptr);
        const hid_t d = H5Dcreate2(seqs, "offsets", H5T_NATIVE_INT64, space, H5P_DEFAULT,
                                   H5P_DEFAULT, H5P_DEFAULT);
        H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, offsets.data());
        H5Dclose(d);
        H5Sclose(space);
        break;
      }
      default:
        write_values(seqs, "offsets", numeric_type(in, H5T_NATIVE_INT64),
                     shape_like(in, {count + 1}), in, false);
    }
    if (in.ConsumeIntegralInRange(0, 9) != 0) {
      std::vector<std::string> names;
      const int how_many = in.ConsumeBool() ? sequences : in.ConsumeIntegralInRange(0, 4);
      for (int s = 0; s < how_many; ++s) names.push_back(in.ConsumeRandomLengthString(12));
      if (in.ConsumeIntegralInRange(0, 5) == 0) {
        write_values(seqs, "names", H5T_NATIVE_INT32, {count}, in, false);
      } else {
        write_strings(seqs, "names", names, false, in.ConsumeBool(), false);
      }
    }
    if (in.ConsumeIntegralInRange(0, 9) != 0) {
      write_values(seqs, "shape", numeric_type(in, H5T_NATIVE_FLOAT), shape_like(in, {count, 10}),
                   in, false);
    }
    H5Gclose(seqs);
    H5Fclose(file);
  }
  mp::fuzz::expect_clean_rejection(path, [&] {
    const mp::io::DatasetReader reader(path);
    reader.shapes();
    reader.attributes();
    for (int64_t s = 0; s < reader.num_sequences() && s < 4; ++s) reader.read_sequence(s);
    const int64_t end = reader.num_frames() < 8 ? reader.num_frames() : 8;
    for (const char* field : {"acc", "ori", "pose", "tran", "joints", "contact", "present"}) {
      reader.read_frames(field, 0, end);
    }
  });
  return 0;
}
