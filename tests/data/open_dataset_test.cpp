// data::open_dataset: a `.pt` dataset comes back as the same io::DatasetReader an HDF5 file gives,
// completed with mean-shape root-at-origin FK joints and, where the file has none, contacts.
#include "data/open_dataset.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <string>

#include "body/body_model.h"
#include "body/forward_kinematics.h"
#include "core/rotations.h"
#include "data/synthesis.h"
#include "io/pt_dataset.h"
#include "support/files.h"

namespace mp::data {
namespace {

io::TensorLists record(bool with_contact) {
  at::manual_seed(5);
  const int64_t n = 20;
  io::TensorLists lists = {{"acc", {at::randn({n, 6, 3})}},
                           {"ori", {core::axis_angle_to_matrix(at::randn({n, 6, 3}))}},
                           {"pose", {core::axis_angle_to_matrix(at::randn({n, 24, 3}) * 0.3)}},
                           {"tran", {at::cumsum(at::randn({n, 3}) * 0.01, 0)}}};
  if (with_contact) lists.push_back({"contact", {at::ones({n, 2}, at::kInt)}});
  return lists;
}

TEST(OpenDataset, CompletesPtRecordsWithFkJointsAndDerivedContacts) {
  const std::string dir = mp::testing::fresh_test_dir("open_dataset");
  const auto lists = record(false);
  io::save_tensor_lists(dir + "/tc.pt", lists);
  const io::DatasetReader reader = open_dataset(dir + "/tc.pt", {});
  EXPECT_EQ(reader.attributes().fps, 60);  // the original's totalcapture record
  EXPECT_EQ(reader.attributes().source, "totalcapture");
  EXPECT_EQ(reader.attributes().body_model, "builtin");
  ASSERT_EQ(reader.num_sequences(), 1);
  EXPECT_EQ(reader.names()[0], "tc.pt#0");
  const auto r = reader.read_sequence(0);
  const auto model = body::BodyModel::builtin();
  const auto pose = lists[2].second[0];
  const auto joints =
      body::forward_kinematics(pose, body::rest_shape(*model, at::Tensor()).joints).joints;
  EXPECT_TRUE(at::allclose(r.joints, joints));
  EXPECT_TRUE(at::allclose(r.joints.select(1, 0), at::zeros({20, 3})));  // root at origin
  const auto contact =
      foot_contact_labels(joints + lists[3].second[0].unsqueeze(1), contact_threshold_m(60));
  EXPECT_TRUE(at::equal(r.contact, contact));
  EXPECT_TRUE(at::equal(r.present, at::ones({20, 5}, at::kByte)));
  EXPECT_TRUE(at::equal(r.acc, lists[0].second[0].narrow(1, 0, 5)));
  EXPECT_TRUE(at::equal(reader.read_frames("tran", 5, 9), lists[3].second[0].narrow(0, 5, 4)));

  io::save_tensor_lists(dir + "/amass.pt", record(true));
  const auto stored = open_dataset(dir + "/amass.pt", {}).read_sequence(0);
  EXPECT_TRUE(at::equal(stored.contact, at::ones({20, 2}, at::kByte)));  // as stored
}

}  // namespace
}  // namespace mp::data
