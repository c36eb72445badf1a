// Tiny evaluation datasets written with io::DatasetWriter (shared by tests/eval and the eval e2e
// test): short sequences of small random joint rotations, a walk along x, random IMU signals.
#pragma once

#include <ATen/ATen.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/rotations.h"
#include "io/dataset_file.h"

namespace mp::eval_testing {

struct TinySequence {
  int64_t frames = 40;
  uint64_t seed = 1;
  bool nan_gt_pose = false;     // one frame of GT pose is NaN
  bool nan_left_wrist = false;  // left-wrist IMU NaN in every frame
};

inline io::SequenceRecord tiny_sequence(const std::string& name, const TinySequence& spec) {
  at::manual_seed(spec.seed);
  const int64_t n = spec.frames;
  io::SequenceRecord r;
  r.name = name;
  r.pose = core::axis_angle_to_matrix(at::randn({n, 24, 3}) * 0.2);
  r.tran = at::zeros({n, 3});
  r.tran.select(1, 0).copy_(at::arange(n, at::kFloat) / 30.f);  // 1 m/s along x
  r.acc = at::randn({n, 5, 3});
  r.ori = core::axis_angle_to_matrix(at::randn({n, 5, 3}));
  r.joints = at::zeros({n, 24, 3});
  r.contact = at::zeros({n, 2}, at::kByte);
  r.present = at::ones({n, 5}, at::kByte);
  r.shape = at::zeros({10});
  if (spec.nan_gt_pose) r.pose[n / 2][3][0][0] = std::numeric_limits<float>::quiet_NaN();
  if (spec.nan_left_wrist) r.acc.select(1, 0).fill_(std::numeric_limits<float>::quiet_NaN());
  return r;
}

inline void write_tiny_dataset(const std::string& path, const std::vector<TinySequence>& sequences,
                               bool has_translation = true) {
  io::DatasetAttributes attributes;
  attributes.source = "synthetic";
  attributes.has_translation = has_translation;
  io::DatasetWriter writer(path, attributes);
  for (size_t i = 0; i < sequences.size(); ++i) {
    auto record = tiny_sequence("seq" + std::to_string(i) + ".npz", sequences[i]);
    if (!has_translation) record.tran.zero_();
    writer.append(record);
  }
  writer.close();
}

}  // namespace mp::eval_testing
