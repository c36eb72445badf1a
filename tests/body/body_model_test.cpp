// BodyModel validation and the npz round trip.
#include "body/body_model.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "body/body_fixtures.h"
#include "core/error.h"
#include "io/npz.h"
#include "support/errors.h"

namespace mp::body {
namespace {

std::string error_of(BodyModelArrays arrays) {
  return mp::testing::bad_input_message([&] { BodyModel model(std::move(arrays)); });
}

TEST(BodyModel, RejectsWrongShapesNamingTheArray) {
  auto a = testing::make_test_body_arrays();
  a.weights = at::zeros({48, 23});
  EXPECT_EQ(error_of(a), "test-body: weights: expected shape [48,24], found [48,23]");
  a = testing::make_test_body_arrays();
  a.shapedirs = at::zeros({48, 3, 4});
  EXPECT_EQ(error_of(a), "test-body: shapedirs: expected at least 10 shape components, found 4");
  a = testing::make_test_body_arrays();
  a.parents[4] = 7;
  EXPECT_NE(error_of(a).find("kintree_table: parent of joint 4 is 7"), std::string::npos);
  a = testing::make_test_body_arrays();
  a.sensor_sites["head"] = 999;
  EXPECT_NE(error_of(a).find("sensor site 'head': vertex 999 out of range"), std::string::npos);
}

TEST(BodyModel, SmplSizedModelsGetTheMethodsSensorVertices) {
  EXPECT_EQ(smpl_sensor_sites().at("left_wrist"), 1961);
  EXPECT_EQ(smpl_sensor_sites().at("right_wrist"), 5424);
  EXPECT_EQ(smpl_sensor_sites().at("left_thigh"), 876);
  EXPECT_EQ(smpl_sensor_sites().at("right_thigh"), 4362);
  EXPECT_EQ(smpl_sensor_sites().at("left_lower_leg"), 1176);
  EXPECT_EQ(smpl_sensor_sites().at("right_lower_leg"), 4662);
  EXPECT_EQ(smpl_sensor_sites().at("head"), 411);
  EXPECT_EQ(smpl_sensor_sites().at("pelvis"), 3021);
}

TEST(BodyModel, NpzRoundTripKeepsArraysAndSites) {
  const auto model = testing::make_test_body();
  const std::string path = ::testing::TempDir() + "/test_body.npz";
  save_npz(*model, path);
  const auto loaded = BodyModel::load_npz(path);
  EXPECT_TRUE(at::equal(loaded->v_template(), model->v_template()));
  EXPECT_TRUE(at::equal(loaded->weights(), model->weights()));
  EXPECT_TRUE(at::equal(loaded->stored_rest_joints(), model->stored_rest_joints()));
  EXPECT_EQ(loaded->parents(), model->parents());
  EXPECT_EQ(loaded->sensor_sites(), model->sensor_sites());
  EXPECT_EQ(loaded->sha256().size(), 64u);
}

TEST(BodyModel, LoadNpzNamesMissingArrays) {
  const std::string path = ::testing::TempDir() + "/missing_file_xyz.npz";
  EXPECT_THROW(BodyModel::load_npz(path), Error);
}

}  // namespace
}  // namespace mp::body

namespace mp::body {
namespace {

// AMASS's SMPL+H model.npz: 52 joints; the first 24 rows of the regressor are used and finger
// weights are folded into their SMPL-24 ancestor (the wrist), so skinning stays a partition of 1.
TEST(BodyModel, ReadsSmplhLayoutUsingTheFirst24Joints) {
  const auto base = testing::make_test_body_arrays();
  const std::string path = ::testing::TempDir() + "/smplh_model.npz";
  {
    io::NpzWriter npz(path);
    npz.add("v_template", base.v_template);
    npz.add("shapedirs", at::zeros({48, 3, 16}));
    auto regressor = at::zeros({52, 48});
    regressor.narrow(0, 0, 23).copy_(base.j_regressor.narrow(0, 0, 23));
    regressor[37].copy_(base.j_regressor[23]);
    npz.add("J_regressor", regressor);
    auto weights = at::zeros({48, 52});
    weights.narrow(1, 0, 24).copy_(base.weights);
    // Vertex 41 (left wrist) gives half its weight to a left finger tip (joint 30); SMPL+H's
    // right index base (37) regresses where SMPL's right hand (23) is.
    weights[41][20] = 0.5f;
    weights[41][30] = 0.5f;
    weights.select(1, 37).copy_(weights.select(1, 23));
    weights.select(1, 23).zero_();
    npz.add("weights", weights);
    // SMPL+H tree: body 0-21 as SMPL; five 3-joint fingers per hand, left 22-36 off joint 20,
    // right 37-51 off joint 21 (docs/formats.md §1.5).
    std::vector<int64_t> kintree(2 * 52);
    for (int i = 0; i < 22; ++i) kintree[i] = smpl_parents()[i];
    for (int i = 22; i < 52; ++i) kintree[i] = (i - 22) % 3 == 0 ? (i < 37 ? 20 : 21) : i - 1;
    for (int i = 0; i < 52; ++i) kintree[52 + i] = i;
    npz.add("kintree_table", at::tensor(kintree).reshape({2, 52}));
    npz.add("f", base.faces);
    npz.add("posedirs", at::zeros({48, 3, 459}));
    npz.close();
  }
  const auto model = BodyModel::load_npz(path);
  EXPECT_EQ(model->j_regressor().sizes(), (std::vector<int64_t>{24, 48}));
  EXPECT_EQ(model->weights().sizes(), (std::vector<int64_t>{48, 24}));
  EXPECT_FLOAT_EQ(model->weights()[41][20].item<float>(), 0.5f);  // wrist keeps its half
  EXPECT_FLOAT_EQ(model->weights()[41][22].item<float>(), 0.5f);  // the finger's half -> left hand
  EXPECT_TRUE(at::equal(model->weights(), [&] {
    auto w = base.weights.clone();
    w[41][20] = 0.5f;
    w[41][22] = 0.5f;
    return w;
  }()));
  EXPECT_TRUE(at::equal(model->j_regressor(), base.j_regressor));
  EXPECT_EQ(model->shapedirs().size(2), 10);
  EXPECT_EQ(model->parents(), smpl_parents());
}

}  // namespace
}  // namespace mp::body

namespace mp::body {
namespace {

// .npy bytes in numpy's layout for a uint32 (or uint64) array, which encode_npy cannot write.
std::vector<uint8_t> unsigned_npy(const std::vector<uint64_t>& values, const std::string& shape,
                                  int size) {
  std::string header = "{'descr': '<u" + std::to_string(size) +
                       "', 'fortran_order': False, 'shape': " + shape + ", }";
  header.resize((10 + header.size() + 1 + 63) / 64 * 64 - 11, ' ');
  header += '\n';
  std::vector<uint8_t> out = {0x93,
                              'N',
                              'U',
                              'M',
                              'P',
                              'Y',
                              1,
                              0,
                              static_cast<uint8_t>(header.size() & 0xFF),
                              static_cast<uint8_t>(header.size() >> 8)};
  out.insert(out.end(), header.begin(), header.end());
  for (uint64_t v : values) {
    for (int b = 0; b < size; ++b) out.push_back(static_cast<uint8_t>(v >> (8 * b)));
  }
  return out;
}

void write_smpl_layout(const std::string& path, const BodyModelArrays& base, int size,
                       uint64_t root_parent, const std::vector<uint64_t>& faces) {
  io::NpzWriter npz(path);
  npz.add("v_template", base.v_template.to(at::kDouble));
  npz.add("shapedirs", base.shapedirs.to(at::kDouble));
  npz.add("J_regressor", base.j_regressor.to(at::kDouble));
  npz.add("weights", base.weights.to(at::kDouble));
  npz.add("J", base.rest_joints.to(at::kDouble));
  std::vector<uint64_t> kintree(48);
  for (int i = 0; i < 24; ++i) {
    kintree[i] = i == 0 ? root_parent : static_cast<uint64_t>(smpl_parents()[i]);
    kintree[24 + i] = i;
  }
  npz.add_npy("kintree_table", unsigned_npy(kintree, "(2, 24)", size));
  npz.add_npy("f", unsigned_npy(faces, "(" + std::to_string(faces.size() / 3) + ", 3)", size));
  npz.close();
}

// The SMPL pickle's f and kintree_table are uint32 (root parent 2^32-1); np.savez keeps that.
TEST(BodyModel, LoadsSmplLayoutWithUnsignedFacesAndKintree) {
  const auto base = testing::make_test_body_arrays();
  const std::string path = ::testing::TempDir() + "/smpl_uint32.npz";
  write_smpl_layout(path, base, 4, 4294967295u, {0, 1, 2, 1, 3, 47});
  const auto model = BodyModel::load_npz(path);
  EXPECT_EQ(model->faces().scalar_type(), at::kLong);
  EXPECT_TRUE(
      at::equal(model->faces(), at::tensor({0, 1, 2, 1, 3, 47}, at::kLong).reshape({2, 3})));
  EXPECT_EQ(model->parents(), smpl_parents());
  EXPECT_TRUE(at::allclose(model->v_template(), base.v_template));
  // uint64 stores the root's parent as 2^64-1, which int64 cannot hold; it is never used.
  const std::string wide = ::testing::TempDir() + "/smpl_uint64.npz";
  write_smpl_layout(wide, base, 8, 18446744073709551615u, {0, 1, 2, 1, 3, 47});
  EXPECT_EQ(BodyModel::load_npz(wide)->parents(), smpl_parents());
  // A face index past the vertices is named, with the file.
  write_smpl_layout(path, base, 4, 4294967295u, {0, 1, 2, 1, 3, 4294967295u});
  try {
    BodyModel::load_npz(path);
    ADD_FAILURE() << "loaded a face index past the mesh";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": f: vertex index out of range [0, 48)");
  }
}

}  // namespace
}  // namespace mp::body
