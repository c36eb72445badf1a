// State-dict files: round trip, hand-built Python-style pickles (protocols 2 and 4, OrderedDict
// with _metadata, views, Lightning wrapping), errors, corrupt bytes, and interoperability with
// Python's torch when python3-torch is installed.
#include "io/state_dict.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "core/error.h"
#include "io/detail/pickle.h"
#include "io/detail/zip.h"
#include "io/npz.h"
#include "support/errors.h"
#include "support/python.h"

namespace mp::io {
namespace {

using NamedTensors = std::vector<std::pair<std::string, at::Tensor>>;

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "/state_dict_" + name;
}

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

std::string error_of(const std::string& path) {
  return mp::testing::bad_input_message([&] { load_state_dict(path); });
}

TEST(StateDict, RoundTripsKeysOrderDtypesAndValues) {
  const auto base = at::arange(12, at::kDouble).reshape({3, 4});
  const NamedTensors saved = {{"z.weight", at::arange(6, at::kFloat).reshape({2, 3})},
                              {"a.index", at::arange(4, at::kLong)},
                              {"m.view", base.t()},  // non-contiguous view of a larger storage
                              {"h.half", at::ones({2}, at::kHalf)},
                              {"s.scalar", at::full({}, 2.5)}};
  const auto path = temp_path("round_trip.pth");
  save_state_dict(path, saved);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const auto loaded = load_state_dict(path);
  ASSERT_EQ(loaded.size(), saved.size());
  for (size_t i = 0; i < saved.size(); ++i) {
    EXPECT_EQ(loaded[i].first, saved[i].first);
    EXPECT_EQ(loaded[i].second.scalar_type(), saved[i].second.scalar_type()) << saved[i].first;
    EXPECT_TRUE(at::equal(loaded[i].second, saved[i].second)) << saved[i].first;
    EXPECT_TRUE(loaded[i].second.is_contiguous());
  }
}

TEST(StateDict, SaveRejectsDuplicateEmptyOrUndefinedEntriesWithoutWriting) {
  const auto path = temp_path("bad_save.pth");
  EXPECT_THROW(save_state_dict(path, {{"a", at::ones({1})}, {"a", at::ones({1})}}), Error);
  EXPECT_THROW(save_state_dict(path, {{"", at::ones({1})}}), Error);
  EXPECT_THROW(save_state_dict(path, {{"a", at::Tensor()}}), Error);
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_THROW(save_state_dict(temp_path("no_such_dir/x.pth"), {{"a", at::ones({1})}}), Error);
}

// Writes pickle opcodes the way Python's pickler does (Lib/pickletools.py).
class PickleBytes {
 public:
  explicit PickleBytes(int protocol) : protocol_(protocol) {
    op(0x80).raw(static_cast<uint8_t>(protocol));
  }
  PickleBytes& op(uint8_t code) { return raw(code); }
  PickleBytes& raw(uint8_t byte) {
    bytes_.push_back(byte);
    return *this;
  }
  PickleBytes& text(const std::string& s) {
    bytes_.insert(bytes_.end(), s.begin(), s.end());
    return *this;
  }
  PickleBytes& u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) raw(static_cast<uint8_t>(v >> (8 * i)));
    return *this;
  }
  PickleBytes& str(const std::string& s) {
    if (protocol_ >= 4 && s.size() < 256)
      return op(0x8c).raw(static_cast<uint8_t>(s.size())).text(s).memo();
    return op('X').u32(static_cast<uint32_t>(s.size())).text(s).memo();
  }
  PickleBytes& memo() {
    if (protocol_ >= 4) return op(0x94);                     // MEMOIZE
    return op('q').raw(static_cast<uint8_t>(next_memo_++));  // BINPUT
  }
  PickleBytes& global(const std::string& module, const std::string& name) {
    if (protocol_ >= 4) return str(module).str(name).op(0x93).memo();  // STACK_GLOBAL
    return op('c').text(module + "\n" + name + "\n").memo();
  }
  PickleBytes& integer(int64_t v) {
    if (v >= 0 && v < 256) return op('K').raw(static_cast<uint8_t>(v));
    return op('J').u32(static_cast<uint32_t>(v));
  }
  PickleBytes& int_tuple(const std::vector<int64_t>& values) {
    op('(');
    for (int64_t v : values) integer(v);
    return op('t');
  }
  PickleBytes& ordered_dict() {
    return global("collections", "OrderedDict").op(')').op('R').memo();
  }
  // _rebuild_tensor_v2(('storage', torch.FloatStorage, key, 'cpu', numel), offset, size, stride,
  // False, OrderedDict()).
  PickleBytes& tensor(const std::string& key, int64_t numel, int64_t offset,
                      const std::vector<int64_t>& size, const std::vector<int64_t>& stride) {
    global("torch._utils", "_rebuild_tensor_v2").op('(');
    op('(').str("storage").global("torch", "FloatStorage").str(key).str("cpu").integer(numel);
    op('t').op('Q');
    integer(offset).int_tuple(size).int_tuple(stride).op(0x89).ordered_dict();
    return op('t').op('R').memo();
  }
  std::vector<uint8_t> finish() {
    op('.');
    if (protocol_ >= 4) {
      // One FRAME after PROTO covering the rest, as Python's framer writes it.
      std::vector<uint8_t> framed(bytes_.begin(), bytes_.begin() + 2);
      const uint64_t n = bytes_.size() - 2;
      framed.push_back(0x95);
      for (int i = 0; i < 8; ++i) framed.push_back(static_cast<uint8_t>(n >> (8 * i)));
      framed.insert(framed.end(), bytes_.begin() + 2, bytes_.end());
      return framed;
    }
    return bytes_;
  }

 private:
  int protocol_;
  int next_memo_ = 0;
  std::vector<uint8_t> bytes_;
};

// A Python-style state dict: OrderedDict {"w": [[0,1,2],[3,4,5]], "b": [1,3,5]} on one storage of
// six floats, with the _metadata attribute set by BUILD.
void python_style_state_dict(PickleBytes& p) {
  p.ordered_dict().op('(');
  p.str("w").tensor("0", 6, 0, {2, 3}, {3, 1});
  p.str("b").tensor("0", 6, 1, {3}, {2});
  p.op('u');
  p.op('}').memo().str("_metadata").ordered_dict();
  p.str("").op('}').memo().str("version").integer(1).op('s').op('s');
  p.op('s').op('b');
}

std::string write_torch_zip(const std::string& name, const std::vector<uint8_t>& pickle,
                            const std::string& prefix = "my_model") {
  const auto path = temp_path(name);
  detail::ZipWriter zip(path, false);
  zip.add(prefix + "/data.pkl", pickle);
  std::vector<uint8_t> storage(6 * sizeof(float));
  for (int i = 0; i < 6; ++i) {
    const float v = static_cast<float>(i);
    std::memcpy(storage.data() + i * sizeof(float), &v, sizeof(float));
  }
  zip.add(prefix + "/data/0", storage);
  zip.add(prefix + "/version", {'3', '\n'});
  zip.add(prefix + "/.data/serialization_id", {'1', '2'});
  zip.close();
  return path;
}

void expect_w_and_b(const NamedTensors& tensors) {
  ASSERT_EQ(tensors.size(), 2u);
  EXPECT_EQ(tensors[0].first, "w");
  EXPECT_TRUE(at::equal(tensors[0].second, at::arange(6, at::kFloat).reshape({2, 3})));
  EXPECT_EQ(tensors[1].first, "b");
  EXPECT_TRUE(at::equal(tensors[1].second, at::tensor({1.0f, 3.0f, 5.0f})));
}

TEST(StateDict, ReadsPythonStyleOrderedDictWithMetadataProtocol2) {
  PickleBytes p(2);
  python_style_state_dict(p);
  expect_w_and_b(load_state_dict(write_torch_zip("protocol2.pth", p.finish())));
}

TEST(StateDict, ReadsProtocol4FramesShortUnicodeStackGlobalAndMemoize) {
  PickleBytes p(4);
  python_style_state_dict(p);
  expect_w_and_b(load_state_dict(write_torch_zip("protocol4.pth", p.finish(), "archive")));
}

TEST(StateDict, ReadsWeightsUnderStateDictOfACheckpoint) {
  PickleBytes p(2);
  p.op('}').memo().op('(');
  p.str("epoch").integer(59);
  p.str("hyper_parameters").global("argparse", "Namespace").op(')').op(0x81).memo();  // NEWOBJ
  p.op('}').str("lr").op('G');
  for (int i = 0; i < 8; ++i) p.raw(0);  // BINFLOAT 0.0
  p.op('s').op('b');                     // BUILD: opaque object state
  p.str("state_dict");
  python_style_state_dict(p);
  p.op('u');
  expect_w_and_b(load_state_dict(write_torch_zip("checkpoint.ckpt", p.finish())));
}

TEST(StateDict, ReadsNpzOfNamedArrays) {
  const auto path = temp_path("weights.npz");
  NpzWriter npz(path);
  npz.add("rnn.weight_ih_l0", at::arange(8, at::kFloat).reshape({4, 2}));
  npz.add("linear1.bias", at::ones({3}, at::kFloat));
  npz.close();
  std::map<std::string, at::Tensor> loaded;
  for (auto& [key, tensor] : load_state_dict(path)) loaded[key] = tensor;
  ASSERT_EQ(loaded.size(), 2u);
  EXPECT_TRUE(at::equal(loaded.at("rnn.weight_ih_l0"), at::arange(8, at::kFloat).reshape({4, 2})));
  EXPECT_TRUE(at::equal(loaded.at("linear1.bias"), at::ones({3})));
}

TEST(StateDict, NamesWhatIsWrongWithOtherFiles) {
  EXPECT_NE(error_of(temp_path("missing.pth")).find("cannot read"), std::string::npos);
  // Legacy torch.save: PROTO 2, then LONG1 of the 10-byte magic number.
  const auto legacy = temp_path("legacy.pth");
  write_bytes(legacy, {0x80, 0x02, 0x8a, 0x0a, 0x6c, 0xfc, 0x9c, 0x46, 0xf9, 0x20});
  EXPECT_NE(error_of(legacy).find("legacy (non-zip) torch.save"), std::string::npos);
  const auto text = temp_path("text.pth");
  write_bytes(text, {'h', 'e', 'l', 'l', 'o'});
  EXPECT_NE(error_of(text).find("not a PyTorch state-dict file"), std::string::npos);

  PickleBytes list(2);
  list.op(']').op('.');
  const auto top_list = write_torch_zip("list.pth", list.finish());
  EXPECT_NE(error_of(top_list).find("expected a dict of tensors, found list"), std::string::npos);

  PickleBytes unknown(2);
  unknown.op('}').str("x").global("numpy.core.multiarray", "_reconstruct").op(')').op('R').op('s');
  const auto numpy_value = write_torch_zip("numpy.pth", unknown.finish());
  EXPECT_NE(error_of(numpy_value)
                .find("x: expected a tensor, found object "
                      "numpy.core.multiarray._reconstruct"),
            std::string::npos)
      << error_of(numpy_value);

  PickleBytes text_opcode(2);
  text_opcode.op('}').op('I');  // protocol-0 INT
  const auto old = write_torch_zip("opcode.pth", text_opcode.finish());
  EXPECT_NE(error_of(old).find("unsupported opcode 0x49 ('I') at byte 3"), std::string::npos)
      << error_of(old);

  PickleBytes too_far(2);
  too_far.op('}').str("w").tensor("0", 6, 4, {2, 3}, {3, 1}).op('s');
  const auto outside = write_torch_zip("outside.pth", too_far.finish());
  EXPECT_NE(error_of(outside).find("w: tensor view (offset 4) does not fit"), std::string::npos)
      << error_of(outside);

  PickleBytes more(2);
  more.op('}').str("w").tensor("0", 7, 0, {7}, {1}).op('s');
  EXPECT_NE(error_of(write_torch_zip("short.pth", more.finish())).find("has 24 bytes"),
            std::string::npos);

  const auto plain_zip = temp_path("plain.zip");
  detail::ZipWriter zip(plain_zip, false);
  zip.add("readme.txt", {'x'});
  zip.close();
  EXPECT_NE(error_of(plain_zip).find("zip without <prefix>/data.pkl"), std::string::npos);
}

// Corrupt bytes (flipped, truncated) must end in mp::Error or a valid result, never a crash,
// hang or foreign exception.
TEST(StateDict, CorruptBytesOnlyEverThrowMpError) {
  const auto path = temp_path("fuzz_source.pth");
  save_state_dict(
      path, {{"a", at::arange(6, at::kFloat).reshape({2, 3})}, {"b", at::arange(3, at::kLong)}});
  const auto file = read_bytes(path);
  const auto pickle = detail::ZipReader(path).read("archive/data.pkl");

  int errors = 0;
  const auto run_pickle = [&](const std::vector<uint8_t>& bytes) {
    try {
      detail::unpickle(bytes.data(), bytes.size());
    } catch (const Error&) {
      ++errors;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "foreign exception: " << e.what();
    }
  };
  for (size_t n = 0; n < pickle.size(); ++n) {
    run_pickle(
        std::vector<uint8_t>(pickle.begin(), pickle.begin() + static_cast<std::ptrdiff_t>(n)));
    for (uint8_t mask : {0x01, 0x10, 0x80, 0xff}) {
      auto flipped = pickle;
      flipped[n] ^= mask;
      run_pickle(flipped);
    }
  }
  EXPECT_GT(errors, static_cast<int>(pickle.size()));  // at least every truncation fails

  const auto corrupt = temp_path("fuzz.pth");
  const auto run_file = [&](const std::vector<uint8_t>& bytes) {
    write_bytes(corrupt, bytes);
    try {
      load_state_dict(corrupt);
    } catch (const Error&) {
    } catch (const std::exception& e) {
      ADD_FAILURE() << "foreign exception: " << e.what();
    }
  };
  for (size_t n = 0; n < file.size(); n += 3) {
    auto flipped = file;
    flipped[n] ^= 0xff;
    run_file(flipped);
    if (n % 48 == 0) {
      run_file(std::vector<uint8_t>(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(n)));
    }
  }
}

// --- Interoperability with Python's torch (python3-torch), skipped when it is not installed.

std::string python_with_torch() {
  static const std::string interpreter = mp::testing::python_with("torch");
  return interpreter;
}

// Net mirrors models::Rnn's names (linear1, rnn, linear2) with a 2-layer bidirectional LSTM.
constexpr const char* kPythonScript = R"PY(
import sys, torch, argparse
import numpy as np

class Net(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.linear1 = torch.nn.Linear(3, 4)
        self.rnn = torch.nn.LSTM(4, 4, num_layers=2, bidirectional=True, batch_first=True)
        self.linear2 = torch.nn.Linear(8, 2)

mode, folder = sys.argv[1], sys.argv[2]
if mode == 'write':
    torch.manual_seed(0)
    sd = Net().state_dict()
    torch.save(sd, folder + '/py_state.pth')
    torch.save(sd, folder + '/py_state_p4.pth', pickle_protocol=4)
    torch.save(sd, folder + '/py_legacy.pth', _use_new_zipfile_serialization=False)
    np.savez(folder + '/py_state.npz', **{k: v.numpy() for k, v in sd.items()})
    p = torch.nn.Parameter(torch.ones(3))
    opt = torch.optim.Adam([p])
    p.sum().backward()
    opt.step()
    torch.save({'epoch': 59, 'global_step': 1200, 'pytorch-lightning_version': '2.1.2',
                'state_dict': sd, 'optimizer_states': [opt.state_dict()], 'lr_schedulers': [],
                'callbacks': {'ModelCheckpoint': {'best_model_score': torch.tensor(0.5)}},
                'hyper_parameters': {'config': argparse.Namespace(lr=1e-3)}},
               folder + '/py_checkpoint.ckpt')
    base = torch.arange(24, dtype=torch.float64).reshape(4, 6)
    torch.save({'x': base[:, 1:4], 'y': base.t(), 'i': torch.arange(5), 'h': torch.ones(3).half(),
                'one': torch.tensor(2.5), 'flag': torch.tensor([True, False])},
               folder + '/py_views.pth')
else:
    d = torch.load(folder + '/cpp_state.pth')
    extra = d.pop('extra_long')
    assert extra.dtype == torch.int64 and torch.equal(extra, torch.arange(4)), extra
    net = Net()
    net.load_state_dict(d)  # strict: exactly the module's keys and shapes
    for i, (k, v) in enumerate(net.state_dict().items()):
        expected = torch.arange(v.numel(), dtype=torch.float32).reshape(v.shape) * 0.5 + i
        assert torch.equal(v, expected), k
)PY";

const std::vector<std::string> kNetKeys = {"linear1.weight",           "linear1.bias",
                                           "rnn.weight_ih_l0",         "rnn.weight_hh_l0",
                                           "rnn.bias_ih_l0",           "rnn.bias_hh_l0",
                                           "rnn.weight_ih_l0_reverse", "rnn.weight_hh_l0_reverse",
                                           "rnn.bias_ih_l0_reverse",   "rnn.bias_hh_l0_reverse",
                                           "rnn.weight_ih_l1",         "rnn.weight_hh_l1",
                                           "rnn.bias_ih_l1",           "rnn.bias_hh_l1",
                                           "rnn.weight_ih_l1_reverse", "rnn.weight_hh_l1_reverse",
                                           "rnn.bias_ih_l1_reverse",   "rnn.bias_hh_l1_reverse",
                                           "linear2.weight",           "linear2.bias"};

class PythonInterop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (python_with_torch().empty()) return;
    folder_ = ::testing::TempDir() + "/state_dict_python";
    std::filesystem::create_directories(folder_);
    script_ = folder_ + "/interop.py";
    std::ofstream(script_) << kPythonScript;
    written_ = run("write") == 0;
  }
  void SetUp() override {
    if (python_with_torch().empty()) {
      GTEST_SKIP() << "python3 with torch is not installed (apt-get install python3-torch)";
    }
    ASSERT_TRUE(written_) << "the Python fixture script failed";
  }
  static int run(const std::string& mode) {
    return mp::testing::run_python(python_with_torch(), script_, {mode, folder_});
  }

  static std::string folder_, script_;
  static bool written_;
};
std::string PythonInterop::folder_, PythonInterop::script_;
bool PythonInterop::written_ = false;

void expect_same_tensors(const NamedTensors& tensors,
                         const std::map<std::string, at::Tensor>& reference) {
  ASSERT_EQ(tensors.size(), reference.size());
  for (const auto& [key, tensor] : tensors) {
    ASSERT_EQ(reference.count(key), 1u) << key;
    EXPECT_EQ(tensor.scalar_type(), at::kFloat) << key;
    EXPECT_TRUE(at::equal(tensor, reference.at(key))) << key;
  }
}

TEST_F(PythonInterop, ReadsPythonStateDictOfLinearAndLstm) {
  const auto tensors = load_state_dict(folder_ + "/py_state.pth");
  std::vector<std::string> keys;
  for (const auto& item : tensors) keys.push_back(item.first);
  EXPECT_EQ(keys, kNetKeys);
  std::map<std::string, at::Tensor> reference;  // the same tensors through numpy's npz
  for (auto& [key, tensor] : load_state_dict(folder_ + "/py_state.npz")) reference[key] = tensor;
  expect_same_tensors(tensors, reference);
  EXPECT_EQ(tensors[10].second.sizes(), (std::vector<int64_t>{16, 8}));  // weight_ih_l1 [4H, 2H]
  expect_same_tensors(load_state_dict(folder_ + "/py_state_p4.pth"), reference);
  expect_same_tensors(load_state_dict(folder_ + "/py_checkpoint.ckpt"), reference);
  EXPECT_NE(error_of(folder_ + "/py_legacy.pth").find("legacy (non-zip) torch.save"),
            std::string::npos);
}

TEST_F(PythonInterop, ReadsViewsAndDtypesAsPythonSavedThem) {
  std::map<std::string, at::Tensor> t;
  for (auto& [key, tensor] : load_state_dict(folder_ + "/py_views.pth")) t[key] = tensor;
  const auto base = at::arange(24, at::kDouble).reshape({4, 6});
  EXPECT_TRUE(at::equal(t.at("x"), base.narrow(1, 1, 3)));
  EXPECT_TRUE(at::equal(t.at("y"), base.t()));
  EXPECT_TRUE(at::equal(t.at("i"), at::arange(5, at::kLong)));
  EXPECT_EQ(t.at("h").scalar_type(), at::kHalf);
  EXPECT_TRUE(at::equal(t.at("h"), at::ones({3}, at::kHalf)));
  EXPECT_EQ(t.at("one").dim(), 0);
  EXPECT_EQ(t.at("one").item<float>(), 2.5f);
  EXPECT_TRUE(at::equal(t.at("flag"), at::tensor({1, 0}).to(at::kBool)));
}

TEST_F(PythonInterop, PythonLoadsOurFileIntoAModuleWithTheSameKeys) {
  const std::map<std::string, std::vector<int64_t>> shapes = {{"linear1.weight", {4, 3}},
                                                              {"linear1.bias", {4}},
                                                              {"linear2.weight", {2, 8}},
                                                              {"linear2.bias", {2}}};
  NamedTensors tensors;
  for (size_t i = 0; i < kNetKeys.size(); ++i) {
    const auto& key = kNetKeys[i];
    std::vector<int64_t> shape;
    if (shapes.count(key)) {
      shape = shapes.at(key);
    } else if (key.find("bias") != std::string::npos) {
      shape = {16};
    } else {
      shape = {16, key.find("weight_ih_l1") != std::string::npos ? 8 : 4};
    }
    const int64_t numel = shape.size() == 1 ? shape[0] : shape[0] * shape[1];
    tensors.emplace_back(
        key, at::arange(numel, at::kFloat).reshape(shape) * 0.5 + static_cast<double>(i));
  }
  tensors.emplace_back("extra_long", at::arange(4, at::kLong));
  save_state_dict(folder_ + "/cpp_state.pth", tensors);
  EXPECT_EQ(run("read"), 0) << "Python could not load our file (see the assertion above)";
}

}  // namespace
}  // namespace mp::io
