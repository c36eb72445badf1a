// Weights <-> files and named tensors: round trip, prefixes, errors naming the key.
#include "models/weights.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>

#include "core/error.h"
#include "io/state_dict.h"
#include "models/mobileposer_net.h"
#include "models/modules.h"

namespace mp::models {
namespace {

std::string temp_path(const std::string& name) { return testing::TempDir() + "/models_" + name; }

bool same_weights(const torch::nn::Module& a, const torch::nn::Module& b) {
  const auto x = state_dict(a), y = state_dict(b);
  if (x.size() != y.size()) return false;
  for (size_t i = 0; i < x.size(); ++i) {
    if (x[i].first != y[i].first || !torch::equal(x[i].second, y[i].second)) return false;
  }
  return true;
}

TEST(Weights, CompositeNetRoundTripsThroughAFile) {
  torch::manual_seed(1);
  MobilePoserNet saved;
  const auto path = temp_path("net.pth");
  save_weights(*saved, path);
  torch::manual_seed(2);
  MobilePoserNet loaded;
  ASSERT_FALSE(same_weights(*saved, *loaded));
  load_weights(*loaded, path);
  EXPECT_TRUE(same_weights(*saved, *loaded));
  // A Lightning-style single-module load: the Poser's own keys are under "pose.".
  Poser poser;
  load_weights(*poser, path, "pose.");
  EXPECT_TRUE(same_weights(*saved->pose, *poser));
}

TEST(Weights, PrefixedSaveGivesCompositeKeys) {
  FootContact contact;
  const auto path = temp_path("contact.pth");
  save_weights(*contact, path, "foot_contact.");
  const auto tensors = io::load_state_dict(path);
  ASSERT_EQ(tensors.size(), 20u);
  EXPECT_EQ(tensors.front().first, "foot_contact.footcontact.linear1.weight");
}

TEST(Weights, LoadNamesMissingUnexpectedAndMisshapenKeys) {
  Velocity velocity;
  auto tensors = state_dict(*velocity);
  const auto message = [&](const NamedTensors& t) {
    try {
      load_state_dict(*velocity, t, "w.pth");
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto missing = tensors;
  missing.pop_back();
  EXPECT_NE(message(missing).find("w.pth: vel.linear2.bias: missing"), std::string::npos)
      << message(missing);
  auto unexpected = tensors;
  unexpected.emplace_back("vel.extra", torch::zeros({1}));
  EXPECT_NE(message(unexpected).find("w.pth: vel.extra: unexpected"), std::string::npos);
  auto misshapen = tensors;
  misshapen[0].second = torch::zeros({3, 3});
  EXPECT_NE(message(misshapen).find("vel.linear1.weight: expected shape [256,132], found [3,3]"),
            std::string::npos)
      << message(misshapen);
}

}  // namespace
}  // namespace mp::models
