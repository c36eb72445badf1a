// DIP-IMU import (docs/method.md §3.1).
#include "data/import_dip.h"

#include <ATen/ATen.h>

#include "core/rotations.h"

namespace mp::data {

void DipImportOptions::validate() const {
  require_source_and_out("import dip", source_dir, "the DIP_IMU folder with s_01 … s_10",
                         out_prefix);
}

at::Tensor dip_frame_indices(int64_t frames) {
  // Drop 6 frames at each end, keep every second frame (60 -> 30 fps).
  if (frames <= 12) return at::empty({0}, at::kLong);
  return at::arange(6, frames - 6, 2, at::kLong);
}

DipSequence prepare_dip_sequence(const at::Tensor& imu_acc, const at::Tensor& imu_ori,
                                 const at::Tensor& gt) {
  DipSequence out;
  const int64_t n = imu_acc.size(0);
  if (imu_ori.size(0) != n || gt.size(0) != n) {
    out.skip_category = "length mismatch";
    out.skip_reason = "imu_acc has " + std::to_string(n) + " frames, imu_ori " +
                      std::to_string(imu_ori.size(0)) + ", gt " + std::to_string(gt.size(0));
    return out;
  }
  const auto frames = dip_frame_indices(n);
  if (frames.numel() == 0) {
    out.skip_category = "too short";
    out.skip_reason = std::to_string(n) + " frames at 60 Hz; the crop needs more than 12";
    return out;
  }
  const auto sensors =
      at::tensor(std::vector<int64_t>(kDipSensors.begin(), kDipSensors.end()), at::kLong);
  const auto acc = fill_nan_gaps(imu_acc.index_select(1, sensors)).index_select(0, frames);
  const auto ori = fill_nan_gaps(imu_ori.index_select(1, sensors)).index_select(0, frames);
  const auto pose_aa = gt.index_select(0, frames);
  // All 6 selected sensors count, the unused pelvis one included, so the kept sequences are the
  // original's.
  const auto nan_frames =
      acc.isnan().flatten(1).any(1) | ori.isnan().flatten(1).any(1) | pose_aa.isnan().any(1);
  const int64_t bad = nan_frames.sum().item<int64_t>();
  if (bad > 0) {
    out.skip_category = "NaN remaining after filling";
    out.skip_reason = std::to_string(bad) + " of " + std::to_string(frames.numel()) +
                      " kept frames still NaN (gaps longer than 8 frames)";
    return out;
  }
  out.acc = acc;
  out.ori = ori;
  out.pose = core::axis_angle_to_matrix(pose_aa.reshape({-1, body::kNumJoints, 3}));
  return out;
}

namespace {

const char* const kDipKeys = "imu_acc, imu_ori, gt";

// Folders s_01 … s_10 in name order.
std::vector<SubjectPickle> find_dip_files(const std::string& root) {
  return find_subject_pickles(
      root, {"import dip", "s_(\\d+)", "s_01 … s_10",
             "no DIP-IMU subject folders s_01 … s_10; expected the raw download's DIP_IMU "
             "folder (s_01/01.pkl, …)",
             false});
}

}  // namespace

ImportSummary import_dip(const DipImportOptions& options) {
  options.validate();
  ImportRun run("dip");
  const auto files = run.found(find_dip_files(options.source_dir));
  const auto model = run.load_body(options.body_model, "stored joints");
  // DIP sensors 9/10 sit on the thighs, like the pockets: sensor set mobileposer.
  auto& writers =
      run.open_outputs(options.source_dir, run.attributes(false, *model, options.body_model),
                       train_test_outputs(options.out_prefix));
  run.for_each_file(
      options.source_dir, files, [&](const SubjectPickle& file, const ConvertedSource& converted) {
        const auto& npz = converted.npz;
        const auto acc = read_source_array(npz, converted.path, "imu_acc", {-1, 17, 3}, kDipKeys);
        const auto ori =
            read_source_array(npz, converted.path, "imu_ori", {-1, 17, 3, 3}, kDipKeys);
        const auto gt = read_source_array(npz, converted.path, "gt", {-1, 72}, kDipKeys);
        const std::string split = file.subject <= kDipLastTrainSubject ? "train" : "test";
        writers.count_file(split);
        const auto sequence = prepare_dip_sequence(acc, ori, gt);
        if (!sequence.skip_category.empty()) {
          run.summary.skip(file.relative, sequence.skip_category, sequence.skip_reason);
        } else {
          // DIP-IMU has no translation (tran = 0), so the contact labels come from the pose alone:
          // foot motion relative to the root.
          writers.append(split, make_real_record(*model, file.relative,
                                                 sequence.acc.narrow(1, 0, io::kNumSlots),
                                                 sequence.ori.narrow(1, 0, io::kNumSlots),
                                                 sequence.pose, at::Tensor(), 30));
        }
      });
  return run.finish();
}

}  // namespace mp::data
