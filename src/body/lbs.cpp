// Linear blend skinning of a vertex subset (method.md §1.8), no pose blendshapes.
#include "body/lbs.h"

#include <ATen/ATen.h>

#include "core/tensor_check.h"

namespace mp::body {

at::Tensor lbs(const KinematicsResult& kinematics, const at::Tensor& rest_joints, const at::Tensor& rest_vertices,
               const at::Tensor& weights) {
  const auto& rot = kinematics.global_rot;  // [N,24,3,3]
  MP_CHECK_SHAPE(rot, {-1, kNumJoints, 3, 3}, "global rotations");
  MP_CHECK_SHAPE(rest_vertices, {-1, 3}, "rest vertices");
  MP_CHECK_SHAPE(weights, {rest_vertices.size(0), kNumJoints}, "skinning weights");
  const auto dtype = rot.scalar_type();
  const auto w = weights.to(dtype);
  // Blend the 24 affine transforms first (K x 12 per frame) and apply once: the same result as
  // Σ_i w_i·(R_i·(v - j_i) + p_i) with far fewer multiplies when K is small.
  const auto translation = kinematics.joints - at::matmul(rot, rest_joints.to(dtype).unsqueeze(-1)).squeeze(-1);
  const auto transforms = at::cat({rot.flatten(2), translation}, 2);        // [N,24,12]
  const auto blended = at::matmul(w, transforms).view({rot.size(0), -1, 12});  // [N,K,12]
  const auto r = blended.narrow(2, 0, 9).view({rot.size(0), -1, 3, 3});
  const auto t = blended.narrow(2, 9, 3);
  return at::matmul(r, rest_vertices.to(dtype).unsqueeze(-1)).squeeze(-1) + t;
}

PosedBody pose_body(const BodyModel& model, const at::Tensor& local_rot, const at::Tensor& betas,
                    const at::Tensor& tran, const std::vector<int64_t>& vertex_ids) {
  const auto shape = rest_shape(model, betas, vertex_ids);
  PosedBody out;
  out.kinematics = forward_kinematics(local_rot, shape.joints, tran, model.parents());
  at::Tensor weights = model.weights();
  if (!vertex_ids.empty()) weights = weights.index_select(0, at::tensor(vertex_ids, at::kLong));
  out.vertices = lbs(out.kinematics, shape.joints, shape.vertices, weights);
  return out;
}

}  // namespace mp::body
