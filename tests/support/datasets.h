// Test support shared by the library tests: small dataset files built in code.
#pragma once

#include <ATen/ATen.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "core/rotations.h"
#include "data/synthesis.h"
#include "io/dataset_file.h"

namespace mp::testing {

// A sequence of given IMU data (acc [T,5,3], ori [T,5,3,3]) and nothing else: identity pose, zero
// translation, joints and contacts, every slot present, mean shape.
inline io::SequenceRecord imu_record(const std::string& name, const at::Tensor& acc,
                                     const at::Tensor& ori) {
  const int64_t frames = acc.size(0);
  io::SequenceRecord r;
  r.name = name;
  r.acc = acc.to(at::kFloat);
  r.ori = ori.to(at::kFloat);
  r.pose = at::eye(3).expand({frames, 24, 3, 3}).contiguous();
  r.tran = at::zeros({frames, 3});
  r.joints = at::zeros({frames, 24, 3});
  r.contact = at::zeros({frames, 2}, at::kByte);
  r.present = at::ones({frames, 5}, at::kByte);
  r.shape = at::zeros({10});
  return r;
}

// imu_record with random IMU data after at::manual_seed(seed): acc ~ 2·N(0, 1) m/s², ori the
// rotations of axis-angles ~ 0.3·N(0, 1) rad.
inline io::SequenceRecord random_imu_record(const std::string& name, int64_t frames,
                                            uint64_t seed) {
  at::manual_seed(seed);
  const auto acc = at::randn({frames, 5, 3}) * 2;
  const auto ori = core::axis_angle_to_matrix(at::randn({frames, 5, 3}) * 0.3);
  return imu_record(name, acc, ori);
}

// A one-sequence dataset file of source "synthetic".
inline void write_dataset(const std::string& path, const io::SequenceRecord& record) {
  io::DatasetAttributes attributes;
  attributes.source = "synthetic";
  io::DatasetWriter writer(path, attributes);
  writer.append(record);
  writer.close();
}

// A waving body for training (the train and distributed e2e tests), on the built-in model: the hips
// swing in antiphase (0.4 rad at 3 rad/s, shifted by `phase` rad), the left shoulder 0.6 rad at
// 2 rad/s, the root turns about y at `turn_rate` rad/s; translation `speed` m/s along x; acc
// sin(t + acc_phase) m/s² in every slot and axis; ori the local rotations of joints 18, 19, 1,
// 2, 15; joints and the lower foot's contact by data::posed_record. t in s at 30 fps.
struct WavingSequence {
  int64_t frames = 40;
  double phase = 0;
  double turn_rate = 0;
  double speed = 0;
  double acc_phase = 0;
};

inline io::SequenceRecord waving_record(const std::string& name, const WavingSequence& spec) {
  const int64_t frames = spec.frames;
  const auto t = at::arange(frames, at::kFloat) / 30.0;
  auto axis_angle = at::zeros({frames, 24, 3});
  axis_angle.select(1, 0).select(1, 1).copy_(spec.turn_rate * t);
  axis_angle.select(1, 1).select(1, 0).copy_(0.4 * at::sin(3 * t + spec.phase));
  axis_angle.select(1, 2).select(1, 0).copy_(-0.4 * at::sin(3 * t + spec.phase));
  axis_angle.select(1, 16).select(1, 2).copy_(0.6 * at::sin(2 * t));
  auto tran = at::zeros({frames, 3});
  tran.select(1, 0).copy_(spec.speed * t);
  const auto acc = at::sin(t + spec.acc_phase).reshape({frames, 1, 1}).expand({frames, 5, 3});
  const auto ori =
      core::axis_angle_to_matrix(axis_angle.index_select(1, at::tensor({18, 19, 1, 2, 15})));
  return data::posed_record(*body::BodyModel::builtin(), name,
                            core::axis_angle_to_matrix(axis_angle), tran, acc.contiguous(), ori);
}

// A dataset file of source "synthetic" made on the built-in body.
inline void write_builtin_dataset(const std::string& path,
                                  const std::vector<io::SequenceRecord>& records) {
  io::DatasetAttributes attributes;
  attributes.source = "synthetic";
  attributes.body_model_sha256 = body::BodyModel::builtin()->sha256();
  io::DatasetWriter writer(path, attributes);
  for (const auto& record : records) writer.append(record);
  writer.close();
}

// Tiny evaluation datasets (tests/eval and the eval, view and pt e2e tests): short sequences of
// small random joint rotations, a walk along x, random IMU signals.
struct TinySequence {
  int64_t frames = 40;
  uint64_t seed = 1;
  bool nan_gt_pose = false;     // one frame of GT pose is NaN
  bool nan_left_wrist = false;  // left-wrist IMU NaN in every frame
};

inline io::SequenceRecord tiny_sequence(const std::string& name, const TinySequence& spec) {
  at::manual_seed(spec.seed);
  const int64_t n = spec.frames;
  const auto pose = core::axis_angle_to_matrix(at::randn({n, 24, 3}) * 0.2);
  const auto acc = at::randn({n, 5, 3});
  io::SequenceRecord r = imu_record(name, acc, core::axis_angle_to_matrix(at::randn({n, 5, 3})));
  r.pose = pose;
  r.tran.select(1, 0).copy_(at::arange(n, at::kFloat) / 30.f);  // 1 m/s along x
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

}  // namespace mp::testing
