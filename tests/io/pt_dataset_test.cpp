// `.pt` datasets (io/pt_dataset.h): our writer round-trips dicts of lists; each layout of
// docs/pt-datasets.md is detected from keys and shapes and converted; bad files give one line
// naming file, key and sequence. Optional interoperability tests read files written by Python's
// torch.save exactly as process.py / preprocess.py write them, and checks Python loads ours.
#include "io/pt_dataset.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/rotations.h"
#include "io/npz.h"
#include "io/state_dict.h"
#include "support/errors.h"
#include "support/files.h"
#include "support/python.h"

namespace mp::io {
namespace {

using mp::testing::bad_input_message;

at::Tensor rotations(int64_t n, int64_t k, uint64_t seed) {
  at::manual_seed(seed);
  return core::axis_angle_to_matrix(at::randn({n, k, 3}) * 0.5);
}

// One sequence of the original's AMASS record (docs/method.md §2.9).
struct Sequence {
  at::Tensor joint, pose, shape, tran, acc, ori, contact;
};
Sequence amass_sequence(int64_t n, uint64_t seed, int64_t sensors = 6) {
  Sequence s;
  s.pose = rotations(n, 24, seed);
  at::manual_seed(seed + 100);
  s.joint = at::randn({n, 24, 3});
  s.shape = at::randn({10});
  s.tran = at::randn({n, 3});
  s.acc = at::randn({n, sensors, 3}) * 3;
  s.ori = rotations(n, sensors, seed + 200);
  s.contact = at::randint(0, 2, {n, 2}, at::kInt);
  return s;
}

TensorLists lists_of(const std::vector<Sequence>& seqs, const std::vector<std::string>& keys) {
  TensorLists out;
  for (const auto& key : keys) {
    std::vector<at::Tensor> list;
    for (const auto& s : seqs) {
      list.push_back(key == "joint"   ? s.joint
                     : key == "pose"  ? s.pose
                     : key == "shape" ? s.shape
                     : key == "tran"  ? s.tran
                     : key == "acc"   ? s.acc
                     : key == "ori"   ? s.ori
                                      : s.contact);
    }
    out.emplace_back(key, list);
  }
  return out;
}

const std::vector<std::string> kAmassKeys = {"joint", "pose", "shape",  "tran",
                                             "acc",   "ori",  "contact"};

class PtDataset : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = mp::testing::fresh_test_dir("pt_dataset"); }
  std::string write(const std::string& name, const TensorLists& lists) {
    const std::string path = dir_ + "/" + name;
    save_tensor_lists(path, lists);
    return path;
  }
  std::string dir_;
};

TEST_F(PtDataset, WriterRoundTripsKeysOrderDtypesAndOneElementLists) {
  const TensorLists lists = {
      {"b", {at::arange(6, at::kDouble).reshape({2, 3})}},  // one element: MARK … APPENDS
      {"a", {at::ones({4}, at::kInt), at::arange(3, at::kLong), at::tensor({1, 0}).to(at::kBool)}},
      {"empty", {}}};
  const auto path = write("lists.pt", lists);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  EXPECT_TRUE(looks_like_torch_file(path));
  const auto back = load_tensor_lists(path);
  ASSERT_EQ(back.size(), 3u);
  for (size_t k = 0; k < lists.size(); ++k) {
    EXPECT_EQ(back[k].first, lists[k].first);
    ASSERT_EQ(back[k].second.size(), lists[k].second.size());
    for (size_t i = 0; i < lists[k].second.size(); ++i) {
      EXPECT_EQ(back[k].second[i].scalar_type(), lists[k].second[i].scalar_type());
      EXPECT_TRUE(at::equal(back[k].second[i], lists[k].second[i]));
    }
  }
}

TEST_F(PtDataset, ReadsTheOriginalsAmassRecord) {
  const std::vector<Sequence> seqs = {amass_sequence(12, 1), amass_sequence(7, 2)};
  const auto path = write("CMU.pt", lists_of(seqs, kAmassKeys));
  const auto d = read_pt_dataset(path);
  EXPECT_EQ(d.layout, PtLayout::kMobilePoser);
  EXPECT_EQ(d.record, "amass");
  EXPECT_EQ(d.attributes.fps, 30);
  EXPECT_EQ(d.attributes.source, "amass");
  EXPECT_TRUE(d.attributes.has_translation);
  EXPECT_EQ(d.keys, kAmassKeys);
  EXPECT_EQ(d.description(),
            "layout mobileposer (the original's AMASS record), 30 fps, 2 sequences");
  ASSERT_EQ(d.sequences.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const auto& r = d.sequences[i];
    EXPECT_EQ(r.name, "CMU.pt#" + std::to_string(i));
    EXPECT_TRUE(at::equal(r.acc, seqs[i].acc.narrow(1, 0, 5)));  // pelvis sensor left out
    EXPECT_TRUE(at::equal(r.ori, seqs[i].ori.narrow(1, 0, 5)));
    EXPECT_TRUE(at::equal(r.pose, seqs[i].pose));
    EXPECT_TRUE(at::equal(r.tran, seqs[i].tran));
    EXPECT_TRUE(at::equal(r.shape, seqs[i].shape));
    EXPECT_EQ(r.contact.scalar_type(), at::kByte);
    EXPECT_TRUE(at::equal(r.contact, seqs[i].contact.to(at::kByte)));
    EXPECT_FALSE(r.joints.defined());  // completed in src/data
  }
}

TEST_F(PtDataset, TellsTheRealDataRecordsApartAndAsksWhereItCannot) {
  const std::vector<Sequence> seqs = {amass_sequence(9, 3)};
  // totalcapture.pt: acc, ori, pose, tran; 60 fps as the original stores it.
  const auto tc =
      read_pt_dataset(write("totalcapture.pt", lists_of(seqs, {"acc", "ori", "pose", "tran"})));
  EXPECT_EQ(tc.record, "totalcapture");
  EXPECT_EQ(tc.attributes.fps, 60);
  EXPECT_TRUE(tc.attributes.has_translation);
  // imuposer_test.pt: five sensors, the files' native rate.
  const std::vector<Sequence> five = {amass_sequence(9, 4, 5)};
  const auto imu =
      read_pt_dataset(write("imuposer_test.pt", lists_of(five, {"acc", "ori", "pose", "tran"})));
  EXPECT_EQ(imu.record, "imuposer");
  EXPECT_EQ(imu.attributes.fps, 25);
  EXPECT_TRUE(at::equal(imu.sequences[0].acc, five[0].acc));
  // dip_test.pt and IMUPoser's 25 fps files share keys and shapes: --layout decides.
  Sequence dip = amass_sequence(9, 5);
  dip.tran.zero_();
  dip.shape = at::ones({10});
  const auto dip_path =
      write("dip_test.pt", lists_of({dip}, {"joint", "pose", "shape", "tran", "acc", "ori"}));
  const auto message = bad_input_message([&] { read_pt_dataset(dip_path); });
  EXPECT_NE(message.find(dip_path + ": layout cannot be told from the keys and shapes"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("give --layout mobileposer or --layout imuposer"), std::string::npos);
  const auto as_dip = read_pt_dataset(dip_path, PtLayout::kMobilePoser);
  EXPECT_EQ(as_dip.record, "dip");
  EXPECT_EQ(as_dip.attributes.fps, 30);
  EXPECT_FALSE(as_dip.attributes.has_translation);
  const auto as_imuposer = read_pt_dataset(dip_path, PtLayout::kImuPoser);
  EXPECT_EQ(as_imuposer.attributes.fps, 25);
  EXPECT_EQ(as_imuposer.record, "dip");
}

TEST_F(PtDataset, ReadsTransPoseAxisAngleAndFloat64) {
  // TransPose/PIP test.pt: DIP pose (T,72), TotalCapture (T,24,3), both 60 fps.
  at::manual_seed(7);
  const auto aa = at::randn({10, 24, 3}, at::kDouble) * 0.4;
  const auto acc = at::randn({10, 6, 3}, at::kDouble);
  const auto ori = rotations(10, 6, 8).to(at::kDouble);
  const auto dip = read_pt_dataset(write("test.pt", {{"acc", {acc}},
                                                     {"ori", {ori}},
                                                     {"pose", {aa.reshape({10, 72})}},
                                                     {"tran", {at::zeros({10, 3})}}}));
  EXPECT_EQ(dip.layout, PtLayout::kTransPose);
  EXPECT_EQ(dip.record, "dip");
  EXPECT_EQ(dip.attributes.fps, 60);
  EXPECT_EQ(dip.attributes.sensor_set, "transpose");
  EXPECT_FALSE(dip.attributes.has_translation);
  const auto& r = dip.sequences[0];
  EXPECT_EQ(r.pose.scalar_type(), at::kFloat);
  EXPECT_LT((r.pose - core::axis_angle_to_matrix(aa).to(at::kFloat)).abs().max().item<double>(),
            1e-6);
  EXPECT_TRUE(at::allclose(r.acc, acc.narrow(1, 0, 5).to(at::kFloat)));
  const auto tc = read_pt_dataset(
      write("tc_test.pt",
            {{"acc", {acc}}, {"ori", {ori}}, {"pose", {aa}}, {"tran", {at::ones({10, 3})}}}));
  EXPECT_EQ(tc.record, "totalcapture");
  EXPECT_TRUE(at::allclose(tc.sequences[0].pose, r.pose));
}

TEST_F(PtDataset, BadFilesGiveOneLineNamingFileKeyAndSequence) {
  const std::vector<Sequence> seqs = {amass_sequence(8, 9), amass_sequence(6, 10)};
  const auto good = write("good.pt", lists_of(seqs, kAmassKeys));
  const auto error = [&](const std::string& path) {
    const auto m = bad_input_message([&] { read_pt_dataset(path); });
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  };
  // Truncated zip.
  {
    std::ifstream in(good, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string cut = dir_ + "/cut.pt";
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    EXPECT_EQ(error(cut).rfind(cut + ": truncated or corrupt torch.save file (", 0), 0u);
  }
  auto lists = lists_of(seqs, kAmassKeys);
  lists[1].second[1] = at::zeros({6, 23, 3, 3});  // pose of sequence 1
  EXPECT_EQ(error(write("shape.pt", lists)),
            dir_ +
                "/shape.pt: pose: sequence 1 (shape.pt#1): expected shape [6,24,3,3], found "
                "[6,23,3,3]");
  lists = lists_of(seqs, kAmassKeys);
  lists[5].second.pop_back();  // ori
  EXPECT_EQ(error(write("length.pt", lists)), dir_ + "/length.pt: ori: 1 sequences, but acc has 2");
  lists = lists_of(seqs, kAmassKeys);
  lists[4].second[1] = lists[4].second[1].clone();
  lists[4].second[1][3][2][1] = NAN;
  EXPECT_EQ(error(write("nan.pt", lists)),
            dir_ + "/nan.pt: acc: sequence 1 (nan.pt#1): non-finite value (nan) at frame 3");
  lists = lists_of(seqs, kAmassKeys);
  lists[6].second[0] = lists[6].second[0] * 2 + 1;
  EXPECT_NE(error(write("contact.pt", lists))
                .find("contact: sequence 0 (contact.pt#0): expected labels 0 or 1"),
            std::string::npos);
  lists = lists_of(seqs, {"acc", "ori"});
  EXPECT_NE(error(write("nopose.pt", lists)).find("nopose.pt: pose: missing"), std::string::npos);
  EXPECT_NE(error(good + "-missing").find("cannot read"), std::string::npos);
  EXPECT_NE(error(write("empty.pt", {})).find("acc: missing"), std::string::npos);
  // A state dict (a dict of tensors, not of lists) names the key.
  save_state_dict(dir_ + "/weights.pth", {{"acc", at::zeros({3})}});
  EXPECT_EQ(
      error(dir_ + "/weights.pth"),
      dir_ + "/weights.pth: acc: expected a list of tensors (one per sequence), found tensor");
}

// --- Interoperability with Python's torch (python3-torch), skipped when it is not installed.

// Each file as the tools write it: process.py (SPICExLAB/MobilePoser), preprocess.py
// (Xinyu-Yi/TransPose, PIP) and IMUPoser's 25 fps script; the same arrays in ref.npz.
constexpr const char* kWriteScript = R"PY(
import sys, torch
import numpy as np
folder = sys.argv[1]
torch.manual_seed(0)
def rot(*shape):
    aa = torch.randn(*shape, 3) * 0.5
    k = torch.zeros(*shape, 3, 3)
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -aa[..., 2], aa[..., 1], -aa[..., 0]
    return torch.linalg.matrix_exp(k - k.transpose(-1, -2))
ref = {}
def save(name, data):
    torch.save(data, folder + '/' + name)
    for key, values in data.items():
        for i, v in enumerate(values):
            ref['%s__%s__%d' % (name, key, i)] = v.numpy()
lengths = [11, 7]
# process.py process_amass: float32 lists, contact via .int() (int32)
save('CMU.pt', {
    'joint': [torch.randn(n, 24, 3) for n in lengths],
    'pose': [rot(n, 24) for n in lengths],
    'shape': [torch.randn(10) for n in lengths],
    'tran': [torch.randn(n, 3) for n in lengths],
    'acc': [torch.randn(n, 6, 3) for n in lengths],
    'ori': [rot(n, 6) for n in lengths],
    'contact': [(torch.rand(n, 2) < 0.5).int() for n in lengths]})
# a one-sequence record: Python pickles it with APPEND
save('one.pt', {'acc': [torch.randn(5, 6, 3)], 'ori': [rot(5, 6)], 'pose': [rot(5, 24)],
                'tran': [torch.randn(5, 3)]})
# process_imuposer: acc and ori are views of one imu storage (float64 here)
imus = [torch.randn(n, 60, dtype=torch.float64) for n in lengths]
save('imuposer_test.pt', {
    'acc': [imu[:, :15].view(-1, 5, 3) for imu in imus],
    'ori': [imu[:, 15:].view(-1, 5, 3, 3) for imu in imus],
    'pose': [rot(n, 24) for n in lengths],
    'tran': [torch.randn(n, 3).to(torch.float32) for n in lengths]})
# TransPose/PIP process_dipimu: pose (T,72) axis-angle, zero translation
save('test.pt', {'acc': [torch.randn(n, 6, 3) for n in lengths], 'ori': [rot(n, 6) for n in lengths],
                 'pose': [torch.randn(n, 72) * 0.4 for n in lengths],
                 'tran': [torch.zeros(n, 3) for n in lengths]})
# IMUPoser's 25 fps DIP file: joint, pose matrices, shape ones, zero tran, 6 sensors
save('dip_test.pt', {'joint': [torch.randn(n, 24, 3) for n in lengths],
                     'pose': [rot(n, 24) for n in lengths], 'shape': [torch.ones(10) for n in lengths],
                     'tran': [torch.zeros(n, 3) for n in lengths],
                     'acc': [torch.randn(n, 6, 3) for n in lengths], 'ori': [rot(n, 6) for n in lengths]})
np.savez(folder + '/ref.npz', **ref)
)PY";

constexpr const char* kLoadScript = R"PY(
import sys, torch
d = torch.load(sys.argv[1])
assert list(d.keys()) == ['b', 'a'], list(d.keys())
assert len(d['b']) == 1 and d['b'][0].dtype == torch.float64 and d['b'][0].shape == (2, 3)
assert torch.equal(d['b'][0], torch.arange(6, dtype=torch.float64).reshape(2, 3))
assert [t.dtype for t in d['a']] == [torch.int32, torch.uint8]
assert torch.equal(d['a'][1], torch.tensor([0, 1, 2], dtype=torch.uint8))
)PY";

std::string python_with_torch() {
  static const std::string interpreter = mp::testing::python_with("torch, numpy");
  return interpreter;
}

class PtPython : public ::testing::Test {
 protected:
  void SetUp() override {
    if (python_with_torch().empty())
      GTEST_SKIP() << "python3 with torch is not installed (apt-get install python3-torch)";
    dir_ = mp::testing::fresh_test_dir("pt_python");
    std::ofstream(dir_ + "/write.py") << kWriteScript;
    ASSERT_EQ(mp::testing::run_python(python_with_torch(), dir_ + "/write.py", {dir_}), 0);
  }
  at::Tensor ref(const NpzReader& npz, const std::string& file, const std::string& key, int i) {
    return npz.tensor(file + "__" + key + "__" + std::to_string(i));
  }
  std::string dir_;
};

TEST_F(PtPython, ReadsEachLayoutAsTheToolsWriteIt) {
  const NpzReader npz(dir_ + "/ref.npz");
  const auto amass = read_pt_dataset(dir_ + "/CMU.pt");
  EXPECT_EQ(amass.record, "amass");
  ASSERT_EQ(amass.sequences.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const auto& r = amass.sequences[i];
    EXPECT_TRUE(at::equal(r.acc, ref(npz, "CMU.pt", "acc", i).narrow(1, 0, 5)));
    EXPECT_TRUE(at::equal(r.pose, ref(npz, "CMU.pt", "pose", i)));
    EXPECT_TRUE(at::equal(r.contact, ref(npz, "CMU.pt", "contact", i).to(at::kByte)));
  }
  const auto one = read_pt_dataset(dir_ + "/one.pt");
  EXPECT_EQ(one.record, "totalcapture");
  EXPECT_TRUE(at::equal(one.sequences[0].tran, ref(npz, "one.pt", "tran", 0)));

  const auto imu = read_pt_dataset(dir_ + "/imuposer_test.pt");
  EXPECT_EQ(imu.record, "imuposer");
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(
        at::equal(imu.sequences[i].acc, ref(npz, "imuposer_test.pt", "acc", i).to(at::kFloat)));
    EXPECT_TRUE(
        at::equal(imu.sequences[i].ori, ref(npz, "imuposer_test.pt", "ori", i).to(at::kFloat)));
  }
  const auto tp = read_pt_dataset(dir_ + "/test.pt");
  EXPECT_EQ(tp.layout, PtLayout::kTransPose);
  EXPECT_EQ(tp.record, "dip");
  const auto aa = ref(npz, "test.pt", "pose", 1).reshape({-1, 24, 3});
  EXPECT_LT((tp.sequences[1].pose - core::axis_angle_to_matrix(aa)).abs().max().item<double>(),
            1e-6);

  EXPECT_NE(bad_input_message([&] { read_pt_dataset(dir_ + "/dip_test.pt"); }).find("--layout"),
            std::string::npos);
  const auto ip = read_pt_dataset(dir_ + "/dip_test.pt", PtLayout::kImuPoser);
  EXPECT_EQ(ip.attributes.fps, 25);
  EXPECT_TRUE(at::equal(ip.sequences[0].shape, at::ones({10})));
}

TEST_F(PtPython, PythonLoadsOurFile) {
  save_tensor_lists(dir_ + "/ours.pt",
                    {{"b", {at::arange(6, at::kDouble).reshape({2, 3})}},
                     {"a", {at::ones({4}, at::kInt), at::arange(3, at::kByte)}}});
  std::ofstream(dir_ + "/load.py") << kLoadScript;
  EXPECT_EQ(mp::testing::run_python(python_with_torch(), dir_ + "/load.py", {dir_ + "/ours.pt"}),
            0);
}

}  // namespace
}  // namespace mp::io
