// HDF5 dataset files through the HDF5 C API (the only place that includes hdf5.h besides other
// io/*.cpp). Layout: DESIGN.md "Data formats the project owns".
#include "io/dataset_file.h"

#include <ATen/ATen.h>
#include <hdf5.h>

#include <filesystem>
#include <map>
#include <system_error>

#include "core/error.h"
#include "core/interrupt.h"
#include "core/tensor_check.h"

namespace mp::io {
namespace {
namespace fs = std::filesystem;

struct FieldSpec {
  const char* name;
  std::vector<hsize_t> frame_dims;
  bool is_u8;
};

const std::vector<FieldSpec>& field_specs() {
  static const std::vector<FieldSpec> specs = {
      {"acc", {kNumSlots, 3}, false},  {"ori", {kNumSlots, 3, 3}, false}, {"pose", {24, 3, 3}, false},
      {"tran", {3}, false},            {"joints", {24, 3}, false},        {"contact", {2}, true},
      {"present", {kNumSlots}, true}};
  return specs;
}

const FieldSpec& field_spec(const std::string& name) {
  for (const auto& spec : field_specs()) {
    if (name == spec.name) return spec;
  }
  throw Error::bad_input("unknown dataset field '" + name + "'");
}

void silence_hdf5() {
  static const bool once = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)once;
}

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

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw Error::bad_input(what);
  return id;
}
void check_status(herr_t status, const std::string& what) {
  if (status < 0) throw Error::bad_input(what);
}

Handle string_type() {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  return type;
}

void write_string_attribute(hid_t object, const char* name, const std::string& value) {
  const Handle type = string_type();
  const Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  if (H5Aexists(object, name) > 0) H5Adelete(object, name);
  const Handle attribute(check(H5Acreate2(object, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                               std::string("cannot create attribute ") + name),
                         H5Aclose);
  const char* data = value.c_str();
  check_status(H5Awrite(attribute.get(), type.get(), &data), std::string("cannot write attribute ") + name);
}

template <typename T>
void write_scalar_attribute(hid_t object, const char* name, hid_t type, T value) {
  const Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  if (H5Aexists(object, name) > 0) H5Adelete(object, name);
  const Handle attribute(check(H5Acreate2(object, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                               std::string("cannot create attribute ") + name),
                         H5Aclose);
  check_status(H5Awrite(attribute.get(), type, &value), std::string("cannot write attribute ") + name);
}

bool has_attribute(hid_t object, const char* name) { return H5Aexists(object, name) > 0; }

std::string read_string_attribute(hid_t object, const char* name) {
  if (!has_attribute(object, name)) throw Error::bad_input(std::string("attribute '") + name + "' missing");
  const Handle attribute(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  const Handle file_type(H5Aget_type(attribute.get()), H5Tclose);
  if (H5Tget_class(file_type.get()) != H5T_STRING) {
    throw Error::bad_input(std::string("attribute '") + name + "' is not a string");
  }
  if (H5Tis_variable_str(file_type.get()) > 0) {
    const Handle type = string_type();
    char* data = nullptr;
    check_status(H5Aread(attribute.get(), type.get(), &data), std::string("cannot read attribute ") + name);
    std::string value = data ? data : "";
    const Handle space(H5Aget_space(attribute.get()), H5Sclose);
    H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, &data);
    return value;
  }
  const size_t size = H5Tget_size(file_type.get());
  std::string value(size, '\0');
  check_status(H5Aread(attribute.get(), file_type.get(), value.data()), std::string("cannot read attribute ") + name);
  value.resize(value.find('\0') == std::string::npos ? value.size() : value.find('\0'));
  return value;
}

double read_double_attribute(hid_t object, const char* name) {
  if (!has_attribute(object, name)) throw Error::bad_input(std::string("attribute '") + name + "' missing");
  const Handle attribute(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  double value = 0;
  check_status(H5Aread(attribute.get(), H5T_NATIVE_DOUBLE, &value), std::string("cannot read attribute ") + name);
  return value;
}

Handle create_extendible(hid_t group, const char* name, hid_t type, const std::vector<hsize_t>& frame_dims,
                         hsize_t chunk, int level) {
  std::vector<hsize_t> dims{0}, max_dims{H5S_UNLIMITED}, chunk_dims{chunk};
  for (hsize_t d : frame_dims) {
    dims.push_back(d);
    max_dims.push_back(d);
    chunk_dims.push_back(d);
  }
  const Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max_dims.data()), H5Sclose);
  const Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(plist.get(), static_cast<int>(chunk_dims.size()), chunk_dims.data());
  if (level > 0) {
    H5Pset_shuffle(plist.get());
    H5Pset_deflate(plist.get(), static_cast<unsigned>(level));
  }
  return Handle(check(H5Dcreate2(group, name, type, space.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT),
                      std::string("cannot create dataset ") + name),
                H5Dclose);
}

std::vector<hsize_t> dataset_dims(hid_t dataset) {
  const Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

// Appends `count` rows from `data` (row size = product of the other dims) to an extendible dataset.
void append_rows(hid_t dataset, hid_t mem_type, const void* data, hsize_t count) {
  if (count == 0) return;
  auto dims = dataset_dims(dataset);
  const hsize_t start = dims[0];
  dims[0] += count;
  check_status(H5Dset_extent(dataset, dims.data()), "cannot extend dataset");
  const Handle file_space(H5Dget_space(dataset), H5Sclose);
  std::vector<hsize_t> offset(dims.size(), 0), block = dims;
  offset[0] = start;
  block[0] = count;
  H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, offset.data(), nullptr, block.data(), nullptr);
  const Handle mem_space(H5Screate_simple(static_cast<int>(block.size()), block.data(), nullptr), H5Sclose);
  check_status(H5Dwrite(dataset, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data),
               "cannot write dataset");
}

void read_rows(hid_t dataset, hid_t mem_type, void* data, hsize_t begin, hsize_t count) {
  if (count == 0) return;
  auto dims = dataset_dims(dataset);
  const Handle file_space(H5Dget_space(dataset), H5Sclose);
  std::vector<hsize_t> offset(dims.size(), 0), block = dims;
  offset[0] = begin;
  block[0] = count;
  H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, offset.data(), nullptr, block.data(), nullptr);
  const Handle mem_space(H5Screate_simple(static_cast<int>(block.size()), block.data(), nullptr), H5Sclose);
  check_status(H5Dread(dataset, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data),
               "cannot read dataset");
}

std::vector<std::string> read_names(hid_t dataset) {
  const auto dims = dataset_dims(dataset);
  std::vector<std::string> names;
  if (dims.empty() || dims[0] == 0) return names;
  const Handle type = string_type();
  std::vector<char*> raw(dims[0], nullptr);
  check_status(H5Dread(dataset, type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()), "cannot read names");
  for (char* s : raw) names.emplace_back(s ? s : "");
  const Handle space(H5Dget_space(dataset), H5Sclose);
  H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, raw.data());
  return names;
}

void set_rows(hid_t dataset, hsize_t rows) {
  auto dims = dataset_dims(dataset);
  dims[0] = rows;
  check_status(H5Dset_extent(dataset, dims.data()), "cannot resize dataset");
}

at::Tensor prepare(const at::Tensor& tensor, const std::string& name, const FieldSpec& spec, int64_t frames,
                   const std::string& sequence) {
  std::vector<int64_t> expected{frames};
  for (hsize_t d : spec.frame_dims) expected.push_back(static_cast<int64_t>(d));
  try {
    MP_CHECK_SHAPE(tensor, expected, name);
  } catch (const Error& e) {
    throw e.with_file(sequence);
  }
  return tensor.to(spec.is_u8 ? at::kByte : at::kFloat).contiguous();
}

}  // namespace

struct DatasetWriter::Impl {
  std::string path, temp_path;
  DatasetWriterOptions options;
  Handle file;
  std::map<std::string, Handle> frames;
  Handle offsets, names_dataset, shapes;
  std::vector<std::string> names;
  std::vector<int64_t> offset_values{0};
  bool closed = false, keep_temp = false;
  // Sequences not yet on disk. Writing whole chunks at once keeps HDF5 from re-reading and
  // re-compressing a partial chunk per sequence (10x slower on short clips).
  std::vector<io::SequenceRecord> pending;
  int64_t pending_frames = 0;
  size_t written_sequences = 0;

  void write_pending();
};

void DatasetWriter::Impl::write_pending() {
  if (pending.empty()) return;
  for (const auto& spec : field_specs()) {
    std::vector<at::Tensor> parts;
    for (const auto& record : pending) {
      const std::map<std::string, const at::Tensor*> fields = {
          {"acc", &record.acc},       {"ori", &record.ori},         {"pose", &record.pose},
          {"tran", &record.tran},     {"joints", &record.joints},   {"contact", &record.contact},
          {"present", &record.present}};
      parts.push_back(*fields.at(spec.name));
    }
    const auto block = at::cat(parts, 0).contiguous();
    append_rows(frames[spec.name].get(), spec.is_u8 ? H5T_NATIVE_UINT8 : H5T_NATIVE_FLOAT, block.data_ptr(),
                static_cast<hsize_t>(block.size(0)));
  }
  // Frames first, then the sequence tables: a file cut off in between still lists only complete
  // sequences, which is what --resume relies on.
  const Handle type = string_type();
  std::vector<const char*> new_names;
  std::vector<at::Tensor> new_shapes;
  for (size_t i = written_sequences; i < names.size(); ++i) new_names.push_back(names[i].c_str());
  for (const auto& record : pending) new_shapes.push_back(record.shape);
  append_rows(names_dataset.get(), type.get(), new_names.data(), new_names.size());
  const auto shape_block = at::stack(new_shapes, 0).contiguous();
  append_rows(shapes.get(), H5T_NATIVE_FLOAT, shape_block.data_ptr<float>(), pending.size());
  append_rows(offsets.get(), H5T_NATIVE_INT64, offset_values.data() + written_sequences + 1, pending.size());
  H5Fflush(file.get(), H5F_SCOPE_GLOBAL);
  written_sequences = names.size();
  pending.clear();
  pending_frames = 0;
}

DatasetWriter::DatasetWriter(const std::string& path, const DatasetAttributes& attributes,
                             const DatasetWriterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  silence_hdf5();
  auto& m = *impl_;
  m.path = path;
  m.temp_path = path + ".tmp";
  m.options = options;
  m.keep_temp = options.resume;
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) {
    throw Error::bad_input(path + ": cannot write: folder '" + parent.string() + "' does not exist");
  }
  bool reopen = false;
  if (options.resume) {
    if (!fs::exists(m.temp_path) && fs::exists(path)) fs::copy_file(path, m.temp_path, ec);
    reopen = fs::exists(m.temp_path);
  } else {
    fs::remove(m.temp_path, ec);
  }
  try {
    if (reopen) {
      m.file = Handle(H5Fopen(m.temp_path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
      if (!m.file.valid()) throw Error::bad_input("cannot reopen for --resume (not an HDF5 file)");
    } else {
      m.file = Handle(H5Fcreate(m.temp_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
      if (!m.file.valid()) throw Error::bad_input("cannot create file (is the folder writable?)");
    }
  } catch (const Error& e) {
    throw e.with_file(reopen ? m.temp_path : path);
  }
  const hid_t root = m.file.get();
  if (reopen) {
    const std::string source = read_string_attribute(root, "source");
    const double fps = read_double_attribute(root, "fps");
    const std::string sensor_set = read_string_attribute(root, "sensor_set");
    const std::string sha = read_string_attribute(root, "body_model_sha256");
    if (source != attributes.source || fps != attributes.fps || sensor_set != attributes.sensor_set ||
        sha != attributes.body_model_sha256) {
      throw Error::bad_input(m.temp_path + ": --resume: existing file was written with other settings (source " +
                             source + ", fps " + std::to_string(fps) + ", sensors " + sensor_set +
                             ", body model " + sha.substr(0, 12) + "); remove it or drop --resume");
    }
    for (const auto& spec : field_specs()) {
      m.frames[spec.name] = Handle(H5Dopen2(root, (std::string("/frames/") + spec.name).c_str(), H5P_DEFAULT),
                                   H5Dclose);
    }
    m.offsets = Handle(H5Dopen2(root, "/sequences/offsets", H5P_DEFAULT), H5Dclose);
    m.names_dataset = Handle(H5Dopen2(root, "/sequences/names", H5P_DEFAULT), H5Dclose);
    m.shapes = Handle(H5Dopen2(root, "/sequences/shape", H5P_DEFAULT), H5Dclose);
    m.names = read_names(m.names_dataset.get());
    const hsize_t count = dataset_dims(m.offsets.get())[0];
    m.offset_values.assign(count, 0);
    read_rows(m.offsets.get(), H5T_NATIVE_INT64, m.offset_values.data(), 0, count);
    // An interruption may have left frames beyond the last complete sequence: drop them.
    const hsize_t sequences = std::min<hsize_t>(m.names.size(), count - 1);
    m.names.resize(sequences);
    m.offset_values.resize(sequences + 1);
    for (const auto& spec : field_specs()) set_rows(m.frames[spec.name].get(), m.offset_values.back());
    set_rows(m.offsets.get(), sequences + 1);
    set_rows(m.names_dataset.get(), sequences);
    set_rows(m.shapes.get(), sequences);
    m.written_sequences = sequences;
    return;
  }
  write_string_attribute(root, "format", "mobileposer-dataset");
  write_scalar_attribute<int64_t>(root, "version", H5T_NATIVE_INT64, kDatasetVersion);
  write_scalar_attribute<double>(root, "fps", H5T_NATIVE_DOUBLE, attributes.fps);
  write_string_attribute(root, "source", attributes.source);
  write_scalar_attribute<uint8_t>(root, "has_translation", H5T_NATIVE_UINT8, attributes.has_translation ? 1 : 0);
  write_string_attribute(root, "sensor_set", attributes.sensor_set);
  write_string_attribute(root, "body_model_sha256", attributes.body_model_sha256);
  write_string_attribute(root, "body_model", attributes.body_model);
  const Handle frames_group(H5Gcreate2(root, "frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  const Handle sequences_group(H5Gcreate2(root, "sequences", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  const hsize_t chunk = static_cast<hsize_t>(std::max<int64_t>(1, options.chunk_frames));
  for (const auto& spec : field_specs()) {
    m.frames[spec.name] = create_extendible(frames_group.get(), spec.name,
                                            spec.is_u8 ? H5T_STD_U8LE : H5T_IEEE_F32LE, spec.frame_dims, chunk,
                                            options.compression_level);
  }
  m.offsets = create_extendible(sequences_group.get(), "offsets", H5T_STD_I64LE, {}, 1024, 0);
  const Handle type = string_type();
  m.names_dataset = create_extendible(sequences_group.get(), "names", type.get(), {}, 256, 0);
  m.shapes = create_extendible(sequences_group.get(), "shape", H5T_IEEE_F32LE, {10}, 256, 0);
  const int64_t zero = 0;
  append_rows(m.offsets.get(), H5T_NATIVE_INT64, &zero, 1);
}

DatasetWriter::~DatasetWriter() {
  auto& m = *impl_;
  if (m.closed) return;
  if (m.keep_temp || core::interrupted()) {
    try {
      m.write_pending();  // keep finished sequences for --resume
    } catch (const std::exception&) {
    }
  }
  m.frames.clear();
  m.offsets.reset();
  m.names_dataset.reset();
  m.shapes.reset();
  m.file.reset();
  // After Ctrl-C the partial file is kept so that --resume can continue it.
  if (!m.keep_temp && !core::interrupted()) {
    std::error_code ec;
    fs::remove(m.temp_path, ec);
  }
}

const std::vector<std::string>& DatasetWriter::names() const { return impl_->names; }

void DatasetWriter::append(const SequenceRecord& record) {
  auto& m = *impl_;
  MP_CHECK(!m.closed, "append after close");
  const int64_t n = record.frames();
  MP_CHECK_INPUT(n > 0, record.name + ": no frames");
  std::map<std::string, at::Tensor> data = {{"acc", record.acc},         {"ori", record.ori},
                                            {"pose", record.pose},       {"tran", record.tran},
                                            {"joints", record.joints},   {"contact", record.contact},
                                            {"present", record.present}};
  std::map<std::string, at::Tensor> ready;
  for (const auto& spec : field_specs()) ready[spec.name] = prepare(data[spec.name], spec.name, spec, n, record.name);
  at::Tensor shape = record.shape.defined() ? record.shape : at::zeros({10});
  shape = shape.reshape({-1}).to(at::kFloat).contiguous();
  MP_CHECK_INPUT(shape.numel() == 10, record.name + ": shape: expected 10 values, found " +
                                          std::to_string(shape.numel()));
  io::SequenceRecord ready_record;
  ready_record.name = record.name;
  ready_record.acc = ready["acc"];
  ready_record.ori = ready["ori"];
  ready_record.pose = ready["pose"];
  ready_record.tran = ready["tran"];
  ready_record.joints = ready["joints"];
  ready_record.contact = ready["contact"];
  ready_record.present = ready["present"];
  ready_record.shape = shape;
  m.pending.push_back(std::move(ready_record));
  m.pending_frames += n;
  m.offset_values.push_back(m.offset_values.back() + n);
  m.names.push_back(record.name);
  if (m.pending_frames >= m.options.chunk_frames) m.write_pending();
}

void DatasetWriter::close() {
  auto& m = *impl_;
  if (m.closed) return;
  m.write_pending();
  m.frames.clear();
  m.offsets.reset();
  m.names_dataset.reset();
  m.shapes.reset();
  m.file.reset();
  std::error_code ec;
  fs::rename(m.temp_path, m.path, ec);
  if (ec) throw Error::bad_input(m.path + ": cannot rename from " + m.temp_path + ": " + ec.message());
  m.closed = true;
}

int64_t DatasetWriter::num_frames() const { return impl_->offset_values.back(); }
int64_t DatasetWriter::num_sequences() const { return static_cast<int64_t>(impl_->names.size()); }

struct DatasetReader::Impl {
  std::string path;
  Handle file;
  DatasetAttributes attributes;
  std::vector<int64_t> offsets;
  std::vector<std::string> names;
  at::Tensor shapes;
  std::map<std::string, Handle> frames;
};

DatasetReader::DatasetReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  silence_hdf5();
  auto& m = *impl_;
  m.path = path;
  try {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error::bad_input("no such file");
    if (H5Fis_hdf5(path.c_str()) <= 0) throw Error::bad_input("not an HDF5 file");
    m.file = Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!m.file.valid()) throw Error::bad_input("cannot open HDF5 file (truncated or corrupt?)");
    const hid_t root = m.file.get();
    if (!has_attribute(root, "format") || read_string_attribute(root, "format") != "mobileposer-dataset") {
      throw Error::bad_input("not a mobileposer dataset (attribute format = \"mobileposer-dataset\" missing)");
    }
    const auto version = static_cast<int64_t>(read_double_attribute(root, "version"));
    if (version != kDatasetVersion) {
      throw Error::bad_input("dataset version " + std::to_string(version) + " is not supported; expected " +
                             std::to_string(kDatasetVersion));
    }
    m.attributes.fps = read_double_attribute(root, "fps");
    m.attributes.source = read_string_attribute(root, "source");
    m.attributes.has_translation = read_double_attribute(root, "has_translation") != 0;
    m.attributes.sensor_set = read_string_attribute(root, "sensor_set");
    m.attributes.body_model_sha256 = read_string_attribute(root, "body_model_sha256");
    if (has_attribute(root, "body_model")) m.attributes.body_model = read_string_attribute(root, "body_model");
    for (const char* name : {"/sequences/offsets", "/sequences/names", "/sequences/shape"}) {
      if (H5Lexists(root, "/sequences", H5P_DEFAULT) <= 0 || H5Lexists(root, name, H5P_DEFAULT) <= 0) {
        throw Error::bad_input(std::string(name) + ": missing");
      }
    }
    const Handle offsets(H5Dopen2(root, "/sequences/offsets", H5P_DEFAULT), H5Dclose);
    const auto offset_dims = dataset_dims(offsets.get());
    if (offset_dims.size() != 1 || offset_dims[0] < 1) throw Error::bad_input("/sequences/offsets: expected [S+1]");
    m.offsets.assign(offset_dims[0], 0);
    read_rows(offsets.get(), H5T_NATIVE_INT64, m.offsets.data(), 0, offset_dims[0]);
    const Handle names(H5Dopen2(root, "/sequences/names", H5P_DEFAULT), H5Dclose);
    m.names = read_names(names.get());
    const int64_t sequences = static_cast<int64_t>(m.offsets.size()) - 1;
    if (static_cast<int64_t>(m.names.size()) != sequences) {
      throw Error::bad_input("/sequences/names: expected " + std::to_string(sequences) + " names, found " +
                             std::to_string(m.names.size()));
    }
    if (m.offsets[0] != 0) throw Error::bad_input("/sequences/offsets: must start at 0");
    for (size_t i = 1; i < m.offsets.size(); ++i) {
      if (m.offsets[i] < m.offsets[i - 1]) throw Error::bad_input("/sequences/offsets: not increasing");
    }
    const Handle shape(H5Dopen2(root, "/sequences/shape", H5P_DEFAULT), H5Dclose);
    const auto shape_dims = dataset_dims(shape.get());
    if (shape_dims.size() != 2 || static_cast<int64_t>(shape_dims[0]) != sequences || shape_dims[1] != 10) {
      throw Error::bad_input("/sequences/shape: expected shape [" + std::to_string(sequences) + ",10]");
    }
    m.shapes = at::zeros({sequences, 10}, at::kFloat);
    read_rows(shape.get(), H5T_NATIVE_FLOAT, m.shapes.data_ptr<float>(), 0, sequences);
    for (const auto& spec : field_specs()) {
      const std::string full = std::string("/frames/") + spec.name;
      if (H5Lexists(root, "/frames", H5P_DEFAULT) <= 0 || H5Lexists(root, full.c_str(), H5P_DEFAULT) <= 0) {
        throw Error::bad_input(full + ": missing");
      }
      Handle dataset(H5Dopen2(root, full.c_str(), H5P_DEFAULT), H5Dclose);
      const auto dims = dataset_dims(dataset.get());
      std::vector<hsize_t> expected{static_cast<hsize_t>(m.offsets.back())};
      expected.insert(expected.end(), spec.frame_dims.begin(), spec.frame_dims.end());
      if (dims != expected) {
        std::vector<int64_t> e(expected.begin(), expected.end()), f(dims.begin(), dims.end());
        throw Error::bad_input(full + ": expected shape " + core::shape_string(e) + ", found " +
                               core::shape_string(f));
      }
      m.frames[spec.name] = std::move(dataset);
    }
  } catch (const Error& e) {
    throw e.with_file(path);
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
  const auto& spec = field_spec(field);
  MP_CHECK_INPUT(begin >= 0 && begin <= end && end <= num_frames(),
                 impl_->path + ": frames [" + std::to_string(begin) + ", " + std::to_string(end) + ") out of range");
  std::vector<int64_t> sizes{end - begin};
  for (hsize_t d : spec.frame_dims) sizes.push_back(static_cast<int64_t>(d));
  auto out = at::empty(sizes, spec.is_u8 ? at::kByte : at::kFloat);
  try {
    read_rows(impl_->frames.at(field).get(), spec.is_u8 ? H5T_NATIVE_UINT8 : H5T_NATIVE_FLOAT, out.data_ptr(),
              static_cast<hsize_t>(begin), static_cast<hsize_t>(end - begin));
  } catch (const Error& e) {
    throw e.with_file(impl_->path + ": /frames/" + field);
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

}  // namespace mp::io
