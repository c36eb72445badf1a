// The per-frame physics-aware motion optimizer (PIP style, docs/physics.md §4–6, docs/method.md §9
// and D18): PhysicsOptimizer (model + options, constant, shareable) and PhysicsState (q, q̇,
// buffers, counters; one per sequence or live stream). Each frame solves one QP in [q̈; λ] after
// eliminating τ (§8.4) and integrates by semi-implicit Euler. Options: optimizer_options.h; whole
// sequences and streams with the backward passes: sequence.h.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "physics/character_model.h"
#include "physics/dynamics.h"
#include "physics/optimizer_options.h"
#include "physics/qp_solver.h"

namespace mp::physics {

// 24 rotation matrices: SMPL local rotations, joint 0 = global root orientation (docs/method.md
// §1.7).
using Pose = std::array<Eigen::Matrix3d, kNumSmplJoints>;
using JointVelocities = Eigen::Matrix<double, kNumSmplJoints, 3>;

// One frame of network output (docs/physics.md §4.1).
struct PhysicsInput {
  Pose pose;                       // local rotations, root global
  JointVelocities joint_velocity;  // m/s, world axes, global (see physics_joint_velocity)
  Eigen::Vector2d contact_logits;  // left, right foot; sigmoid applied inside
};

struct PhysicsFrameInfo {
  bool first_frame =
      false;  // no state yet: input passed through, translation 0 (docs/physics.md §4.4)
  bool velocity_init = false;   // second frame with initial_velocity_from_input: passed through
  bool passed_through = false;  // non-finite input: passed through unrefined, state reset
  bool qp_fallback = false;  // QP failed or blew up; the inequality-free solution was used (§8.5)
  QpStatus qp_status = QpStatus::kOptimal;
  int qp_iterations = 0;
  int contact_bodies = 0;  // test bodies in contact (4 points each)
  std::array<bool, 2> foot_contact{false, false};
  Eigen::Vector3d contact_force = Eigen::Vector3d::Zero();  // Σλ over all contact points, N, world
};

struct PhysicsOutput {
  Pose pose;                                              // refined local rotations, root global
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // q[0:3], m, relative to the first frame
  PhysicsFrameInfo info;
};

struct PhysicsStats {
  int64_t frames = 0;
  int64_t qp_solves = 0;
  int64_t qp_fallbacks = 0;
  int64_t passed_through = 0;     // non-finite inputs or diverged states
  int64_t max_qp_iterations = 0;  // most active-set changes in one frame
};

class PhysicsOptimizer;

// 16 test bodies × 4 points (docs/physics.md §4.11).
constexpr int kMaxContactPoints = 64;

// The per-stream state: q, q̇ and every buffer of the per-frame problem (docs/physics.md §5), sized
// for the worst case, so frames do not allocate (the QP workspace grows to the largest problem
// once).
class PhysicsState {
 public:
  explicit PhysicsState(const PhysicsOptimizer& optimizer);

  // q = none, q̇ = 0 (docs/physics.md §5); counters are kept.
  void reset();
  // The same state seen in reversed time: q kept, q̇ negated (a backward pass starts from here).
  void reverse_time() { qd_ = -qd_; }
  // Takes `other`'s motion (q, q̇, frames since reset, counters) and keeps this state's own
  // per-frame buffers, which step() rebuilds from the motion every frame: for the next step the
  // same as a copy, without copying those buffers (the streaming smoother does it every frame).
  void continue_from(const PhysicsState& other);
  bool has_state() const { return has_state_; }
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& qd() const { return qd_; }
  const PhysicsStats& stats() const { return stats_; }

  // The last frame's problem, for tests and diagnostics (valid after a frame that solved a QP).
  struct Problem {
    int num_contact_points = 0;
    Eigen::MatrixXd contact_jacobian;  // Jc, (3·nc) × 75 (top rows valid)
    Eigen::VectorXd lambda_weight;     // D diagonal, 3·nc (head valid)
    Eigen::MatrixXd track_jacobian;    // stacked J_j of the linear PD joints, 60 × 75
    Eigen::VectorXd track_target;      // b_j = kp·Δt·v̂ − kd·J·q̇ − J̇q̇, 60
    Eigen::VectorXd angle_target;      // s, 75 (0 on DoFs 0–2)
    // The τ-free QP of §8.4 in z = [q̈; λ] (n = 75 + 3·nc), before condensing: ½zᵀHz + cᵀz with
    // G·z ≤ g (m rows); top-left blocks valid, H symmetric.
    int n = 0, m = 0;
    Eigen::MatrixXd hessian;
    Eigen::VectorXd gradient;
    Eigen::MatrixXd constraint_matrix;
    Eigen::VectorXd constraint_bound;
    Eigen::VectorXd solution;  // z used for the step (n)
    Eigen::VectorXd tau;       // recovered τ = M·q̈ + h − Jcᵀ·λ (75)
  };
  const Problem& problem() const { return problem_; }
  // The solver of the condensed problem; its inequality multipliers belong to problem()'s G rows.
  const QpSolver& solver() const { return solver_; }
  // Kinematics, M and h of the last solved frame.
  const CharacterData& data() const { return data_; }

 private:
  friend class PhysicsOptimizer;
  bool has_state_ = false;
  int64_t frames_since_reset_ = 0;  // frames stepped since the last reset (0: no state)
  Eigen::VectorXd q_, qd_, q_target_;
  CharacterData data_;
  Problem problem_;
  Eigen::MatrixXd point_jacobian_;                     // 3 × 75
  Eigen::MatrixXd tau_rows_;                           // W·[M, −Jcᵀ], 75 × n
  Eigen::MatrixXd coupling_;                           // H_aλ, 75 × 3nc
  std::array<int, kMaxContactPoints> contact_body_{};  // body of each contact point
  Eigen::VectorXd weighted_h_;                         // W·h
  // Condensed QP (frame_qp.cpp): free q̈ DoFs eliminated, the rest kept.
  std::vector<int> free_, kept_;
  Eigen::MatrixXd h_ff_, x_fc_, h_red_, g_red_;
  Eigen::VectorXd c_red_, y_f_, z_kept_;
  QpSolver solver_;
  PhysicsStats stats_;
};

class PhysicsOptimizer {
 public:
  // Validates the options; the model must come from build_character_model.
  PhysicsOptimizer(CharacterModel model, OptimizerOptions options);

  // One frame (docs/physics.md §4): refines `input` given the state and advances the state by Δt.
  // The first frame after construction or reset passes the pose through with translation 0.
  // Non-finite input passes through unrefined with a counted warning and resets the state.
  PhysicsOutput step(PhysicsState& state, const PhysicsInput& input) const;

  const CharacterModel& model() const { return model_; }
  const OptimizerOptions& options() const { return options_; }
  double delta_t() const { return delta_t_; }
  double floor_y() const { return floor_y_; }

 private:
  struct FrameContacts;  // the frame's velocity boxes (frame_qp.cpp)

  // false when the frame's dynamics or solution are not finite (the caller passes it through).
  // Runs the steps below in order; each leaves its results in the state's problem and buffers.
  bool solve_frame(PhysicsState& state, const PhysicsInput& input, PhysicsFrameInfo& info) const;
  // Angle PD targets s and linear PD rows J, b (docs/physics.md §4.8).
  void set_tracking_targets(PhysicsState& state, const PhysicsInput& input) const;
  // Contact points, λ weights and velocity boxes (§4.6, §4.10); sets the problem's n.
  void find_contacts(PhysicsState& state, const PhysicsInput& input, PhysicsFrameInfo& info,
                     FrameContacts& contacts) const;
  // The τ-free cost ½zᵀHz + cᵀz (§8.4), lower triangle of H.
  void assemble_cost(PhysicsState& state) const;
  // Friction pyramids and velocity boxes G·z ≤ g (§4.10); sets the problem's m.
  void assemble_inequalities(PhysicsState& state, const FrameContacts& contacts) const;
  static bool problem_is_finite(const PhysicsState::Problem& problem);
  // Eliminates the unconstrained q̈ DoFs (Schur complement); false if H_FF is not factorisable.
  bool condense(PhysicsState& state) const;
  // The condensed QP, expanded to z, with the inequality-free fallback (§4.12, §8.5); false on a
  // non-convex problem.
  bool solve_condensed(PhysicsState& state, PhysicsFrameInfo& info) const;
  // τ, the contact force and the semi-implicit Euler step (§4.13).
  void integrate(PhysicsState& state, PhysicsFrameInfo& info) const;

  CharacterModel model_;
  OptimizerOptions options_;
  double delta_t_, floor_y_, kp_angular_, kd_angular_, kp_linear_, kd_linear_;
};

// q̂ of docs/physics.md §4.2: [0, 0, 0, Euler-XYZ angles of the 24 rotations in q layout], 75.
Eigen::VectorXd pose_to_q(const CharacterModel& model, const Pose& pose);
// The pose of q (root global, others local) and nothing of q[0:3].
Pose q_to_pose(const CharacterModel& model, const Eigen::VectorXd& q);

// MobilePoser's velocity output v̂ (24×3, world axes, per-frame units divided by vel_scale; non-root
// joints relative to the root) to the global m/s velocities PIP expects (D18(a)): jvel_0 = s·v̂_0,
// jvel_j = s·(v̂_j + v̂_0) with s = vel_scale; with global_joint_velocity = false (compat) s·v̂ as is.
JointVelocities physics_joint_velocity(const JointVelocities& v_hat,
                                       const OptimizerOptions& options);

// SMPL joints tested for floor contact (docs/physics.md §4.6) and those tracked by the linear PD
// (§4.8).
extern const std::array<int, 16> kContactTestJoints;
extern const std::array<int, 20> kLinearTrackedJoints;

}  // namespace mp::physics
