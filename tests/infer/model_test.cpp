// Model loading: our weight files with their sidecar, errors naming file and key, and a state dict
// written by Python's torch.save with the original's module layout (docs/method.md §5.4).
#include "infer/model.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/process.h"
#include "infer/offline.h"
#include "io/npz.h"
#include "io/state_dict.h"
#include "models/mobileposer_net.h"
#include "models/post_process.h"
#include "models/weights.h"
#include "support/errors.h"

namespace mp::infer {
namespace {

std::string temp(const std::string& name) { return ::testing::TempDir() + "/infer_model_" + name; }

using mp::testing::bad_input_message;

TEST(LoadModel, ReadsSaveWeightsFilesAndTheSidecar) {
  at::manual_seed(3);
  models::MobilePoserNet saved;
  const auto path = temp("net.pth");
  models::save_weights(*saved, path);
  std::ofstream(path + ".json")
      << "{\"config\": {\"lr\": 0.001}, \"fps\": 25.0, \"sensor_set\": \"transpose\"}";
  const auto loaded = load_model(path);
  EXPECT_FALSE(loaded.net->is_training());
  EXPECT_DOUBLE_EQ(loaded.fps, 25.0);
  EXPECT_EQ(loaded.sensor_set, "transpose");
  const auto a = models::state_dict(*saved), b = models::state_dict(*loaded.net);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    EXPECT_TRUE(at::equal(a[i].second, b[i].second)) << a[i].first;
  std::filesystem::remove(path + ".json");
  EXPECT_DOUBLE_EQ(load_model(path).fps, 30.0);  // no sidecar: the method's 30 fps
}

TEST(LoadModel, RejectsASidecarThatIsNotJsonOrHasWrongTypes) {
  at::manual_seed(3);
  models::MobilePoserNet saved;
  const auto path = temp("sidecar_net.pth");
  models::save_weights(*saved, path);
  std::ofstream(path + ".json") << "{\"fps\": \"thirty\"}";
  EXPECT_NE(bad_input_message([&] {
              load_model(path);
            }).find(path + ".json: fps: expected a number, found string"),
            std::string::npos);
  std::ofstream(path + ".json") << "{\"fps\": 30, \"sensor_set\": 5}";
  EXPECT_NE(bad_input_message([&] {
              load_model(path);
            }).find(path + ".json: sensor_set: expected a string, found number"),
            std::string::npos);
  std::ofstream(path + ".json") << "{\"fps\": 30,";
  EXPECT_NE(bad_input_message([&] { load_model(path); }).find(path + ".json: invalid JSON"),
            std::string::npos);
  std::ofstream(path + ".json") << "{\"fps\": -2}";
  EXPECT_NE(bad_input_message([&] { load_model(path); }).find(path + ".json: fps: expected > 0"),
            std::string::npos);
  std::filesystem::remove(path + ".json");
}

TEST(LoadModel, NamesFileAndKeyOnBadInput) {
  EXPECT_NE(bad_input_message([] { load_model(temp("missing.pth")); }).find(temp("missing.pth")),
            std::string::npos);
  at::manual_seed(3);
  models::MobilePoserNet net;
  auto tensors = models::state_dict(*net);
  tensors.erase(tensors.begin());  // drop pose.pose.linear1.weight
  io::save_state_dict(temp("partial.pth"), tensors);
  const auto message = bad_input_message([] { load_model(temp("partial.pth")); });
  EXPECT_NE(message.find(temp("partial.pth") + ": pose.pose.linear1.weight: missing"),
            std::string::npos)
      << message;
}

// The original's layout in Python: RNN blocks named linear1/rnn/linear2 inside pose.pose,
// joints.joints, foot_contact.footcontact, velocity.vel; predictions of the offline forward.
constexpr const char* kPythonScript = R"PY(
import sys, numpy as np, torch, torch.nn as nn
class RNN(nn.Module):
    def __init__(self, n_in, n_out, h, bi):
        super().__init__()
        self.linear1 = nn.Linear(n_in, h)
        self.rnn = nn.LSTM(h, h, 2, bidirectional=bi, batch_first=True)
        self.linear2 = nn.Linear(h * (2 if bi else 1), n_out)
    def forward(self, x):
        return self.linear2(self.rnn(torch.relu(self.linear1(x)))[0])
class Wrap(nn.Module):
    def __init__(self, name, *args):
        super().__init__()
        setattr(self, name, RNN(*args))
        self.inner = name
    def forward(self, x):
        return getattr(self, self.inner)(x)
class Net(nn.Module):
    def __init__(self):
        super().__init__()
        self.pose = Wrap('pose', 132, 96, 256, True)
        self.joints = Wrap('joints', 60, 72, 256, True)
        self.foot_contact = Wrap('footcontact', 132, 2, 64, True)
        self.velocity = Wrap('vel', 132, 72, 256, False)
torch.manual_seed(0)
net = Net().eval()
x = torch.randn(1, 17, 60) * 0.5
with torch.no_grad():
    j = net.joints(x)
    u = torch.cat([j, x], -1)
    p, c, v = net.pose(u), net.foot_contact(u), net.velocity(u)
torch.save(net.state_dict(), sys.argv[1])
np.savez(sys.argv[2], x=x[0].numpy(), joints=j[0].numpy(), pose_r6d=p[0].numpy(),
         contact=c[0].numpy(), velocity=v[0].numpy())
)PY";

TEST(LoadModel, ReadsAPythonStateDictAndReproducesItsForward) {
  const std::string python = "/usr/bin/python3";
  if (!core::program_succeeds({python, "-c", "import torch, numpy"})) {
    GTEST_SKIP() << python << " has no torch/numpy";
  }
  const auto script = temp("make_weights.py"), pth = temp("python.pth"), ref = temp("python.npz");
  std::ofstream(script) << kPythonScript;
  ASSERT_EQ(core::run_program({python, script, pth, ref}), 0);
  const auto model = load_model(pth);
  const io::NpzReader npz(ref);
  const auto x = npz.float_tensor("x");
  const auto p = predict_offline(model.net, x, -0.9, {});
  auto diff = [](const at::Tensor& a, const at::Tensor& b) {
    return (a.to(at::kDouble) - b.to(at::kDouble)).abs().max().item<double>();
  };
  EXPECT_LT(diff(p.joints.reshape({17, 72}), npz.float_tensor("joints")), 2e-5);
  EXPECT_LT(diff(p.contact_logits, npz.float_tensor("contact")), 2e-5);
  EXPECT_LT(diff(p.velocity.reshape({17, 72}), npz.float_tensor("velocity")), 2e-5);
  EXPECT_LT(diff(p.pose_local, models::post_process_pose(npz.float_tensor("pose_r6d"))), 1e-4);
}

}  // namespace
}  // namespace mp::infer
