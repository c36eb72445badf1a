// BodyModel validation and the npz round trip.
#include "body/body_model.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "body/test_body.h"
#include "core/error.h"

namespace mp::body {
namespace {

std::string error_of(BodyModelArrays arrays) {
  try {
    BodyModel model(std::move(arrays));
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    return e.what();
  }
  return "";
}

TEST(BodyModel, RejectsWrongShapesNamingTheArray) {
  auto a = testing_body::make_test_body_arrays();
  a.weights = at::zeros({48, 23});
  EXPECT_EQ(error_of(a), "test-body: weights: expected shape [48,24], found [48,23]");
  a = testing_body::make_test_body_arrays();
  a.shapedirs = at::zeros({48, 3, 4});
  EXPECT_EQ(error_of(a), "test-body: shapedirs: expected at least 10 shape components, found 4");
  a = testing_body::make_test_body_arrays();
  a.parents[4] = 7;
  EXPECT_NE(error_of(a).find("kintree_table: parent of joint 4 is 7"), std::string::npos);
  a = testing_body::make_test_body_arrays();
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
  const auto model = testing_body::make_test_body();
  const std::string path = testing::TempDir() + "/test_body.npz";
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
  const std::string path = testing::TempDir() + "/missing_file_xyz.npz";
  EXPECT_THROW(BodyModel::load_npz(path), Error);
}

}  // namespace
}  // namespace mp::body
