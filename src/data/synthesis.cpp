// IMU synthesis (docs/method.md §2.5–§2.8, §4.2).
#include "data/synthesis.h"

#include <ATen/ATen.h>

#include "body/forward_kinematics.h"
#include "body/lbs.h"
#include "core/tensor_check.h"

namespace mp::data {

at::Tensor synthesize_acceleration(const at::Tensor& positions, double fps, int smooth_n) {
  MP_CHECK_SHAPE(positions, {-1, -1, 3}, "sensor positions");
  MP_CHECK_INPUT(fps > 0, "synthesize_acceleration: fps must be > 0");
  const int64_t n_frames = positions.size(0);
  const double scale = fps * fps;
  auto acc = at::zeros_like(positions);
  if (n_frames >= 3) {
    acc.narrow(0, 1, n_frames - 2)
        .copy_((positions.narrow(0, 0, n_frames - 2) + positions.narrow(0, 2, n_frames - 2) -
                2 * positions.narrow(0, 1, n_frames - 2)) *
               scale);
  }
  const int64_t n = smooth_n;
  if (n > 1 && n_frames > 2 * n) {
    const int64_t count = n_frames - 2 * n;  // t = n .. N-1-n
    acc.narrow(0, n, count)
        .copy_((positions.narrow(0, 0, count) + positions.narrow(0, 2 * n, count) -
                2 * positions.narrow(0, n, count)) *
               (scale / static_cast<double>(n * n)));
  }
  return acc;
}

double contact_threshold_m(double fps) { return 0.008 * 30.0 / fps; }

at::Tensor foot_contact_labels(const at::Tensor& joints, double threshold_m) {
  MP_CHECK_SHAPE(joints, {-1, body::kNumJoints, 3}, "joints");
  const int64_t n = joints.size(0);
  auto contact = at::zeros({n, 2}, at::kByte);
  if (n < 2) return contact;
  const auto feet = joints.index_select(1, at::tensor({10, 11}, at::kLong));  // [N,2,3]
  const auto moved = (feet.narrow(0, 1, n - 1) - feet.narrow(0, 0, n - 1)).norm(2, -1);
  contact.narrow(0, 1, n - 1).copy_(moved < threshold_m);
  return contact;
}

at::Tensor training_joints(const body::BodyModel& model, const at::Tensor& pose) {
  const auto mean_rest = body::rest_shape(model, at::Tensor());
  return body::forward_kinematics(pose, mean_rest.joints, at::Tensor(), model.parents()).joints;
}

at::Tensor lower_foot_contact(const at::Tensor& joints) {
  MP_CHECK_SHAPE(joints, {-1, body::kNumJoints, 3}, "joints");
  const auto left = joints.select(1, 10).select(1, 1), right = joints.select(1, 11).select(1, 1);
  return at::stack({left <= right, right <= left}, 1).to(at::kByte);
}

io::SequenceRecord posed_record(const body::BodyModel& model, const std::string& name,
                                const at::Tensor& pose, const at::Tensor& tran,
                                const at::Tensor& acc, const at::Tensor& ori) {
  MP_CHECK_SHAPE(pose, {-1, body::kNumJoints, 3, 3}, name + ": pose");
  const int64_t frames = pose.size(0);
  MP_CHECK_SHAPE(tran, {frames, 3}, name + ": tran");
  MP_CHECK_SHAPE(acc, {frames, kNumSlots, 3}, name + ": acc");
  MP_CHECK_SHAPE(ori, {frames, kNumSlots, 3, 3}, name + ": ori");
  io::SequenceRecord record;
  record.name = name;
  record.pose = pose;
  record.joints = training_joints(model, pose);
  record.tran = tran;
  record.acc = acc;
  record.ori = ori;
  record.contact = lower_foot_contact(record.joints);
  record.present = at::ones({frames, kNumSlots}, at::kByte);
  record.shape = at::zeros({body::kNumBetas});
  return record;
}

io::SequenceRecord synthesize_sequence(const body::BodyModel& model, const SensorSet& sensors,
                                       const SmplSequence& sequence, const std::string& name) {
  MP_CHECK_SHAPE(sequence.local_rot, {-1, body::kNumJoints, 3, 3}, name + ": pose");
  const auto vertex_ids = sensor_vertices(model, sensors);
  const auto posed =
      body::pose_body(model, sequence.local_rot, sequence.betas, sequence.tran, vertex_ids);
  io::SequenceRecord record;
  record.name = name;
  record.acc = synthesize_acceleration(posed.vertices, sequence.fps);
  record.ori =
      posed.kinematics.global_rot.index_select(1, at::tensor(sensor_joints(sensors), at::kLong));
  record.pose = sequence.local_rot;
  record.tran = sequence.tran;
  record.contact = foot_contact_labels(posed.kinematics.joints, contact_threshold_m(sequence.fps));
  record.joints = training_joints(model, sequence.local_rot);
  record.present = at::ones({sequence.local_rot.size(0), kNumSlots}, at::kByte);
  record.shape = sequence.betas.defined()
                     ? sequence.betas.reshape({-1}).narrow(0, 0, body::kNumBetas)
                     : at::zeros({body::kNumBetas});
  return record;
}

}  // namespace mp::data
