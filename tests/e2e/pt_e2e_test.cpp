// `.pt` datasets through the real CLI (docs/pt-datasets.md): export-data writes the original's
// record, import pt reads it back, eval on the .pt equals eval on the same data as HDF5 in every
// metric, train and inspect read it, and bad files give one line naming file, key and sequence,
// exit 2 and no output. Python's torch.load checks the export where python3-torch is installed.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/json.h"
#include "core/rotations.h"
#include "io/npz.h"
#include "io/pt_dataset.h"
#include "models/mobileposer_net.h"
#include "models/weights.h"
#include "support/cli.h"
#include "support/datasets.h"
#include "support/errors.h"
#include "support/files.h"
#include "support/python.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::expect_bad_input;
using mp::testing::run_cli;

class PtE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = mp::testing::fresh_test_dir("pt_e2e");
    at::manual_seed(3);
    models::MobilePoserNet net;
    models::save_weights(*net, dir_ + "/model.pth");
    mp::testing::write_tiny_dataset(dir_ + "/test.h5", {{40, 1}, {36, 2}});
  }
  // The original's AMASS record as process.py writes it, from our own writer.
  std::string write_amass_pt(const std::string& name) {
    io::TensorLists lists = {{"joint", {}}, {"pose", {}}, {"shape", {}},  {"tran", {}},
                             {"acc", {}},   {"ori", {}},  {"contact", {}}};
    at::manual_seed(11);
    for (int64_t n : {30, 24}) {
      lists[0].second.push_back(at::randn({n, 24, 3}));
      lists[1].second.push_back(core::axis_angle_to_matrix(at::randn({n, 24, 3}) * 0.2));
      lists[2].second.push_back(at::randn({10}));
      lists[3].second.push_back(at::randn({n, 3}));
      lists[4].second.push_back(at::randn({n, 6, 3}));
      lists[5].second.push_back(core::axis_angle_to_matrix(at::randn({n, 6, 3})));
      lists[6].second.push_back(at::randint(0, 2, {n, 2}, at::kInt));
    }
    const std::string path = dir_ + "/" + name;
    io::save_tensor_lists(path, lists);
    return path;
  }
  std::string dir_;
};

core::Json metrics(const std::string& folder) {
  auto json = core::read_json_file(folder + "/metrics.json");
  return core::Json{{"combos", json["combos"]},
                    {"mean", json["mean"]},
                    {"frames", json["frames"]},
                    {"sequences", json["sequences"]}};
}

TEST_F(PtE2E, EvalOnPtEqualsEvalOnTheSameDataAsHdf5) {
  const auto pt = write_amass_pt("CMU.pt");
  auto r = run_cli("import pt " + pt + " --out " + dir_ + "/CMU.h5", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| " + dir_ + "/CMU.h5"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("layout mobileposer (the original's AMASS record), 30 fps, 2 sequences"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("wrote " + dir_ + "/CMU.h5 (2 sequences, 54 frames"), std::string::npos)
      << r.out;
  const std::string eval = "eval --weights " + dir_ + "/model.pth --combos lw_rp,rp --no-progress";
  r = run_cli(eval + " --data " + pt + " --out " + dir_ + "/rep_pt", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find(pt + ": layout mobileposer"), std::string::npos) << r.err;
  r = run_cli(eval + " --data " + dir_ + "/CMU.h5 --out " + dir_ + "/rep_h5", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto a = metrics(dir_ + "/rep_pt"), b = metrics(dir_ + "/rep_h5");
  EXPECT_EQ(a, b);
  EXPECT_EQ(a["sequences"], 2);
  EXPECT_GT(a["mean"]["mpjre_deg"].get<double>(), 0);

  r = run_cli("inspect " + pt, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("CMU.pt#1"), std::string::npos) << r.out;

  // infer and stream read the .pt; infer's prediction equals the one from the HDF5 file.
  for (const char* command : {"infer", "stream"}) {
    for (const std::string& data : {pt, dir_ + "/CMU.h5"}) {
      r = run_cli(std::string(command) + " --weights " + dir_ + "/model.pth --data " + data +
                      " --combo lw_rp --sequence 1 --out " + data + "." + command +
                      ".npz --no-progress",
                  dir_);
      ASSERT_EQ(r.exit_code, 0) << command << " " << data << "\n" << r.err;
    }
    if (std::string(command) == "stream") continue;  // its npz holds per-frame latencies
    const io::NpzReader from_pt(pt + "." + command + ".npz"),
        from_h5(dir_ + "/CMU.h5." + command + ".npz");
    ASSERT_EQ(from_pt.keys(), from_h5.keys());
    for (const auto& key : from_pt.keys()) {
      const auto x = from_pt.read(key), y = from_h5.read(key);
      EXPECT_EQ(x.shape, y.shape) << key;
      EXPECT_EQ(x.data, y.data) << key;
    }
  }
}

TEST_F(PtE2E, ExportDataRoundTripsThroughImportPt) {
  auto r = run_cli("export-data " + dir_ + "/test.h5 --out " + dir_ + "/test.pt", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("[N,2] int32"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[N,6,3,3] float32"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + dir_ + "/test.pt (the original's amass record, 2 sequences"),
            std::string::npos)
      << r.out;
  const auto d = io::read_pt_dataset(dir_ + "/test.pt");
  EXPECT_EQ(d.record, "amass");
  ASSERT_EQ(d.sequences.size(), 2u);
  EXPECT_EQ(d.sequences[0].frames(), 40);

  // dip has joint and shape but no contact: the reader cannot tell it from IMUPoser's files.
  r = run_cli("export-data " + dir_ + "/test.h5 --record dip --out " + dir_ + "/dip_test.pt", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("import pt " + dir_ + "/dip_test.pt --out " + dir_ + "/dip.h5", dir_);
  expect_bad_input(r, "give --layout mobileposer or --layout imuposer", {dir_ + "/dip.h5"});
  r = run_cli("import pt " + dir_ + "/dip_test.pt --layout mobileposer --out " + dir_ + "/dip.h5",
              dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("inspect --layout imuposer " + dir_ + "/dip_test.pt", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("25 fps"), std::string::npos) << r.out;
}

TEST_F(PtE2E, TrainReadsPt) {
  const auto pt = write_amass_pt("train.pt");
  const auto r = run_cli("train --config " + mp::testing::source_dir() +
                             "/configs/quick.toml --data " + pt + " --out " + dir_ +
                             "/run --module foot_contact --device cpu "
                             "--threads 1 --no-progress --set train.epochs=1 --set data.window=10",
                         dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + dir_ + "/run/foot_contact/best-1.pth"), std::string::npos)
      << r.out;
}

TEST_F(PtE2E, BadFilesExitTwoWithOneLineNamingFileKeyAndSequence) {
  const auto good = write_amass_pt("good.pt");
  auto lists = io::load_tensor_lists(good);
  const auto write = [&](const std::string& name, const io::TensorLists& l) {
    io::save_tensor_lists(dir_ + "/" + name, l);
    return dir_ + "/" + name;
  };
  auto wrong_shape = lists;
  wrong_shape[4].second[1] = at::zeros({24, 5, 3});  // acc of sequence 1
  auto short_list = lists;
  short_list[1].second.pop_back();  // pose
  auto nan = lists;
  nan[5].second[0] = nan[5].second[0].clone();  // the lists share tensors
  nan[5].second[0][7][2][1][1] = NAN;           // ori of sequence 0, frame 7
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(dir_ + "/cut.pt", std::ios::binary) << bytes.substr(0, bytes.size() - 200);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {write("shape.pt", wrong_shape),
       "shape.pt: acc: sequence 1 (shape.pt#1): expected shape [N,6,3], found [24,5,3]"},
      {write("short.pt", short_list), "short.pt: pose: 1 sequences, but acc has 2"},
      {write("nan.pt", nan),
       "nan.pt: ori: sequence 0 (nan.pt#0): non-finite value (nan) at frame 7"},
      {dir_ + "/cut.pt", "cut.pt: truncated or corrupt torch.save file ("}};
  for (const auto& [path, message] : cases) {
    auto r = run_cli("eval --weights " + dir_ + "/model.pth --data " + path + " --out " + dir_ +
                         "/rep --no-progress",
                     dir_);
    expect_bad_input(r, "error: " + dir_ + "/" + message, {dir_ + "/rep"});
    r = run_cli("import pt " + path + " --out " + dir_ + "/bad.h5", dir_);
    expect_bad_input(r, "error: " + dir_ + "/" + message, {dir_ + "/bad.h5"});
  }
  const auto r = run_cli("inspect --layout tranpose " + good, dir_);
  expect_bad_input(r, "--layout tranpose: expected auto, mobileposer, transpose, pip or imuposer");
}

// Python's torch.load reads export-data's file with the original's keys, shapes and dtypes.
constexpr const char* kCheckScript = R"PY(
import sys, torch
d = torch.load(sys.argv[1])
assert list(d.keys()) == ['joint', 'pose', 'shape', 'tran', 'acc', 'ori', 'contact'], list(d.keys())
assert all(len(v) == 2 for v in d.values())
for i, n in enumerate([40, 36]):
    assert d['joint'][i].shape == (n, 24, 3) and d['joint'][i].dtype == torch.float32
    assert d['pose'][i].shape == (n, 24, 3, 3) and d['pose'][i].dtype == torch.float32
    assert d['shape'][i].shape == (10,) and d['shape'][i].dtype == torch.float32
    assert d['tran'][i].shape == (n, 3) and d['tran'][i].dtype == torch.float32
    assert d['acc'][i].shape == (n, 6, 3) and d['acc'][i].dtype == torch.float32
    assert d['ori'][i].shape == (n, 6, 3, 3) and d['ori'][i].dtype == torch.float32
    assert d['contact'][i].shape == (n, 2) and d['contact'][i].dtype == torch.int32
    # the loader's view of it (mobileposer/data.py): sensors 0-4, rotation matrices
    o = d['ori'][i][:, :5]
    eye = torch.eye(3).expand(n, 5, 3, 3)
    assert (o.transpose(-1, -2) @ o - eye).abs().max() < 1e-4
    assert torch.allclose(d['ori'][i][:, 5], d['pose'][i][:, 0], atol=1e-6)  # pelvis = root
t = torch.load(sys.argv[2])
assert list(t.keys()) == ['acc', 'ori', 'pose', 'tran'], list(t.keys())
assert t['acc'][0].shape == (40, 5, 3) and t['ori'][1].shape == (36, 5, 3, 3)
)PY";

TEST_F(PtE2E, PythonTorchLoadReadsExportData) {
  const std::string python = mp::testing::python_with("torch");
  if (python.empty())
    GTEST_SKIP() << "python3 with torch is not installed (apt-get install python3-torch)";
  auto r = run_cli("export-data " + dir_ + "/test.h5 --out " + dir_ + "/CMU.pt", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli(
      "export-data " + dir_ + "/test.h5 --record imuposer --out " + dir_ + "/imuposer_test.pt",
      dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir_ + "/check.py") << kCheckScript;
  EXPECT_EQ(mp::testing::run_python(python, dir_ + "/check.py",
                                    {dir_ + "/CMU.pt", dir_ + "/imuposer_test.pt"}),
            0);
}

}  // namespace
}  // namespace mp::e2e
