// The per-frame optimizer's state and step (docs/physics.md §4.2–4.4, §4.13, §5): q/pose
// conversions, the first frames, pass-through of bad input, and the call into the frame's QP
// (frame_qp.cpp). Options: optimizer_options.cpp; whole sequences and streams: sequence.cpp.
#include "physics/optimizer.h"

#include <string>
#include <utility>

#include "core/error.h"
#include "core/log.h"
#include "physics/detail/problem_layout.h"
#include "physics/euler.h"

namespace mp::physics {

const std::array<int, 16> kContactTestJoints{1,  2,  3,  4,  5,  6,  9,  16,
                                             17, 15, 18, 19, 22, 23, 10, 11};
const std::array<int, 20> kLinearTrackedJoints{0,  1,  2,  3,  4,  5,  6,  7,  8,  9,
                                               12, 13, 14, 15, 16, 17, 18, 19, 20, 21};

using detail::kMaxInequalities;
using detail::kMaxUnknowns;
using detail::kNv;
using detail::pose_to_q_into;

void detail::pose_to_q_into(const CharacterModel& model, const Pose& pose,
                            Eigen::Ref<Eigen::VectorXd> q) {
  q.head<3>().setZero();
  for (int j = 0; j < kNumSmplJoints; ++j) {
    const Eigen::Vector3d angles = matrix_to_euler_xyz(pose[static_cast<size_t>(j)]);
    for (int a = 0; a < 3; ++a) q[model.joint_first_dof(j) + a] = wrap_angle(angles[a]);
  }
}

JointVelocities physics_joint_velocity(const JointVelocities& v_hat,
                                       const OptimizerOptions& options) {
  JointVelocities out = options.vel_scale * v_hat;
  if (options.global_joint_velocity) {
    // D18(a): MobilePoser's non-root velocities are root-relative; PIP expects global ones.
    for (int j = 1; j < kNumSmplJoints; ++j) out.row(j) += options.vel_scale * v_hat.row(0);
  }
  return out;
}

Eigen::VectorXd pose_to_q(const CharacterModel& model, const Pose& pose) {
  Eigen::VectorXd q(kNv);
  pose_to_q_into(model, pose, q);
  return q;
}

Pose q_to_pose(const CharacterModel& model, const Eigen::VectorXd& q) {
  Pose pose;
  for (int j = 0; j < kNumSmplJoints; ++j) {
    pose[static_cast<size_t>(j)] = euler_xyz_to_matrix(q.segment<3>(model.joint_first_dof(j)));
  }
  return pose;
}

PhysicsState::PhysicsState(const PhysicsOptimizer& optimizer)
    : q_(Eigen::VectorXd::Zero(kNv)),
      qd_(Eigen::VectorXd::Zero(kNv)),
      q_target_(Eigen::VectorXd::Zero(kNv)),
      data_(optimizer.model()),
      point_jacobian_(3, kNv),
      tau_rows_(kNv, kMaxUnknowns),
      coupling_(kNv, 3 * kMaxContactPoints),
      weighted_h_(kNv),
      h_ff_(kNv, kNv),
      x_fc_(kNv, kMaxUnknowns),
      h_red_(kMaxUnknowns, kMaxUnknowns),
      g_red_(kMaxInequalities, kMaxUnknowns),
      c_red_(kMaxUnknowns),
      y_f_(kNv),
      z_kept_(kMaxUnknowns) {
  free_.reserve(kMaxUnknowns);
  kept_.reserve(kMaxUnknowns);
  Problem& p = problem_;
  p.contact_jacobian.setZero(3 * kMaxContactPoints, kNv);
  p.lambda_weight.setZero(3 * kMaxContactPoints);
  p.track_jacobian.setZero(3 * static_cast<int>(kLinearTrackedJoints.size()), kNv);
  p.track_target.setZero(3 * static_cast<int>(kLinearTrackedJoints.size()));
  p.angle_target.setZero(kNv);
  p.hessian.setZero(kMaxUnknowns, kMaxUnknowns);
  p.gradient.setZero(kMaxUnknowns);
  p.constraint_matrix.setZero(kMaxInequalities, kMaxUnknowns);
  p.constraint_bound.setZero(kMaxInequalities);
  p.solution.setZero(kMaxUnknowns);
  p.tau.setZero(kNv);
}

void PhysicsState::continue_from(const PhysicsState& other) {
  has_state_ = other.has_state_;
  frames_since_reset_ = other.frames_since_reset_;
  q_ = other.q_;
  qd_ = other.qd_;
  stats_ = other.stats_;
}

void PhysicsState::reset() {
  has_state_ = false;
  frames_since_reset_ = 0;
  q_.setZero();
  qd_.setZero();
}

PhysicsOptimizer::PhysicsOptimizer(CharacterModel model, OptimizerOptions options)
    : model_(std::move(model)), options_(std::move(options)) {
  options_.validate();
  MP_CHECK_INPUT(model_.has_smpl_joints() && model_.nv() == kNv,
                 "physics: the optimizer needs the 75-DoF character of build_character_model");
  delta_t_ = options_.effective_delta_t();
  floor_y_ = options_.effective_floor_y(model_);
  kp_angular_ = options_.effective_kp_angular();
  kd_angular_ = options_.effective_kd_angular();
  kp_linear_ = options_.effective_kp_linear();
  kd_linear_ = options_.effective_kd_linear();
}

PhysicsOutput PhysicsOptimizer::step(PhysicsState& state, const PhysicsInput& input) const {
  PhysicsOutput out;
  PhysicsStats& stats = state.stats_;
  ++stats.frames;
  bool finite = input.joint_velocity.allFinite() && input.contact_logits.allFinite();
  for (const auto& r : input.pose) finite = finite && r.allFinite();
  auto pass_through = [&](const char* why) {
    out.pose = input.pose;
    out.translation = state.has_state_ && state.q_.head<3>().allFinite()
                          ? Eigen::Vector3d(state.q_.head<3>())
                          : Eigen::Vector3d::Zero();
    out.info.passed_through = true;
    state.reset();
    const int64_t count = ++stats.passed_through;
    // Counted, and rate-limited so that a broken stream cannot flood stderr.
    if (count <= 3 || count % 1000 == 0) {
      core::log_warning("physics: frame " + std::to_string(stats.frames - 1) + ": " + why +
                        "; passed through unrefined and state reset (" + std::to_string(count) +
                        " so far)");
    }
    return out;
  };
  if (!finite) return pass_through("non-finite pose, joint velocity or contact input");

  if (!state.has_state_) {
    // First frame (docs/physics.md §4.4): q ← q̂ (translation 0), q̇ = 0, no QP.
    pose_to_q_into(model_, input.pose, state.q_);
    state.qd_.setZero();
    state.has_state_ = true;
    state.frames_since_reset_ = 1;
    out.pose = input.pose;
    out.info.first_frame = true;
    return out;
  }
  if (options_.initial_velocity_from_input && state.frames_since_reset_ == 1) {
    // Second frame: q̇ from the first two frames instead of 0, so the servo starts moving with the
    // motion. q advances by the wrapped difference and stays continuous.
    pose_to_q_into(model_, input.pose, state.q_target_);
    for (int i = 3; i < kNv; ++i) {
      const double step_rad = wrap_angle(state.q_target_[i] - state.q_[i]);
      state.qd_[i] = step_rad / delta_t_;
      state.q_[i] += step_rad;
    }
    state.qd_.head<3>() = input.joint_velocity.row(0).transpose();
    state.q_.head<3>() += delta_t_ * state.qd_.head<3>();
    state.frames_since_reset_ = 2;
    out.pose = input.pose;
    out.translation = state.q_.head<3>();
    out.info.velocity_init = true;
    return out;
  }
  ++state.frames_since_reset_;
  if (!solve_frame(state, input, out.info) || !state.q_.allFinite() || !state.qd_.allFinite()) {
    return pass_through("the state diverged (non-finite dynamics or solution)");
  }
  out.pose = q_to_pose(model_, state.q_);
  out.translation = state.q_.head<3>();
  return out;
}

}  // namespace mp::physics
