// State-dict files: writing through LibTorch's pickler, reading with our own unpickler
// (LibTorch 1.13's pickle_load cannot rebuild Python's OrderedDict state dicts, formats.md §6.4).
#include "io/state_dict.h"

#include <ATen/ATen.h>
#include <torch/csrc/jit/serialization/pickle.h>

#include <cstring>
#include <fstream>
#include <map>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/detail/pickle.h"
#include "io/detail/zip.h"
#include "io/npz.h"

namespace mp::io {
namespace {

using detail::PickleGraph;
using detail::PickleKind;
using detail::PickleRef;
using NamedTensors = std::vector<std::pair<std::string, at::Tensor>>;

// torch.<Type>Storage -> dtype (torch/storage.py); complex and quantized storages are not
// weights of ours and are rejected by name.
bool storage_dtype(const std::string& type, at::ScalarType* dtype) {
  static const std::map<std::string, at::ScalarType> kTypes = {
      {"FloatStorage", at::kFloat}, {"DoubleStorage", at::kDouble},
      {"HalfStorage", at::kHalf},   {"BFloat16Storage", at::kBFloat16},
      {"LongStorage", at::kLong},   {"IntStorage", at::kInt},
      {"ShortStorage", at::kShort}, {"CharStorage", at::kChar},
      {"ByteStorage", at::kByte},   {"BoolStorage", at::kBool}};
  const auto it = kTypes.find(type);
  if (it == kTypes.end()) return false;
  *dtype = it->second;
  return true;
}

// Reads the legacy-format magic so the error can say what the file is.
std::string file_head(const std::string& path, size_t n) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error::bad_input(path + ": cannot read: no such file or not readable");
  std::string head(n, '\0');
  in.read(&head[0], static_cast<std::streamsize>(n));
  head.resize(static_cast<size_t>(in.gcount()));
  return head;
}

class TensorBuilder {
 public:
  TensorBuilder(const detail::ZipReader& zip, std::string prefix, const PickleGraph& graph)
      : zip_(zip), prefix_(std::move(prefix)), graph_(graph) {}

  at::Tensor build(const std::string& key, PickleRef ref) {
    const auto& t = graph_.at(ref).tensor;
    const auto& storage = graph_.at(t.storage).storage;
    const std::string where = zip_.path() + ": " + key;
    at::ScalarType dtype;
    if (!storage_dtype(storage.type, &dtype)) {
      throw Error::bad_input(where + ": unsupported storage type torch." + storage.type);
    }
    const int64_t item_size = static_cast<int64_t>(c10::elementSize(dtype));
    const std::vector<uint8_t>& bytes = record(storage.key, where);
    int64_t storage_bytes = 0;
    if (__builtin_mul_overflow(storage.numel, item_size, &storage_bytes) ||
        storage_bytes > static_cast<int64_t>(bytes.size())) {
      throw Error::bad_input(where + ": storage record data/" + storage.key + " has " +
                             std::to_string(bytes.size()) + " bytes; expected " +
                             std::to_string(storage.numel) + " elements of torch." + storage.type);
    }
    // The view must lie inside the storage: offset + Σ (size_i - 1)·stride_i < numel.
    int64_t last = t.offset, count = 1;
    bool ok = t.offset >= 0;
    for (size_t i = 0; ok && i < t.sizes.size(); ++i) {
      const int64_t size = t.sizes[i], stride = t.strides[i];
      if (size < 0 || stride < 0) {
        ok = false;
      } else if (size == 0) {
        count = 0;
      } else {
        int64_t step = 0;
        ok = !__builtin_mul_overflow(size - 1, stride, &step) &&
             !__builtin_add_overflow(last, step, &last) &&
             !__builtin_mul_overflow(count, size, &count);
      }
    }
    if (!ok || (count > 0 && last >= storage.numel)) {
      throw Error::bad_input(where + ": tensor view (offset " + std::to_string(t.offset) +
                             ") does not fit its storage of " + std::to_string(storage.numel) +
                             " elements");
    }
    // Bool storages are read as bytes so that values other than 0/1 cannot reach at::kBool.
    const at::ScalarType raw_type = dtype == at::kBool ? at::kByte : dtype;
    const auto flat = at::from_blob(const_cast<uint8_t*>(bytes.data()), {storage.numel},
                                    at::TensorOptions().dtype(raw_type));
    at::Tensor out =
        flat.as_strided(t.sizes, t.strides, t.offset).clone(at::MemoryFormat::Contiguous);
    if (dtype == at::kBool) out = out.ne(0);
    return out;
  }

 private:
  const std::vector<uint8_t>& record(const std::string& key, const std::string& where) {
    auto it = records_.find(key);
    if (it != records_.end()) return it->second;
    const std::string name = prefix_ + "/data/" + key;
    if (!zip_.contains(name)) {
      throw Error::bad_input(where + ": storage record " + name + " is missing");
    }
    return records_.emplace(key, zip_.read(name)).first->second;
  }

  const detail::ZipReader& zip_;
  std::string prefix_;
  const PickleGraph& graph_;
  std::map<std::string, std::vector<uint8_t>> records_;
};

NamedTensors read_torch_zip(const detail::ZipReader& zip, const std::string& prefix) {
  const std::string& path = zip.path();
  if (zip.contains(prefix + "/byteorder")) {
    const auto order = zip.read(prefix + "/byteorder");
    const std::string text(order.begin(), order.end());
    MP_CHECK_INPUT(text.rfind("little", 0) == 0,
                   path + ": " + prefix + "/byteorder: expected little, found " + text);
  }
  const auto pickle = zip.read(prefix + "/data.pkl");
  PickleGraph graph;
  try {
    graph = detail::unpickle(pickle.data(), pickle.size());
  } catch (const Error& e) {
    throw e.with_file(path + ": " + prefix + "/data.pkl");
  }

  PickleRef dict = graph.root;
  if (graph.at(dict).kind != PickleKind::kDict) {
    throw Error::bad_input(path + ": expected a dict of tensors, found " +
                           detail::describe(graph, dict));
  }
  // A checkpoint (Lightning: epoch, optimizer_states, ...) keeps the weights under "state_dict".
  const auto& top = graph.at(dict).items;
  for (size_t i = 0; i + 1 < top.size(); i += 2) {
    const auto& key = graph.at(top[i]);
    if (key.kind == PickleKind::kString && key.text == "state_dict") {
      if (graph.at(top[i + 1]).kind != PickleKind::kDict) {
        throw Error::bad_input(path + ": state_dict: expected a dict of tensors, found " +
                               detail::describe(graph, top[i + 1]));
      }
      dict = top[i + 1];
      break;
    }
  }

  TensorBuilder builder(zip, prefix, graph);
  NamedTensors out;
  std::set<std::string> seen;
  const auto& items = graph.at(dict).items;
  for (size_t i = 0; i + 1 < items.size(); i += 2) {
    const auto& key = graph.at(items[i]);
    if (key.kind != PickleKind::kString) {
      throw Error::bad_input(path + ": expected string keys, found " +
                             detail::describe(graph, items[i]));
    }
    const auto& value = graph.at(items[i + 1]);
    if (value.kind != PickleKind::kTensor) {
      throw Error::bad_input(path + ": " + key.text + ": expected a tensor, found " +
                             detail::describe(graph, items[i + 1]));
    }
    MP_CHECK_INPUT(seen.insert(key.text).second, path + ": " + key.text + ": duplicate key");
    out.emplace_back(key.text, builder.build(key.text, items[i + 1]));
  }
  return out;
}

NamedTensors read_npz(const std::string& path) {
  const NpzReader npz(path);
  NamedTensors out;
  for (const auto& key : npz.keys()) out.emplace_back(key, npz.tensor(key));
  return out;
}

}  // namespace

void save_state_dict(const std::string& path, const NamedTensors& tensors) {
  c10::Dict<std::string, at::Tensor> dict;
  for (const auto& [key, tensor] : tensors) {
    MP_CHECK_INPUT(!key.empty(), path + ": state dict: empty key");
    MP_CHECK_INPUT(tensor.defined(), path + ": " + key + ": undefined tensor");
    MP_CHECK_INPUT(!dict.contains(key), path + ": " + key + ": duplicate key");
    // A fresh contiguous copy, so a view never drags its whole base storage into the file.
    dict.insert(key, tensor.detach().to(at::kCPU).clone(at::MemoryFormat::Contiguous));
  }
  const std::vector<char> bytes = torch::jit::pickle_save(c10::IValue(dict));
  core::write_file_atomically(path, bytes.data(), bytes.size());
}

NamedTensors load_state_dict(const std::string& path) {
  const std::string head = file_head(path, 4);
  const auto byte = [&](size_t i) { return static_cast<uint8_t>(head[i]); };
  if (head.size() >= 4 && byte(0) == 0x80 && byte(2) == 0x8a && byte(3) == 0x0a) {
    // PROTO, then LONG1 of 10 bytes: the magic number that opens legacy torch.save streams.
    throw Error::bad_input(path +
                           ": legacy (non-zip) torch.save file; expected the zip format "
                           "(re-save it with torch.save(obj, path) from PyTorch >= 1.6)");
  }
  if (head.size() >= 1 && byte(0) == 0x80) {
    throw Error::bad_input(path +
                           ": a bare pickle, not a torch.save zip; expected a state dict "
                           "saved with torch.save or an .npz");
  }
  if (head.size() < 4 || std::memcmp(head.data(), "PK\x03\x04", 4) != 0) {
    throw Error::bad_input(path +
                           ": not a PyTorch state-dict file; expected a torch.save zip "
                           "or an .npz");
  }
  try {
    const detail::ZipReader zip(path);
    const auto names = zip.names();
    for (const auto& name : names) {
      const auto slash = name.find('/');
      if (slash != std::string::npos && slash > 0 && name.substr(slash) == "/data.pkl") {
        return read_torch_zip(zip, name.substr(0, slash));
      }
    }
    for (const auto& name : names) {
      if (name.size() > 4 && name.compare(name.size() - 4, 4, ".npy") == 0) return read_npz(path);
    }
    throw Error::bad_input(path +
                           ": zip without <prefix>/data.pkl or .npy members; expected a "
                           "torch.save file or an .npz");
  } catch (const c10::Error& e) {
    // Our checks run first; this only turns a LibTorch refusal into the project's error.
    throw Error::bad_input(path + ": cannot rebuild tensors: " + e.what_without_backtrace());
  }
}

}  // namespace mp::io
