// A tiny made-up SMPL-layout body for tests (docs/formats.md §2.7): 24 joints with the SMPL tree,
// two vertices per joint placed symmetrically about it (so J_regressor rows average them) and
// skinned rigidly to that joint. No number comes from a real model file.
#pragma once

#include <ATen/ATen.h>

#include "body/body_model.h"

namespace mp::body::testing {

inline at::Tensor test_rest_joints() {
  // Absolute rest positions, y up, left = +x, root at 0.9 m.
  const float j[24][3] = {
      {0, 0.9f, 0},      {0.1f, 0.8f, 0},    {-0.1f, 0.8f, 0},    {0, 1.0f, 0},
      {0.1f, 0.45f, 0},  {-0.1f, 0.45f, 0},  {0, 1.1f, 0},        {0.1f, 0.08f, 0},
      {-0.1f, 0.08f, 0}, {0, 1.2f, 0},       {0.1f, 0.02f, 0.1f}, {-0.1f, 0.02f, 0.1f},
      {0, 1.45f, 0},     {0.08f, 1.35f, 0},  {-0.08f, 1.35f, 0},  {0, 1.6f, 0},
      {0.18f, 1.38f, 0}, {-0.18f, 1.38f, 0}, {0.45f, 1.38f, 0},   {-0.45f, 1.38f, 0},
      {0.7f, 1.38f, 0},  {-0.7f, 1.38f, 0},  {0.8f, 1.38f, 0},    {-0.8f, 1.38f, 0}};
  return at::from_blob(const_cast<float*>(&j[0][0]), {24, 3}, at::kFloat).clone();
}

inline body::BodyModelArrays make_test_body_arrays() {
  body::BodyModelArrays a;
  const auto joints = test_rest_joints();
  const auto offset = at::tensor({0.03f, 0.f, 0.f});
  a.v_template = at::stack({joints - offset, joints + offset}, 1).reshape({48, 3});
  a.shapedirs = at::zeros({48, 3, 10});
  a.shapedirs.select(2, 0).select(1, 1).copy_(a.v_template.select(1, 1) *
                                              0.1f);  // β0 stretches y by 10 %
  a.j_regressor = at::zeros({24, 48});
  a.weights = at::zeros({48, 24});
  for (int i = 0; i < 24; ++i) {
    a.j_regressor[i][2 * i] = 0.5f;
    a.j_regressor[i][2 * i + 1] = 0.5f;
    a.weights[2 * i][i] = 1.f;
    a.weights[2 * i + 1][i] = 1.f;
  }
  a.faces = at::tensor({0, 1, 2, 1, 3, 2}, at::kLong).reshape({2, 3});
  a.rest_joints = joints;
  a.parents = body::smpl_parents();
  // The "+x" vertex of each site's joint.
  a.sensor_sites = {{"left_wrist", 2 * 18 + 1},    {"right_wrist", 2 * 19 + 1},
                    {"left_thigh", 2 * 1 + 1},     {"right_thigh", 2 * 2 + 1},
                    {"left_lower_leg", 2 * 4 + 1}, {"right_lower_leg", 2 * 5 + 1},
                    {"head", 2 * 15 + 1},          {"pelvis", 2 * 0 + 1}};
  a.name = "test-body";
  a.sha256 = "test";
  return a;
}

inline std::shared_ptr<const body::BodyModel> make_test_body() {
  return std::make_shared<const body::BodyModel>(make_test_body_arrays());
}

}  // namespace mp::body::testing
