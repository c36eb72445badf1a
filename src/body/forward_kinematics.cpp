// Forward kinematics over the SMPL tree, batched over frames (method.md §1.8).
#include "body/forward_kinematics.h"

#include <ATen/ATen.h>

#include <vector>

#include "core/tensor_check.h"

namespace mp::body {

KinematicsResult forward_kinematics(const at::Tensor& local_rot, const at::Tensor& rest_joints,
                                    const at::Tensor& tran, const std::array<int, kNumJoints>& parents) {
  MP_CHECK_SHAPE(local_rot, {-1, kNumJoints, 3, 3}, "local rotations");
  MP_CHECK_SHAPE(rest_joints, {kNumJoints, 3}, "rest joints");
  const auto rest = rest_joints.to(local_rot.scalar_type());
  // Per-joint loop over 24 joints with whole-batch matmuls: the tree is tiny, frames are many.
  std::vector<at::Tensor> rot(kNumJoints), pos(kNumJoints);
  rot[0] = local_rot.select(1, 0);
  pos[0] = rest[0].expand({local_rot.size(0), 3});
  for (int i = 1; i < kNumJoints; ++i) {
    const int p = parents[i];
    const auto bone = (rest[i] - rest[p]);  // [3]
    rot[i] = at::matmul(rot[p], local_rot.select(1, i));
    pos[i] = pos[p] + at::matmul(rot[p], bone);
  }
  KinematicsResult out;
  out.global_rot = at::stack(rot, 1);
  out.joints = at::stack(pos, 1);
  if (tran.defined()) {
    MP_CHECK_SHAPE(tran, {local_rot.size(0), 3}, "translation");
    out.joints = out.joints + tran.to(local_rot.scalar_type()).unsqueeze(1);
  }
  return out;
}

at::Tensor local_to_global(const at::Tensor& local_rot, const std::array<int, kNumJoints>& parents) {
  MP_CHECK_SHAPE(local_rot, {-1, kNumJoints, 3, 3}, "local rotations");
  std::vector<at::Tensor> rot(kNumJoints);
  rot[0] = local_rot.select(1, 0);
  for (int i = 1; i < kNumJoints; ++i) rot[i] = at::matmul(rot[parents[i]], local_rot.select(1, i));
  return at::stack(rot, 1);
}

at::Tensor global_to_local(const at::Tensor& global_rot, const std::array<int, kNumJoints>& parents) {
  MP_CHECK_SHAPE(global_rot, {-1, kNumJoints, 3, 3}, "global rotations");
  std::vector<int64_t> parent_index(kNumJoints);
  for (int i = 0; i < kNumJoints; ++i) parent_index[i] = parents[i] < 0 ? 0 : parents[i];
  const auto parent_rot = global_rot.index_select(1, at::tensor(parent_index, at::kLong));
  auto local = at::matmul(parent_rot.transpose(-1, -2), global_rot);
  local.select(1, 0).copy_(global_rot.select(1, 0));
  return local;
}

}  // namespace mp::body
