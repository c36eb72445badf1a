// The dataset writer (io/dataset_file.h): frames buffered per chunk, full chunks compressed on
// any thread (shuffle + deflate, as HDF5's own filters would) and written in order with
// H5Dwrite_chunk, the sequence tables after them; resume of an interrupted file. HDF5 helpers:
// detail/hdf5.h; the reader: dataset_reader.cpp.
#include "io/dataset_file.h"

#include <ATen/ATen.h>
#include <hdf5.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <system_error>

#include "core/error.h"
#include "core/interrupt.h"
#include "io/detail/dataset_fields.h"
#include "io/detail/hdf5.h"

namespace mp::io {
namespace {
namespace fs = std::filesystem;
using detail::append_rows;
using detail::check_status;
using detail::create_extendible;
using detail::dataset_dims;
using detail::field_specs;
using detail::Handle;
using detail::open_dataset;
using detail::read_rows;
using detail::set_rows;
using detail::string_type;
using detail::with_detail;

// HDF5's shuffle filter (byte k of every element together, a tail that is not a whole element
// kept as is), then zlib's stream format, which HDF5's deflate filter inflates: the bytes
// H5Dwrite would have stored for the dataset's shuffle + deflate pipeline.
// `run_length_only` (zlib's Z_RLE strategy: matches at distance 1 only, still a standard
// deflate stream) measured 2.5x faster than level 1 on shuffled pose data for ~6 % less saving.
std::vector<uint8_t> shuffle_deflate(const std::vector<uint8_t>& raw, size_t element_size,
                                     bool shuffle, int level, bool run_length_only) {
  const std::vector<uint8_t>* input = &raw;
  std::vector<uint8_t> shuffled;
  if (shuffle && element_size > 1) {
    shuffled.resize(raw.size());
    const size_t count = raw.size() / element_size;
    for (size_t k = 0; k < element_size; ++k) {
      uint8_t* out = shuffled.data() + k * count;
      const uint8_t* in = raw.data() + k;
      for (size_t i = 0; i < count; ++i) out[i] = in[i * element_size];
    }
    std::copy(raw.begin() + static_cast<std::ptrdiff_t>(count * element_size), raw.end(),
              shuffled.begin() + static_cast<std::ptrdiff_t>(count * element_size));
    input = &shuffled;
  }
  z_stream stream{};
  if (deflateInit2(&stream, level, Z_DEFLATED, 15, 8,
                   run_length_only ? Z_RLE : Z_DEFAULT_STRATEGY) != Z_OK) {
    throw Error::internal("zlib deflateInit2 failed");
  }
  std::vector<uint8_t> out(deflateBound(&stream, static_cast<uLong>(input->size())));
  stream.next_in = const_cast<Bytef*>(input->data());
  stream.avail_in = static_cast<uInt>(input->size());
  stream.next_out = out.data();
  stream.avail_out = static_cast<uInt>(out.size());
  const int status = deflate(&stream, Z_FINISH);
  deflateEnd(&stream);
  if (status != Z_STREAM_END)
    throw Error::internal("zlib deflate failed with status " + std::to_string(status));
  out.resize(stream.total_out);
  return out;
}

// The frame datasets' filter pipeline, as created or as found in a file being resumed.
struct Pipeline {
  bool shuffle = false;
  int level = 0;                 // deflate level; 0 = no deflate
  bool run_length_only = false;  // level 1: zlib's Z_RLE strategy (see DatasetWriterOptions)
};

Pipeline read_pipeline(hid_t dataset, const std::string& name, hsize_t* chunk_rows) {
  const Handle plist(H5Dget_create_plist(dataset), H5Pclose);
  if (H5Pget_layout(plist.get()) != H5D_CHUNKED) {
    throw Error::bad_input(name + ": --resume: expected a chunked dataset, found another layout");
  }
  std::vector<hsize_t> chunk(
      static_cast<size_t>(std::max(1, H5Pget_chunk(plist.get(), 0, nullptr))));
  H5Pget_chunk(plist.get(), static_cast<int>(chunk.size()), chunk.data());
  *chunk_rows = chunk[0];
  Pipeline pipeline;
  for (int i = 0, n = H5Pget_nfilters(plist.get()); i < n; ++i) {
    unsigned flags = 0, values[8] = {};
    size_t count = 8;
    const H5Z_filter_t filter = H5Pget_filter2(plist.get(), static_cast<unsigned>(i), &flags,
                                               &count, values, 0, nullptr, nullptr);
    if (filter == H5Z_FILTER_SHUFFLE && i == 0) {
      pipeline.shuffle = true;
    } else if (filter == H5Z_FILTER_DEFLATE && i == n - 1) {
      pipeline.level = count > 0 ? static_cast<int>(values[0]) : 6;
    } else {
      throw Error::bad_input(name +
                             ": --resume: expected the filters shuffle and deflate, found filter " +
                             std::to_string(filter));
    }
  }
  return pipeline;
}

// One field's part of a complete chunk, queued for compression.
struct ChunkPart {
  std::vector<uint8_t> raw, compressed;
};

// The seven field parts of chunk `index` (frames [index·chunk, (index+1)·chunk)).
struct ChunkGroup {
  hsize_t index = 0;
  std::vector<ChunkPart> parts;
  size_t remaining = 0;  // parts not yet compressed
};

struct FieldBuffer {
  Handle dataset;
  size_t element_size = 4;  // bytes: float32 or uint8
  size_t frame_bytes = 0;
  std::vector<uint8_t> data;  // chunk_rows frames
};

}  // namespace

struct DatasetWriter::Impl {
  std::string path, temp_path;
  DatasetWriterOptions options;
  Handle file;
  std::vector<FieldBuffer> fields;  // field_specs() order
  Handle offsets, names_dataset, shapes;
  std::vector<std::string> names;
  std::vector<int64_t> offset_values{0};
  std::vector<std::array<float, 10>> shape_values;  // of sequences not yet in /sequences/shape
  bool closed = false, keep_temp = false;
  size_t written_sequences = 0;  // sequences listed in the sequence tables on disk

  hsize_t chunk_rows = 2048;
  Pipeline pipeline;
  hsize_t buffer_start = 0;    // first frame in the field buffers (a multiple of chunk_rows)
  hsize_t buffered = 0;        // frames in the field buffers
  hsize_t frames_on_disk = 0;  // frames [0, frames_on_disk) are written

  // Chunks waiting for compression or for their turn to be written, in frame order. The queue
  // holds parts nobody compresses yet; parts point into `groups`, whose elements never move.
  std::mutex mutex;
  std::condition_variable compressed_cv;
  std::deque<std::unique_ptr<ChunkGroup>> groups;
  std::deque<std::pair<ChunkGroup*, size_t>> queue;

  void emit_chunk();
  void write_chunk_group(hsize_t index, std::vector<ChunkPart>& parts, bool compressed);
  void write_ready(size_t keep_at_most);
  bool compress_one();
  void write_tables();
  void finish();
};

bool DatasetWriter::Impl::compress_one() {
  std::pair<ChunkGroup*, size_t> job;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (queue.empty()) return false;
    job = queue.front();
    queue.pop_front();
  }
  ChunkPart& part = job.first->parts[job.second];
  part.compressed = shuffle_deflate(part.raw, fields[job.second].element_size, pipeline.shuffle,
                                    pipeline.level, pipeline.run_length_only);
  part.raw = std::vector<uint8_t>();
  {
    std::lock_guard<std::mutex> lock(mutex);
    --job.first->remaining;
  }
  compressed_cv.notify_all();
  return true;
}

void DatasetWriter::Impl::write_chunk_group(hsize_t index, std::vector<ChunkPart>& parts,
                                            bool compressed) {
  const hsize_t end = (index + 1) * chunk_rows;
  for (size_t f = 0; f < fields.size(); ++f) {
    auto dims = dataset_dims(fields[f].dataset.get());
    if (dims[0] < end) {
      dims[0] = end;
      check_status(H5Dset_extent(fields[f].dataset.get(), dims.data()), "cannot extend dataset");
    }
    std::vector<hsize_t> offset(dims.size(), 0);
    offset[0] = index * chunk_rows;
    const std::vector<uint8_t>& bytes = compressed ? parts[f].compressed : parts[f].raw;
    check_status(H5Dwrite_chunk(fields[f].dataset.get(), H5P_DEFAULT, 0, offset.data(),
                                bytes.size(), bytes.data()),
                 std::string("cannot write chunk of /frames/") + field_specs()[f].name);
  }
  frames_on_disk = end;
  write_tables();
}

void DatasetWriter::Impl::emit_chunk() {
  const hsize_t index = buffer_start / chunk_rows;
  std::vector<ChunkPart> parts(fields.size());
  for (size_t f = 0; f < fields.size(); ++f) parts[f].raw.swap(fields[f].data);
  buffer_start += chunk_rows;
  buffered = 0;
  if (pipeline.level == 0) {
    write_chunk_group(index, parts, false);
    // Written as they are: the same buffers take the next chunk. A fresh zero-filled 3 MB per
    // chunk was a third of the writing thread's time in `synth --jobs 2` (perf: memset, page
    // faults, free).
    for (size_t f = 0; f < fields.size(); ++f) fields[f].data.swap(parts[f].raw);
    return;
  }
  for (size_t f = 0; f < fields.size(); ++f) {
    fields[f].data.resize(chunk_rows * fields[f].frame_bytes);
  }
  auto group = std::make_unique<ChunkGroup>();
  group->index = index;
  group->parts = std::move(parts);
  group->remaining = fields.size();
  std::lock_guard<std::mutex> lock(mutex);
  for (size_t f = 0; f < fields.size(); ++f) queue.emplace_back(group.get(), f);
  groups.push_back(std::move(group));
}

// Writes compressed chunk groups in order until at most `keep_at_most` remain, compressing on
// this thread whatever nobody else has taken.
void DatasetWriter::Impl::write_ready(size_t keep_at_most) {
  for (;;) {
    ChunkGroup* front = nullptr;
    {
      std::unique_lock<std::mutex> lock(mutex);
      if (groups.empty()) return;
      front = groups.front().get();
      if (front->remaining > 0) {
        if (groups.size() <= keep_at_most) return;
        if (!queue.empty()) front = nullptr;  // help: compress one below, then look again
        if (front) compressed_cv.wait(lock, [&] { return front->remaining == 0; });
      }
    }
    if (!front) {
      compress_one();
      continue;
    }
    write_chunk_group(front->index, front->parts, true);
    std::lock_guard<std::mutex> lock(mutex);
    groups.pop_front();
  }
}

// Frames first, then the sequence tables, each followed by a flush: a file cut off in between
// still lists only sequences whose frames are all on disk, which is what --resume relies on.
void DatasetWriter::Impl::write_tables() {
  size_t complete = written_sequences;
  while (complete < names.size() &&
         static_cast<hsize_t>(offset_values[complete + 1]) <= frames_on_disk)
    ++complete;
  if (complete > written_sequences) {
    const size_t count = complete - written_sequences;
    const Handle type = string_type();
    std::vector<const char*> new_names;
    for (size_t i = written_sequences; i < complete; ++i) new_names.push_back(names[i].c_str());
    append_rows(names_dataset.get(), type.get(), new_names.data(), count);
    append_rows(shapes.get(), H5T_NATIVE_FLOAT, shape_values.data(), count);
    shape_values.erase(shape_values.begin(),
                       shape_values.begin() + static_cast<std::ptrdiff_t>(count));
    append_rows(offsets.get(), H5T_NATIVE_INT64, offset_values.data() + written_sequences + 1,
                count);
    written_sequences = complete;
  }
  H5Fflush(file.get(), H5F_SCOPE_GLOBAL);
}

// Everything buffered to disk: queued chunks, then the last partial chunk through HDF5's own
// filter pipeline (a partial edge chunk cannot be written directly).
void DatasetWriter::Impl::finish() {
  write_ready(0);
  if (buffered > 0) {
    for (size_t f = 0; f < fields.size(); ++f) {
      set_rows(fields[f].dataset.get(), buffer_start);
      append_rows(fields[f].dataset.get(),
                  field_specs()[f].is_u8 ? H5T_NATIVE_UINT8 : H5T_NATIVE_FLOAT,
                  fields[f].data.data(), buffered);
    }
    frames_on_disk = buffer_start + buffered;
  }
  write_tables();
}

DatasetWriter::DatasetWriter(const std::string& path, const DatasetAttributes& attributes,
                             const DatasetWriterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  detail::silence_hdf5();
  auto& m = *impl_;
  MP_CHECK_INPUT(options.compression_level >= 0 && options.compression_level <= 9,
                 path + ": compression level " + std::to_string(options.compression_level) +
                     ": must be in 0..9");
  MP_CHECK_INPUT(options.chunk_frames >= 1, path + ": chunk_frames must be >= 1");
  m.path = path;
  m.temp_path = path + ".tmp";
  m.options = options;
  m.keep_temp = options.resume;
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) {
    throw Error::bad_input(path + ": cannot write: folder '" + parent.string() +
                           "' does not exist");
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
      if (!m.file.valid())
        throw Error::bad_input(with_detail("cannot reopen for --resume (not an HDF5 file)"));
    } else {
      m.file =
          Handle(H5Fcreate(m.temp_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
      if (!m.file.valid())
        throw Error::bad_input(with_detail("cannot create file (is the folder writable?)"));
    }
  } catch (const Error& e) {
    throw e.with_file(reopen ? m.temp_path : path);
  }
  const hid_t root = m.file.get();
  m.fields.resize(field_specs().size());
  for (size_t f = 0; f < m.fields.size(); ++f) {
    const auto& spec = field_specs()[f];
    m.fields[f].element_size = spec.is_u8 ? 1 : 4;
    size_t values = 1;
    for (hsize_t d : spec.frame_dims) values *= d;
    m.fields[f].frame_bytes = values * m.fields[f].element_size;
  }
  if (reopen) {
    try {
      const std::string source = detail::read_string_attribute(root, "source");
      const double fps = detail::read_double_attribute(root, "fps");
      const std::string sensor_set = detail::read_string_attribute(root, "sensor_set");
      const std::string sha = detail::read_string_attribute(root, "body_model_sha256");
      if (source != attributes.source || fps != attributes.fps ||
          sensor_set != attributes.sensor_set || sha != attributes.body_model_sha256) {
        throw Error::bad_input("--resume: existing file was written with other settings (source " +
                               source + ", fps " + std::to_string(fps) + ", sensors " + sensor_set +
                               ", body model " + sha.substr(0, 12) +
                               "); remove it or drop --resume");
      }
      for (size_t f = 0; f < m.fields.size(); ++f) {
        const std::string name = std::string("/frames/") + field_specs()[f].name;
        m.fields[f].dataset = open_dataset(root, name);
        hsize_t rows = 0;
        const Pipeline pipeline = read_pipeline(m.fields[f].dataset.get(), name, &rows);
        if (f == 0) {
          m.pipeline = pipeline;
          m.pipeline.run_length_only = pipeline.level == 1;
          m.chunk_rows = rows;
        } else if (rows != m.chunk_rows || pipeline.level != m.pipeline.level ||
                   pipeline.shuffle != m.pipeline.shuffle) {
          throw Error::bad_input(
              name + ": --resume: expected the chunking and filters of /frames/acc, found others");
        }
      }
      m.offsets = open_dataset(root, "/sequences/offsets");
      m.names_dataset = open_dataset(root, "/sequences/names");
      m.shapes = open_dataset(root, "/sequences/shape");
      m.names = detail::read_names(m.names_dataset.get());
      const hsize_t count = dataset_dims(m.offsets.get())[0];
      m.offset_values.assign(count, 0);
      read_rows(m.offsets.get(), H5T_NATIVE_INT64, m.offset_values.data(), 0, count);
    } catch (const Error& e) {
      throw e.with_file(m.temp_path);
    }
    // An interruption may have left frames beyond the last complete sequence: drop them.
    const hsize_t count = m.offset_values.size();
    const hsize_t sequences = std::min<hsize_t>(m.names.size(), count - 1);
    m.names.resize(sequences);
    m.offset_values.resize(sequences + 1);
    const auto rows = static_cast<hsize_t>(m.offset_values.back());
    set_rows(m.offsets.get(), sequences + 1);
    set_rows(m.names_dataset.get(), sequences);
    set_rows(m.shapes.get(), sequences);
    m.written_sequences = sequences;
    // The last partial chunk goes back into the buffers, to be rewritten whole.
    m.buffer_start = rows / m.chunk_rows * m.chunk_rows;
    m.buffered = rows - m.buffer_start;
    m.frames_on_disk = rows;
    for (size_t f = 0; f < m.fields.size(); ++f) {
      auto& field = m.fields[f];
      set_rows(field.dataset.get(), rows);
      field.data.resize(m.chunk_rows * field.frame_bytes);
      read_rows(field.dataset.get(), field_specs()[f].is_u8 ? H5T_NATIVE_UINT8 : H5T_NATIVE_FLOAT,
                field.data.data(), m.buffer_start, m.buffered);
    }
    return;
  }
  m.chunk_rows = static_cast<hsize_t>(options.chunk_frames);
  m.pipeline.level = options.compression_level;
  m.pipeline.shuffle = options.compression_level > 0;
  m.pipeline.run_length_only = options.compression_level == 1;
  using detail::write_scalar_attribute;
  using detail::write_string_attribute;
  write_string_attribute(root, "format", "mobileposer-dataset");
  write_scalar_attribute<int64_t>(root, "version", H5T_NATIVE_INT64, kDatasetVersion);
  write_scalar_attribute<double>(root, "fps", H5T_NATIVE_DOUBLE, attributes.fps);
  write_string_attribute(root, "source", attributes.source);
  write_scalar_attribute<uint8_t>(root, "has_translation", H5T_NATIVE_UINT8,
                                  attributes.has_translation ? 1 : 0);
  write_string_attribute(root, "sensor_set", attributes.sensor_set);
  write_string_attribute(root, "body_model_sha256", attributes.body_model_sha256);
  write_string_attribute(root, "body_model", attributes.body_model);
  const Handle frames_group(H5Gcreate2(root, "frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                            H5Gclose);
  const Handle sequences_group(H5Gcreate2(root, "sequences", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                               H5Gclose);
  for (size_t f = 0; f < m.fields.size(); ++f) {
    const auto& spec = field_specs()[f];
    m.fields[f].dataset =
        create_extendible(frames_group.get(), spec.name, spec.is_u8 ? H5T_STD_U8LE : H5T_IEEE_F32LE,
                          spec.frame_dims, m.chunk_rows, options.compression_level);
    m.fields[f].data.resize(m.chunk_rows * m.fields[f].frame_bytes);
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
      m.finish();  // keep finished sequences for --resume
    } catch (const std::exception&) {
    }
  }
  m.groups.clear();
  m.fields.clear();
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
  const auto data = detail::record_fields(record);
  std::array<at::Tensor, detail::kNumFields> ready;
  for (size_t f = 0; f < ready.size(); ++f) {
    ready[f] = detail::prepare(*data[f], field_specs()[f], n, record.name);
  }
  at::Tensor shape = record.shape.defined() ? record.shape : at::zeros({10});
  shape = shape.reshape({-1}).to(at::kFloat).contiguous();
  MP_CHECK_INPUT(shape.numel() == 10, record.name + ": shape: expected 10 values, found " +
                                          std::to_string(shape.numel()));
  std::array<float, 10> shape_row{};
  std::memcpy(shape_row.data(), shape.data_ptr<float>(), sizeof(shape_row));
  m.shape_values.push_back(shape_row);
  m.offset_values.push_back(m.offset_values.back() + n);
  m.names.push_back(record.name);
  for (int64_t done = 0; done < n;) {
    const auto take = std::min<int64_t>(n - done, static_cast<int64_t>(m.chunk_rows - m.buffered));
    for (size_t f = 0; f < m.fields.size(); ++f) {
      const size_t frame_bytes = m.fields[f].frame_bytes;
      std::memcpy(m.fields[f].data.data() + m.buffered * frame_bytes,
                  static_cast<const uint8_t*>(ready[f].data_ptr()) + done * frame_bytes,
                  take * frame_bytes);
    }
    m.buffered += static_cast<hsize_t>(take);
    done += take;
    if (m.buffered == m.chunk_rows) m.emit_chunk();
  }
  // Memory stays bounded: past a few chunks in flight, this thread compresses too.
  m.write_ready(4);
}

bool DatasetWriter::compress_pending_chunk() { return impl_->compress_one(); }

void DatasetWriter::close() {
  auto& m = *impl_;
  if (m.closed) return;
  m.finish();
  m.fields.clear();
  m.offsets.reset();
  m.names_dataset.reset();
  m.shapes.reset();
  m.file.reset();
  std::error_code ec;
  fs::rename(m.temp_path, m.path, ec);
  if (ec)
    throw Error::bad_input(m.path + ": cannot rename from " + m.temp_path + ": " + ec.message());
  m.closed = true;
}

int64_t DatasetWriter::num_frames() const { return impl_->offset_values.back(); }
int64_t DatasetWriter::num_sequences() const { return static_cast<int64_t>(impl_->names.size()); }

}  // namespace mp::io
