// The dataset reader (io/dataset_file.h): h5py's forms of the format (any numeric type for float
// fields, uint8, other integers and enums such as h5py's bool for u8 fields, fixed- or
// variable-length names), datasets held in memory, and the finiteness checks of read values.
// HDF5 helpers: detail/hdf5.h; the writer: dataset_writer.cpp.
#include "io/dataset_file.h"

#include <ATen/ATen.h>
#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <system_error>

#include "core/error.h"
#include "core/tensor_check.h"
#include "io/detail/dataset_fields.h"
#include "io/detail/hdf5.h"

namespace mp::io {
namespace {
namespace fs = std::filesystem;
using detail::dataset_dims;
using detail::describe_dataset;
using detail::field_shape;
using detail::field_specs;
using detail::FieldSpec;
using detail::Handle;
using detail::open_dataset;
using detail::read_double_attribute;
using detail::read_rows;
using detail::read_string_attribute;

// How a /frames field is read: float fields through HDF5's conversion to float32 (from any
// integer or float type); u8 fields directly when stored as 8-bit unsigned, else through int64
// (enums, h5py's bool, through their base integer) with a range check.
struct FrameField {
  Handle dataset;
  bool direct = true;    // u8 fields: stored as uint8
  bool is_enum = false;  // stored as an enum: read its native form, then its base integer
  size_t enum_size = 0;  // bytes per stored enum value
  bool enum_signed = false;
};

FrameField open_frame_field(hid_t root, const FieldSpec& spec,
                            const std::vector<int64_t>& offsets) {
  const std::string full = std::string("/frames/") + spec.name;
  if (H5Lexists(root, "/frames", H5P_DEFAULT) <= 0 ||
      H5Lexists(root, full.c_str(), H5P_DEFAULT) <= 0) {
    throw Error::bad_input(full + ": missing");
  }
  FrameField field;
  field.dataset = open_dataset(root, full);
  const Handle type(H5Dget_type(field.dataset.get()), H5Tclose);
  const H5T_class_t type_class = H5Tget_class(type.get());
  const bool numeric = type_class == H5T_INTEGER || type_class == H5T_FLOAT;
  const std::vector<int64_t> expected = field_shape(spec, offsets.back());
  const std::string wanted = std::string(spec.is_u8 ? "an integer" : "a numeric") +
                             " dataset of shape " + core::shape_string(expected);
  if (spec.is_u8 ? !(type_class == H5T_INTEGER || type_class == H5T_ENUM) : !numeric) {
    throw Error::bad_input(full + ": expected " + wanted + ", found " +
                           describe_dataset(field.dataset.get()));
  }
  const auto dims = dataset_dims(field.dataset.get());
  const std::vector<int64_t> found(dims.begin(), dims.end());
  if (found != expected) {
    throw Error::bad_input(full + ": expected shape " + core::shape_string(expected) + ", found " +
                           core::shape_string(found) + " (" +
                           describe_dataset(field.dataset.get()) + ")");
  }
  if (spec.is_u8) {
    field.direct = type_class == H5T_INTEGER && H5Tget_size(type.get()) == 1 &&
                   H5Tget_sign(type.get()) == H5T_SGN_NONE;
    if (type_class == H5T_ENUM) {
      const Handle base(H5Tget_super(type.get()), H5Tclose);
      field.is_enum = true;
      field.enum_size = H5Tget_size(base.get());
      field.enum_signed = H5Tget_sign(base.get()) != H5T_SGN_NONE;
      if (field.enum_size > 8)
        throw Error::bad_input(full + ": expected " + wanted + ", found " +
                               detail::describe_type(type.get()));
    }
  }
  return field;
}

}  // namespace

struct DatasetReader::Impl {
  std::string path;
  Handle file;
  DatasetAttributes attributes;
  std::vector<int64_t> offsets;
  std::vector<std::string> names;
  at::Tensor shapes;
  std::map<std::string, FrameField> frames;
  std::map<std::string, at::Tensor> memory;  // all frames per field, when held in memory

  // "sequence 3 ('a/b.npz')": the sequence holding frame `frame`, for messages.
  std::string sequence_of(int64_t frame) const {
    const auto it = std::upper_bound(offsets.begin(), offsets.end(), frame);
    const auto index = std::max<int64_t>(0, static_cast<int64_t>(it - offsets.begin()) - 1);
    if (index >= static_cast<int64_t>(names.size())) return "";
    return " (sequence " + std::to_string(index) + " '" + names[index] + "')";
  }
};

DatasetReader::DatasetReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  detail::silence_hdf5();
  auto& m = *impl_;
  m.path = path;
  try {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error::bad_input("no such file");
    if (H5Fis_hdf5(path.c_str()) <= 0) {
      throw Error::bad_input("not an HDF5 file");
    }
    m.file = Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!m.file.valid())
      throw Error::bad_input(detail::with_detail("cannot open HDF5 file (truncated or corrupt?)"));
    const hid_t root = m.file.get();
    if (!detail::has_attribute(root, "format") ||
        read_string_attribute(root, "format") != "mobileposer-dataset") {
      throw Error::bad_input(
          "not a mobileposer dataset (attribute format = \"mobileposer-dataset\" missing)");
    }
    // Compared as a double: casting a huge stored value to int64_t was undefined (found by
    // fuzzing under UBSan).
    const double version = read_double_attribute(root, "version");
    if (version != static_cast<double>(kDatasetVersion)) {
      char text[32];
      std::snprintf(text, sizeof text, "%g", version);
      throw Error::bad_input("dataset version " + std::string(text) +
                             " is not supported; expected " + std::to_string(kDatasetVersion));
    }
    m.attributes.fps = read_double_attribute(root, "fps");
    m.attributes.source = read_string_attribute(root, "source");
    m.attributes.has_translation = read_double_attribute(root, "has_translation") != 0;
    m.attributes.sensor_set = read_string_attribute(root, "sensor_set");
    m.attributes.body_model_sha256 = read_string_attribute(root, "body_model_sha256");
    if (detail::has_attribute(root, "body_model"))
      m.attributes.body_model = read_string_attribute(root, "body_model");
    for (const char* name : {"/sequences/offsets", "/sequences/names", "/sequences/shape"}) {
      if (H5Lexists(root, "/sequences", H5P_DEFAULT) <= 0 ||
          H5Lexists(root, name, H5P_DEFAULT) <= 0) {
        throw Error::bad_input(std::string(name) + ": missing");
      }
    }
    const Handle offsets = open_dataset(root, "/sequences/offsets");
    {
      const Handle type(H5Dget_type(offsets.get()), H5Tclose);
      const auto offset_dims = dataset_dims(offsets.get());
      if (H5Tget_class(type.get()) != H5T_INTEGER || offset_dims.size() != 1 ||
          offset_dims[0] < 1) {
        throw Error::bad_input("/sequences/offsets: expected a 1-d integer dataset (S+1,), found " +
                               describe_dataset(offsets.get()));
      }
      m.offsets.assign(offset_dims[0], 0);
      try {
        read_rows(offsets.get(), H5T_NATIVE_INT64, m.offsets.data(), 0, offset_dims[0]);
      } catch (const Error& e) {
        throw e.with_file("/sequences/offsets");
      }
    }
    const Handle names = open_dataset(root, "/sequences/names");
    m.names = detail::read_names(names.get());
    const int64_t sequences = static_cast<int64_t>(m.offsets.size()) - 1;
    if (static_cast<int64_t>(m.names.size()) != sequences) {
      throw Error::bad_input("/sequences/names: expected " + std::to_string(sequences) +
                             " names (one per sequence of /sequences/offsets), found " +
                             std::to_string(m.names.size()));
    }
    if (m.offsets[0] != 0) {
      throw Error::bad_input("/sequences/offsets: expected 0 first, found " +
                             std::to_string(m.offsets[0]));
    }
    for (size_t i = 1; i < m.offsets.size(); ++i) {
      if (m.offsets[i] < m.offsets[i - 1]) {
        throw Error::bad_input("/sequences/offsets: expected non-decreasing values, found " +
                               std::to_string(m.offsets[i]) + " after " +
                               std::to_string(m.offsets[i - 1]) + " at index " + std::to_string(i));
      }
    }
    const Handle shape = open_dataset(root, "/sequences/shape");
    {
      const Handle type(H5Dget_type(shape.get()), H5Tclose);
      const H5T_class_t type_class = H5Tget_class(type.get());
      const auto shape_dims = dataset_dims(shape.get());
      if ((type_class != H5T_FLOAT && type_class != H5T_INTEGER) || shape_dims.size() != 2 ||
          static_cast<int64_t>(shape_dims[0]) != sequences || shape_dims[1] != 10) {
        throw Error::bad_input("/sequences/shape: expected a numeric dataset of shape (" +
                               std::to_string(sequences) + ", 10), found " +
                               describe_dataset(shape.get()));
      }
    }
    m.shapes = at::zeros({sequences, 10}, at::kFloat);
    try {
      read_rows(shape.get(), H5T_NATIVE_FLOAT, m.shapes.data_ptr<float>(), 0, sequences);
    } catch (const Error& e) {
      throw e.with_file("/sequences/shape");
    }
    for (const auto& spec : field_specs())
      m.frames[spec.name] = open_frame_field(root, spec, m.offsets);
  } catch (const Error& e) {
    throw e.with_file(path);
  }
}

DatasetReader::DatasetReader(const std::string& path, const DatasetAttributes& attributes,
                             const std::vector<SequenceRecord>& records)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.path = path;
  m.attributes = attributes;
  m.shapes = at::zeros({static_cast<int64_t>(records.size()), 10}, at::kFloat);
  std::map<std::string, std::vector<at::Tensor>> parts;
  for (size_t s = 0; s < records.size(); ++s) {
    const auto& r = records[s];
    const int64_t n = r.frames();
    const auto data = detail::record_fields(r);
    for (size_t f = 0; f < data.size(); ++f) {
      const auto& spec = field_specs()[f];
      try {
        MP_CHECK_INPUT(data[f]->defined(), std::string(spec.name) + ": missing");
        parts[spec.name].push_back(detail::prepare(*data[f], spec, n, r.name));
      } catch (const Error& e) {
        throw e.with_file(path + ": " + r.name);
      }
    }
    if (r.shape.defined()) {
      const auto shape = r.shape.reshape({-1}).to(at::kFloat);
      MP_CHECK_INPUT(shape.numel() == 10, path + ": " + r.name +
                                              ": shape: expected 10 values, found " +
                                              std::to_string(shape.numel()));
      m.shapes[static_cast<int64_t>(s)].copy_(shape);
    }
    m.names.push_back(r.name);
    m.offsets.push_back(m.offsets.empty() ? n : m.offsets.back() + n);
  }
  m.offsets.insert(m.offsets.begin(), 0);
  for (const auto& spec : field_specs()) {
    m.memory[spec.name] = records.empty()
                              ? at::zeros(field_shape(spec, 0), spec.is_u8 ? at::kByte : at::kFloat)
                              : at::cat(parts[spec.name], 0);
  }
}

DatasetReader::~DatasetReader() = default;
DatasetReader::DatasetReader(DatasetReader&&) noexcept = default;
DatasetReader& DatasetReader::operator=(DatasetReader&&) noexcept = default;

const std::string& DatasetReader::path() const { return impl_->path; }
const DatasetAttributes& DatasetReader::attributes() const { return impl_->attributes; }
int64_t DatasetReader::num_sequences() const { return static_cast<int64_t>(impl_->names.size()); }
int64_t DatasetReader::num_frames() const { return impl_->offsets.back(); }
const std::vector<int64_t>& DatasetReader::offsets() const { return impl_->offsets; }
const std::vector<std::string>& DatasetReader::names() const { return impl_->names; }
at::Tensor DatasetReader::shapes() const { return impl_->shapes; }

at::Tensor DatasetReader::read_frames(const std::string& field, int64_t begin, int64_t end) const {
  const auto& spec = detail::field_spec(field);
  const auto& m = *impl_;
  MP_CHECK_INPUT(begin >= 0 && begin <= end && end <= num_frames(),
                 m.path + ": frames [" + std::to_string(begin) + ", " + std::to_string(end) +
                     ") out of range");
  if (!m.memory.empty()) return m.memory.at(spec.name).narrow(0, begin, end - begin).clone();
  const std::vector<int64_t> sizes = field_shape(spec, end - begin);
  const std::string where = m.path + ": /frames/" + field;
  const FrameField& stored = m.frames.at(field);
  const auto count = static_cast<hsize_t>(end - begin);
  const std::string what = "cannot read frames [" + std::to_string(begin) + ", " +
                           std::to_string(end) +
                           "); expected readable stored data, found a truncated or corrupt chunk";
  const auto read = [&](hid_t mem_type, void* data) {
    try {
      read_rows(stored.dataset.get(), mem_type, data, static_cast<hsize_t>(begin), count);
    } catch (const Error& e) {
      const std::string detail = e.what();
      const auto open = detail.find(" (HDF5: ");
      throw Error::bad_input(where + ": " + what +
                             (open == std::string::npos ? "" : detail.substr(open)));
    }
  };
  if (!spec.is_u8) {
    auto out = at::empty(sizes, at::kFloat);
    read(H5T_NATIVE_FLOAT, out.data_ptr());
    // Not checked for NaN here: eval skips non-finite items with a reason (evaluate_test).
    return out;
  }
  auto out = at::empty(sizes, at::kByte);
  if (stored.direct) {
    read(H5T_NATIVE_UINT8, out.data_ptr());
    return out;
  }
  std::vector<int64_t> wide(static_cast<size_t>(out.numel()));
  if (stored.is_enum) {
    const Handle type(H5Dget_type(stored.dataset.get()), H5Tclose);
    const Handle native(H5Tget_native_type(type.get(), H5T_DIR_ASCEND), H5Tclose);
    std::vector<uint8_t> raw(wide.size() * stored.enum_size);
    read(native.get(), raw.data());
    for (size_t i = 0; i < wide.size(); ++i) {
      uint64_t bits = 0;
      std::memcpy(&bits, &raw[i * stored.enum_size], stored.enum_size);
      wide[i] = detail::enum_integer(bits, stored.enum_size, stored.enum_signed);
    }
  } else {
    read(H5T_NATIVE_INT64, wide.data());
  }
  auto* bytes = out.data_ptr<uint8_t>();
  const int64_t per_frame = out.numel() / std::max<int64_t>(1, end - begin);
  for (size_t i = 0; i < wide.size(); ++i) {
    if (wide[i] < 0 || wide[i] > 255) {
      const int64_t frame = begin + static_cast<int64_t>(i) / per_frame;
      throw Error::bad_input(where + ": expected values in [0, 255], found " +
                             std::to_string(wide[i]) + " at frame " + std::to_string(frame) +
                             m.sequence_of(frame));
    }
    bytes[i] = static_cast<uint8_t>(wide[i]);
  }
  return out;
}

SequenceRecord DatasetReader::read_sequence(int64_t index) const {
  MP_CHECK_INPUT(index >= 0 && index < num_sequences(),
                 impl_->path + ": sequence " + std::to_string(index) + " out of range [0, " +
                     std::to_string(num_sequences()) + ")");
  const int64_t begin = impl_->offsets[index], end = impl_->offsets[index + 1];
  SequenceRecord r;
  r.name = impl_->names[index];
  r.acc = read_frames("acc", begin, end);
  r.ori = read_frames("ori", begin, end);
  r.pose = read_frames("pose", begin, end);
  r.tran = read_frames("tran", begin, end);
  r.joints = read_frames("joints", begin, end);
  r.contact = read_frames("contact", begin, end);
  r.present = read_frames("present", begin, end);
  r.shape = impl_->shapes[index].clone();
  return r;
}

void require_finite(const SequenceRecord& record, const std::string& path, int64_t sequence,
                    const std::vector<std::string>& fields) {
  for (const auto& field : fields) {
    const at::Tensor* t = field == "acc"      ? &record.acc
                          : field == "ori"    ? &record.ori
                          : field == "pose"   ? &record.pose
                          : field == "tran"   ? &record.tran
                          : field == "joints" ? &record.joints
                                              : nullptr;
    MP_CHECK(t != nullptr, "require_finite: unknown field " + field);
    if (!t->defined() || t->numel() == 0) continue;
    const std::string problem = describe_non_finite(*t);
    if (problem.empty()) continue;
    throw Error::bad_input(path + ": /frames/" + field + ": sequence " + std::to_string(sequence) +
                           " (" + record.name + "): " + problem);
  }
}

std::string describe_non_finite(const at::Tensor& t) {
  if (!t.defined() || t.numel() == 0 || !at::is_floating_point(t)) return "";
  const auto bad = at::logical_not(at::isfinite(t)).reshape({t.size(0), -1}).any(1);
  if (!bad.any().item<bool>()) return "";
  const int64_t frame = bad.nonzero()[0][0].item<int64_t>();
  const auto row = t.select(0, frame).reshape({-1});
  const auto first = row.index({at::logical_not(at::isfinite(row))})[0].item<double>();
  return std::string("non-finite value (") +
         (std::isnan(first) ? "nan"
          : first > 0       ? "inf"
                            : "-inf") +
         ") at frame " + std::to_string(frame);
}

}  // namespace mp::io
