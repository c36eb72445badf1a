// Output files of the infer job: BVH structure and angles, the AMASS npz round trip through the
// AMASS reader, the prediction npz keys (output_formats.h).
#include "infer/output_formats.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <vector>

#include "body/body_model.h"
#include "core/rotations.h"
#include "data/amass.h"
#include "io/npz.h"

namespace mp::infer {
namespace {

std::string temp(const std::string& name) { return testing::TempDir() + "/infer_out_" + name; }

Prediction simple_prediction(int64_t frames) {
  Prediction p;
  p.pose_local = at::eye(3).expand({frames, 24, 3, 3}).contiguous();
  p.tran = at::zeros({frames, 3});
  p.joints = at::zeros({frames, 24, 3});
  p.contact_logits = at::zeros({frames, 2});
  for (int64_t t = 0; t < frames; ++t) {
    p.tran[t][2] = 0.1f * t;
    // Root turned 30° about y, left elbow (18) bent 45° about z.
    p.pose_local[t][0] = core::axis_angle_to_matrix(at::tensor({0.f, 0.5235988f, 0.f}));
    p.pose_local[t][18] = core::axis_angle_to_matrix(at::tensor({0.f, 0.f, 0.7853982f}));
  }
  return p;
}

TEST(WriteBvh, HasTheSmplHierarchyAndOneMotionLinePerFrame) {
  const auto body = body::BodyModel::builtin();
  write_bvh(temp("a.bvh"), simple_prediction(4), *body, 30);
  std::ifstream in(temp("a.bvh"));
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_GT(lines.size(), 10u);
  EXPECT_EQ(lines[0], "HIERARCHY");
  EXPECT_EQ(lines[1], "ROOT pelvis");
  int joints = 0, end_sites = 0;
  size_t motion = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].find("JOINT ") != std::string::npos) ++joints;
    if (lines[i].find("End Site") != std::string::npos) ++end_sites;
    if (lines[i] == "MOTION") motion = i;
  }
  EXPECT_EQ(joints, 23);
  EXPECT_EQ(end_sites, 5);  // feet, head, hands
  ASSERT_GT(motion, 0u);
  EXPECT_EQ(lines[motion + 1], "Frames: 4");
  EXPECT_EQ(lines[motion + 2], "Frame Time: 0.03333333");
  ASSERT_EQ(lines.size(), motion + 3 + 4);
  std::vector<double> values;
  std::istringstream s(lines[motion + 3 + 2]);  // frame 2
  for (double v; s >> v;) values.push_back(v);
  ASSERT_EQ(values.size(), 6u + 23 * 3);
  EXPECT_NEAR(values[2], 0.2, 1e-6);   // Zposition = tran z
  EXPECT_NEAR(values[3], 0.0, 1e-4);   // root Xrotation
  EXPECT_NEAR(values[4], 30.0, 1e-4);  // root Yrotation, degrees
  // Joints are written depth first in id order: 0, 1, 4, 7, 10, 2, 5, 8, 11, 3, 6, 9, 12, 15,
  // 13, 16, 18, ...: the left elbow is 16th after the root, its channels start at 6 + 15·3.
  EXPECT_NEAR(values[6 + 15 * 3 + 2], 45.0, 1e-4);
  // Rest offset of the left hip = rest joint 1 − rest joint 0 of the body model.
  const auto rest = body::rest_shape(*body, at::Tensor()).joints;
  EXPECT_EQ(lines[5], "  JOINT left_hip");
  std::istringstream offset(lines[7].substr(lines[7].find("OFFSET") + 6));
  double x, y, z;
  offset >> x >> y >> z;
  EXPECT_NEAR(x, (rest[1][0] - rest[0][0]).item<double>(), 1e-6);
  EXPECT_NEAR(y, (rest[1][1] - rest[0][1]).item<double>(), 1e-6);
}

TEST(WriteAmassNpz, RoundTripsThroughTheAmassConversion) {
  const auto p = simple_prediction(5);
  write_amass_npz(temp("a.npz"), p, 30);
  const auto motion = data::read_amass_npz(temp("a.npz"));
  EXPECT_EQ(motion.poses.sizes(), (at::IntArrayRef{5, 156}));
  EXPECT_EQ(motion.gender, "neutral");
  EXPECT_DOUBLE_EQ(motion.mocap_framerate, 30);
  EXPECT_EQ(motion.poses.narrow(1, 66, 90).abs().max().item<double>(), 0.0);  // hands zero
  EXPECT_NEAR(motion.trans[3][1].item<double>(), -0.3, 1e-6);  // y-up z → z-up −y
  const auto back = data::convert_amass(motion, {}, nullptr);
  EXPECT_LT((back.local_rot - p.pose_local).abs().max().item<double>(), 1e-5);
  EXPECT_LT((back.tran - p.tran).abs().max().item<double>(), 1e-6);
}

TEST(WritePredictionNpz, ConcatenatesSequencesWithOffsetsAndNames) {
  write_prediction_npz(temp("p.npz"), {{"a", simple_prediction(3)}, {"b", simple_prediction(4)}},
                       30);
  const io::NpzReader npz(temp("p.npz"));
  EXPECT_EQ(npz.keys(), (std::vector<std::string>{"contact_prob", "fps", "joints", "names",
                                                  "offsets", "pose_local", "tran"}));
  EXPECT_EQ(npz.float_tensor("pose_local").size(0), 7);
  EXPECT_FLOAT_EQ(npz.float_tensor("contact_prob")[0][0].item<float>(), 0.5f);  // sigmoid(0)
  EXPECT_EQ(npz.tensor("offsets").to(at::kLong)[1].item<int64_t>(), 3);
  write_prediction_npz(temp("one.npz"), {{"a", simple_prediction(3)}}, 30);
  EXPECT_FALSE(io::NpzReader(temp("one.npz")).has("offsets"));
}

}  // namespace
}  // namespace mp::infer
