// IMU synthesis from SMPL sequences (docs/method.md §2.5–§2.8): virtual sensor positions by LBS of
// the sensor vertices only, orientations from joint global rotations, the smoothed
// second-difference acceleration, foot-contact labels and the training joints.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>

#include "body/body_model.h"
#include "data/amass.h"
#include "data/sensor_set.h"
#include "io/dataset_file.h"

namespace mp::data {

// Accelerations from positions [N,K,3] m sampled at `fps` (docs/method.md §2.7): a[t] = (P[t-1] +
// P[t+1] - 2P[t])·fps² for 1 ≤ t ≤ N-2, a[0] = a[N-1] = 0; then for n ≤ t ≤ N-1-n
// a[t] = (P[t-n] + P[t+n] - 2P[t])·fps²/n². n = 4 in the method. Returns [N,K,3] m/s².
at::Tensor synthesize_acceleration(const at::Tensor& positions, double fps, int smooth_n = 4);

// Foot contact (docs/method.md §2.8): joints [N,24,3] with shape and translation; contact[t] = 1
// when foot joint 10 (left) / 11 (right) moved less than `threshold_m` since frame t-1; contact[0]
// = 0. Returns [N,2] uint8.
at::Tensor foot_contact_labels(const at::Tensor& joints, double threshold_m = 0.008);

// The contact threshold for a target rate: 0.008 m per 30-fps frame, i.e. 0.24 m/s.
double contact_threshold_m(double fps);

// Training joints (docs/method.md §4.2): FK of local rotations pose [N,24,3,3] on `model`'s mean
// shape, without translation (root at the origin). Returns [N,24,3].
at::Tensor training_joints(const body::BodyModel& model, const at::Tensor& pose);

// Contact of the lower foot: contact[t] = (y of joint 10 <= y of joint 11, y of 11 <= y of 10)
// for joints [N,24,3], both on a tie. Returns [N,2] uint8. Labels for motions generated in code
// (training sets of tests and benchmarks) whose standing foot need not stand still, where the
// method's foot_contact_labels would find no contact.
at::Tensor lower_foot_contact(const at::Tensor& joints);

// A dataset record of a motion generated in code: pose [N,24,3,3] local rotations, tran [N,3],
// acc [N,5,3], ori [N,5,3,3] as given; joints = training_joints, contact = lower_foot_contact of
// them, present = 1, mean shape.
io::SequenceRecord posed_record(const body::BodyModel& model, const std::string& name,
                                const at::Tensor& pose, const at::Tensor& tran,
                                const at::Tensor& acc, const at::Tensor& ori);

// One sequence synthesized into a dataset record (acc/ori of the 5 slots, pose, tran, mean-shape
// root-at-origin joints, contact, present = 1).
io::SequenceRecord synthesize_sequence(const body::BodyModel& model, const SensorSet& sensors,
                                       const SmplSequence& sequence, const std::string& name);

}  // namespace mp::data
