// IMUPoser dataset import (docs/method.md §3.3, D11; docs/formats.md §5).
#include "data/import_imuposer.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "body/forward_kinematics.h"
#include "core/constants.h"
#include "core/error.h"
#include "core/log.h"
#include "core/rotations.h"
#include "core/tensor_check.h"
#include "data/amass.h"

namespace mp::data {

namespace {

constexpr double kRadToDeg = 180.0 / core::kPi;
constexpr int kHeadJoint = 15;
constexpr int kHeadSlot = 4;

std::string degrees(double rad) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << rad * kRadToDeg << "°";
  return s.str();
}

}  // namespace

ImuFrame parse_imu_frame(const std::string& name) {
  if (name == "auto") return ImuFrame::kAuto;
  if (name == "stored") return ImuFrame::kStored;
  if (name == "rotated") return ImuFrame::kRotated;
  throw Error::bad_input("--imu-frame " + name + ": expected auto, stored or rotated");
}

const char* imu_frame_name(ImuFrame frame) {
  switch (frame) {
    case ImuFrame::kAuto:
      return "auto";
    case ImuFrame::kStored:
      return "stored";
    case ImuFrame::kRotated:
      return "rotated";
  }
  return "?";
}

void ImuPoserImportOptions::validate() const {
  require_source_and_out("import imuposer", source_dir, "the one holding P1 … P10", out_prefix);
  MP_CHECK_INPUT(
      source_fps > 0 && source_fps <= 1000,
      "import imuposer: --source-fps " + std::to_string(source_fps) + ": must be in (0, 1000]");
  MP_CHECK_INPUT(consistency_threshold_deg > 0 && consistency_threshold_deg < 180,
                 "import imuposer: consistency threshold " +
                     std::to_string(consistency_threshold_deg) + " deg: must be in (0, 180)");
}

at::Tensor imuposer_alignment() {
  return at::tensor({-1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0}, at::kDouble).reshape({3, 3});
}

ImuFrameCheck check_imu_frame(const at::Tensor& head_global, const at::Tensor& head_sensor) {
  ImuFrameCheck check;
  check.stored_rad = rotation_dispersion(head_global, head_sensor);
  const auto rm = imuposer_alignment().to(head_sensor.scalar_type());
  check.rotated_rad = rotation_dispersion(head_global, at::matmul(rm, head_sensor));
  return check;
}

ImuFrame choose_imu_frame(const ImuFrameCheck& check, double threshold_rad,
                          const std::string& where) {
  const bool stored = check.stored_rad <= check.rotated_rad;
  const double best = std::min(check.stored_rad, check.rotated_rad);
  if (best > threshold_rad) {
    throw Error::bad_input(
        where + ": IMU frame check: neither hypothesis is consistent (R_headᵀ·R_sensor varies " +
        degrees(check.stored_rad) + " as stored, " + degrees(check.rotated_rad) +
        " rotated by Rm; limit " + degrees(threshold_rad) +
        "); the head device may not be slot 4, or choose --imu-frame stored|rotated");
  }
  return stored ? ImuFrame::kStored : ImuFrame::kRotated;
}

namespace {

const char* const kImuPoserKeys = "imu, pose, trans";

// Folders P1 … P10 in number order.
std::vector<SubjectPickle> find_imuposer_files(const std::string& root) {
  return find_subject_pickles(
      root, {"import imuposer", "P(\\d+)", "P1 … P10",
             "no IMUPoser participant folders P1 … P10; expected the dataset's folder "
             "(P1/'0. startclapping.pkl', …)",
             true});
}

}  // namespace

ImportSummary import_imuposer(const ImuPoserImportOptions& options) {
  options.validate();
  ImportRun run("imuposer");
  ImportSummary& summary = run.summary;
  const auto files = run.found(find_imuposer_files(options.source_dir));
  const auto model = run.load_body(options.body_model, "stored joints");
  const ImuFrame forced = options.compat ? ImuFrame::kStored : options.imu_frame;
  const bool resample = !options.compat && std::abs(options.source_fps - 30) > 1e-9;
  if (options.compat) {
    summary.notes.push_back(
        "compat (D11): IMU as stored, native rate stored as 30 fps without resampling");
  } else {
    summary.notes.push_back("source rate " + std::to_string(options.source_fps).substr(0, 5) +
                            " Hz (--source-fps; 25 Hz is believed, unverified) " +
                            (resample ? "resampled to 30 fps" : "kept"));
  }

  auto& writers =
      run.open_outputs(options.source_dir, run.attributes(true, *model, options.body_model),
                       train_test_outputs(options.out_prefix));

  const auto rm = imuposer_alignment();
  const double threshold_rad = options.consistency_threshold_deg * core::kPi / 180.0;
  int64_t chose_stored = 0, chose_rotated = 0, ambiguous = 0;
  run.for_each_file(
      options.source_dir, files, [&](const SubjectPickle& file, const ConvertedSource& converted) {
        const std::string& source = converted.path;
        const auto imu = read_source_array(converted.npz, source, "imu", {-1, 60}, kImuPoserKeys);
        const auto pose_aa = read_source_array(converted.npz, source, "pose", {}, kImuPoserKeys);
        auto trans = read_source_array(converted.npz, source, "trans", {-1, 3}, kImuPoserKeys);
        // (N,72) and (N,24,3) reshape the same (docs/formats.md §5).
        MP_CHECK_INPUT((pose_aa.dim() == 2 && pose_aa.size(1) == 72) ||
                           (pose_aa.dim() == 3 && pose_aa.size(1) == 24 && pose_aa.size(2) == 3),
                       source + ": pose: expected shape [N,72] or [N,24,3], found " +
                           core::shape_string(pose_aa));
        const std::string split = file.subject <= kImuPoserLastTrainSubject ? "train" : "test";
        writers.count_file(split);
        const int64_t n = imu.size(0);
        if (pose_aa.size(0) != n || trans.size(0) != n) {
          summary.skip(file.relative, "length mismatch",
                       "imu has " + std::to_string(n) + " frames, pose " +
                           std::to_string(pose_aa.size(0)) + ", trans " +
                           std::to_string(trans.size(0)));
          return;
        }
        if (n < 2) {
          summary.skip(file.relative, "too short", std::to_string(n) + " frames");
          return;
        }
        if (!at::isfinite(pose_aa).all().item<bool>() || !at::isfinite(trans).all().item<bool>()) {
          summary.skip(file.relative, "non-finite values", "NaN or infinity in pose or trans");
          return;
        }
        auto acc = imu.narrow(1, 0, 15).reshape({n, io::kNumSlots, 3});
        auto ori = imu.narrow(1, 15, 45).reshape({n, io::kNumSlots, 3, 3});  // row-major per device
        const auto invalid = check_real_imu(acc, ori);
        if (!invalid.empty()) {
          summary.skip(file.relative, "invalid IMU data", invalid);
          return;
        }
        // Pose and translation: z up -> y up by Rm (docs/method.md §3.3); Rm is symmetric, so the
        // original's row-vector product trans·Rm equals Rm·trans.
        auto pose = core::axis_angle_to_matrix(pose_aa.reshape({n, body::kNumJoints, 3}));
        pose.select(1, 0).copy_(at::matmul(rm, pose.select(1, 0)));
        trans = at::matmul(trans, rm.t());

        ImuFrame frame = forced;
        if (frame == ImuFrame::kAuto) {
          // Differs from the original (D11): the IMU frame is established per sequence, not
          // assumed.
          const auto head = body::local_to_global(pose).select(1, kHeadJoint);
          const auto check = check_imu_frame(head, ori.select(1, kHeadSlot));
          frame = choose_imu_frame(check, threshold_rad, source);
          if (std::max(check.stored_rad, check.rotated_rad) <= threshold_rad) ++ambiguous;
          core::log_debug("import imuposer: " + file.relative + ": frame check as stored " +
                          degrees(check.stored_rad) + ", rotated " + degrees(check.rotated_rad));
        }
        if (frame == ImuFrame::kRotated) {
          acc = at::matmul(acc, rm.t());  // a <- Rm·a for row vectors
          ori = at::matmul(rm, ori);
          ++chose_rotated;
        } else {
          ++chose_stored;
        }
        if (resample) {
          // Slerp for joint and sensor rotations, linear for translation and acceleration (D11).
          at::Tensor pose_30, trans_30, ori_30, acc_30;
          resample_sequence(pose, trans, options.source_fps, 30, pose_30, trans_30);
          resample_sequence(ori, acc.reshape({n, 15}), options.source_fps, 30, ori_30, acc_30);
          pose = pose_30;
          trans = trans_30;
          ori = ori_30;
          acc = acc_30.reshape({-1, io::kNumSlots, 3});
        }
        writers.append(split, make_real_record(*model, file.relative, acc, ori, pose, trans, 30));
      });
  summary.notes.push_back(
      "IMU frame (" + std::string(imu_frame_name(forced)) + "): " + std::to_string(chose_stored) +
      " sequences as stored, " + std::to_string(chose_rotated) + " rotated by Rm" +
      (ambiguous ? " (" + std::to_string(ambiguous) +
                       " with both hypotheses consistent: too little head rotation to tell)"
                 : ""));
  return run.finish();
}

}  // namespace mp::data
