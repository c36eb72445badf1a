// Jitter / penetration / pose-change figures of the physics refinement (see effect_check.h).
#include "physics/effect_check.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/constants.h"
#include "core/error.h"
#include "physics/dynamics.h"
#include "physics/sequence.h"

namespace mp::physics {
namespace {

constexpr double kRadToDeg = 180 / core::kPi;

double mean_angle_deg(const std::vector<Pose>& a, const std::vector<Pose>& b) {
  double sum = 0;
  for (size_t f = 0; f < a.size(); ++f) {
    for (size_t j = 0; j < kNumSmplJoints; ++j) {
      sum += Eigen::AngleAxisd(a[f][j].transpose() * b[f][j]).angle();
    }
  }
  return a.empty() ? 0 : kRadToDeg * sum / static_cast<double>(a.size() * kNumSmplJoints);
}

}  // namespace

MotionQuality measure_motion_quality(const CharacterModel& model, const std::vector<Pose>& poses,
                                     const std::vector<Eigen::Vector3d>& translations, double fps,
                                     double floor_y) {
  MP_CHECK_INPUT(poses.size() == translations.size(),
                 "physics: effect check: one translation per pose expected");
  MP_CHECK_INPUT(model.has_smpl_joints(), "physics: effect check needs a character model");
  CharacterData data(model);
  std::vector<Eigen::Matrix<double, kNumSmplJoints, 3>> positions(poses.size());
  MotionQuality quality;
  for (size_t f = 0; f < poses.size(); ++f) {
    Eigen::VectorXd q = pose_to_q(model, poses[f]);
    q.head<3>() = translations[f];
    forward_kinematics(model, data, q);
    for (int j = 0; j < kNumSmplJoints; ++j) {
      positions[f].row(j) = data.position[static_cast<size_t>(model.joint_body(j))].transpose();
    }
    for (const int foot : {10, 11}) {
      const double depth = std::max(0.0, floor_y - positions[f](foot, 1));
      quality.penetration_mean_m += depth;
      quality.penetration_max_m = std::max(quality.penetration_max_m, depth);
    }
  }
  if (!poses.empty()) quality.penetration_mean_m /= 2.0 * static_cast<double>(poses.size());
  if (poses.size() >= 4) {
    double sum = 0;
    for (size_t t = 0; t + 3 < poses.size(); ++t) {
      const auto jerk =
          positions[t + 3] - 3 * positions[t + 2] + 3 * positions[t + 1] - positions[t];
      sum += jerk.rowwise().norm().sum();
    }
    quality.jitter_mps3 =
        sum * fps * fps * fps / static_cast<double>((poses.size() - 3) * kNumSmplJoints);
  }
  return quality;
}

PhysicsEffect evaluate_physics_effect(const PhysicsOptimizer& optimizer,
                                      const std::vector<PhysicsInput>& frames,
                                      const std::vector<Eigen::Vector3d>& input_translation,
                                      const std::vector<Pose>* reference_pose) {
  MP_CHECK_INPUT(input_translation.size() == frames.size(),
                 "physics: effect check: one translation per frame expected");
  MP_CHECK_INPUT(!reference_pose || reference_pose->size() == frames.size(),
                 "physics: effect check: one reference pose per frame expected");
  PhysicsEffect effect;
  const std::vector<PhysicsOutput> outputs = optimize_sequence(optimizer, frames, &effect.stats);
  std::vector<Pose> before(frames.size()), after(frames.size());
  std::vector<Eigen::Vector3d> before_translation(frames.size()), after_translation(frames.size());
  for (size_t f = 0; f < frames.size(); ++f) {
    before[f] = frames[f].pose;
    before_translation[f] = input_translation[f] - input_translation.front();
    after[f] = outputs[f].pose;
    after_translation[f] = outputs[f].translation;
  }
  const double fps = optimizer.options().fps;
  const double floor_y = optimizer.floor_y();
  effect.before =
      measure_motion_quality(optimizer.model(), before, before_translation, fps, floor_y);
  effect.after = measure_motion_quality(optimizer.model(), after, after_translation, fps, floor_y);
  effect.jitter_change =
      effect.before.jitter_mps3 > 0 ? effect.after.jitter_mps3 / effect.before.jitter_mps3 - 1 : 0;
  effect.pose_change_deg = mean_angle_deg(before, after);
  if (reference_pose) {
    effect.pose_error_before_deg = mean_angle_deg(*reference_pose, before);
    effect.pose_error_after_deg = mean_angle_deg(*reference_pose, after);
  }
  return effect;
}

}  // namespace mp::physics
