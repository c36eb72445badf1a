// Forward kinematics over the SMPL tree, batched over frames (method.md §1.8).
#include "body/forward_kinematics.h"

#include <ATen/ATen.h>

#include <vector>

#include "core/tensor_check.h"

namespace mp::body {

namespace {

// Per-frame FK on contiguous memory for inputs that need no gradient (synthesis, evaluation):
// the tensor path's 46 batched 3×3 matmuls per call cost more than the arithmetic itself.
template <typename T>
void fk_kernel(const T* local, const T* rest, const std::array<int, kNumJoints>& parents, int64_t frames,
               T* global, T* joints) {
  for (int64_t f = 0; f < frames; ++f, local += kNumJoints * 9, global += kNumJoints * 9, joints += kNumJoints * 3) {
    for (int i = 0; i < kNumJoints; ++i) {
      const T* l = local + 9 * i;
      T* g = global + 9 * i;
      T* p = joints + 3 * i;
      const int parent = parents[i];
      if (parent < 0) {
        for (int k = 0; k < 9; ++k) g[k] = l[k];
        for (int k = 0; k < 3; ++k) p[k] = rest[3 * i + k];
        continue;
      }
      const T* gp = global + 9 * parent;
      const T* pp = joints + 3 * parent;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) g[3 * r + c] = gp[3 * r] * l[c] + gp[3 * r + 1] * l[3 + c] + gp[3 * r + 2] * l[6 + c];
      }
      const T b0 = rest[3 * i] - rest[3 * parent], b1 = rest[3 * i + 1] - rest[3 * parent + 1],
              b2 = rest[3 * i + 2] - rest[3 * parent + 2];
      for (int r = 0; r < 3; ++r) p[r] = pp[r] + gp[3 * r] * b0 + gp[3 * r + 1] * b1 + gp[3 * r + 2] * b2;
    }
  }
}

bool use_kernel(const at::Tensor& local_rot, const at::Tensor& rest_joints) {
  return !local_rot.requires_grad() && !rest_joints.requires_grad() && local_rot.device().is_cpu() &&
         (local_rot.scalar_type() == at::kFloat || local_rot.scalar_type() == at::kDouble);
}

}  // namespace

KinematicsResult forward_kinematics(const at::Tensor& local_rot, const at::Tensor& rest_joints,
                                    const at::Tensor& tran, const std::array<int, kNumJoints>& parents) {
  MP_CHECK_SHAPE(local_rot, {-1, kNumJoints, 3, 3}, "local rotations");
  MP_CHECK_SHAPE(rest_joints, {kNumJoints, 3}, "rest joints");
  const auto rest = rest_joints.to(local_rot.scalar_type());
  if (use_kernel(local_rot, rest_joints)) {
    const auto local = local_rot.contiguous();
    const auto rest_c = rest.contiguous();
    KinematicsResult out;
    out.global_rot = at::empty_like(local);
    out.joints = at::empty({local.size(0), kNumJoints, 3}, local.options());
    if (local.scalar_type() == at::kFloat) {
      fk_kernel(local.data_ptr<float>(), rest_c.data_ptr<float>(), parents, local.size(0),
                out.global_rot.data_ptr<float>(), out.joints.data_ptr<float>());
    } else {
      fk_kernel(local.data_ptr<double>(), rest_c.data_ptr<double>(), parents, local.size(0),
                out.global_rot.data_ptr<double>(), out.joints.data_ptr<double>());
    }
    if (tran.defined()) {
      MP_CHECK_SHAPE(tran, {local_rot.size(0), 3}, "translation");
      out.joints += tran.to(local_rot.scalar_type()).unsqueeze(1);
    }
    return out;
  }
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
  if (use_kernel(local_rot, local_rot)) {
    return forward_kinematics(local_rot, at::zeros({kNumJoints, 3}, local_rot.options()), {}, parents).global_rot;
  }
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
