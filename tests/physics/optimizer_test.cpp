// Per-frame optimizer (docs/physics.md §4, §9 items 9, 10, 13–15; docs/method.md D18): first frame,
// contacts, the KKT conditions of every frame's QP, agreement with the unreduced formulation,
// standing support, non-finite input, the iteration bound, the backward passes (sequence.h).
// Options: optimizer_options_test.cpp.
#include "physics/optimizer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "core/constants.h"
#include "core/error.h"
#include "physics/physics_fixtures.h"
#include "physics/sequence.h"
#include "physics/synthetic_motion.h"

namespace mp::physics {
namespace {

using testing::test_character;

PhysicsInput rest_input(double logit) {
  PhysicsInput in;
  in.pose.fill(Eigen::Matrix3d::Identity());
  in.joint_velocity.setZero();
  in.contact_logits.setConstant(logit);
  return in;
}

// PIP's per-frame parameters (configs/physics_pip.toml; the defaults before the effect study): the
// velocity rows, the foot pin and the per-frame-equivalent angle stiffness. The tests of PIP's
// structure (contacts carrying a standing body, the velocity servo moving the root, the KKT
// system with the velocity rows) use them; the defaults switch those parts off
// (optimizer_options.h).
OptimizerOptions pip_per_frame() {
  OptimizerOptions o;
  o.coeff_jvel = 1;
  o.foot_prob_pin = 0.85;
  o.foot_prob_clamp = 0.84999;
  o.kp_angular = 600;
  o.coeff_virtual = 0.1;
  o.coeff_jvel_root.reset();        // the root row weighs as the others
  o.offline_backward_pass = false;  // PIP is causal
  o.online_lag_frames = 0;
  return o;
}

SyntheticMotion stepping_motion(int frames = 60) {
  SyntheticMotionOptions options;
  options.kind = SyntheticMotionKind::kStepping;
  options.frames = frames;
  return synthetic_motion(test_character(), options);
}

TEST(PhysicsOptimizer, FirstFramePassesPoseThroughWithZeroTranslation) {
  // docs/physics.md §4.4 / §9 item 13 (PIP's start: q̇ = 0, solving from the second frame).
  OptimizerOptions pip_start;
  pip_start.initial_velocity_from_input = false;
  const PhysicsOptimizer optimizer(test_character(), pip_start);
  PhysicsState state(optimizer);
  const SyntheticMotion motion = stepping_motion(4);
  const PhysicsOutput out = optimizer.step(state, motion.input[0]);
  EXPECT_TRUE(out.info.first_frame);
  EXPECT_EQ(out.translation, Eigen::Vector3d::Zero());
  for (size_t j = 0; j < kNumSmplJoints; ++j) EXPECT_EQ(out.pose[j], motion.input[0].pose[j]);
  EXPECT_EQ(state.stats().qp_solves, 0);
  ASSERT_TRUE(state.has_state());
  EXPECT_EQ(state.q().head<3>(), Eigen::Vector3d::Zero());
  EXPECT_EQ(state.qd(), Eigen::VectorXd::Zero(75));
  const PhysicsOutput second = optimizer.step(state, motion.input[1]);
  EXPECT_FALSE(second.info.first_frame);
  EXPECT_EQ(state.stats().qp_solves, 1);
}

TEST(PhysicsJointVelocity, AddsRootVelocityUnlessCompat) {
  // D18(a): jvel_0 = 2·v̂_0, jvel_j = 2·(v̂_j + v̂_0); compat: 2·v̂.
  JointVelocities v = JointVelocities::Zero();
  v.row(0) << 0.5, 0, -0.25;
  v.row(7) << 0.1, 0.2, 0.3;
  const JointVelocities fixed = physics_joint_velocity(v, OptimizerOptions());
  EXPECT_EQ(fixed.row(0), Eigen::RowVector3d(1, 0, -0.5));
  EXPECT_LT((fixed.row(7) - Eigen::RowVector3d(1.2, 0.4, 0.1)).norm(), 1e-15);
  EXPECT_EQ(fixed.row(3), Eigen::RowVector3d(1, 0, -0.5));
  const JointVelocities compat = physics_joint_velocity(v, OptimizerOptions::pip_compat());
  EXPECT_LT((compat.row(7) - Eigen::RowVector3d(0.2, 0.4, 0.6)).norm(), 1e-15);
  EXPECT_EQ(compat.row(3), Eigen::RowVector3d::Zero());
}

TEST(PoseToQ, RoundTripsThroughEulerAngles) {
  const SyntheticMotion motion = stepping_motion(4);
  const Pose& pose = motion.input[2].pose;
  const Pose back = q_to_pose(test_character(), pose_to_q(test_character(), pose));
  for (size_t j = 0; j < kNumSmplJoints; ++j) {
    EXPECT_LT((back[j] - pose[j]).norm(), 1e-12) << "joint " << j;
  }
  EXPECT_EQ(pose_to_q(test_character(), pose).head<3>(), Eigen::Vector3d::Zero());
}

// Stationarity of the τ-free QP (H·z + c + Gᵀμ = 0), primal feasibility, μ ≥ 0 and complementarity.
void expect_frame_kkt(const PhysicsState& state, int frame) {
  const auto& p = state.problem();
  const Eigen::MatrixXd h = p.hessian.topLeftCorner(p.n, p.n);
  const Eigen::VectorXd z = p.solution.head(p.n);
  const Eigen::MatrixXd g = p.constraint_matrix.topLeftCorner(p.m, p.n);
  const Eigen::VectorXd b = p.constraint_bound.head(p.m);
  const Eigen::VectorXd mu = state.solver().multipliers_in();
  ASSERT_EQ(mu.size(), p.m);
  const Eigen::VectorXd stationarity = h * z + p.gradient.head(p.n) + g.transpose() * mu;
  const double scale =
      1 + (h * z).cwiseAbs().maxCoeff() + p.gradient.head(p.n).cwiseAbs().maxCoeff();
  EXPECT_LT(stationarity.cwiseAbs().maxCoeff(), 1e-9 * scale) << "frame " << frame;
  for (int i = 0; i < p.m; ++i) {
    const double slack = g.row(i).dot(z) - b[i];
    EXPECT_LT(slack, 1e-8 * (1 + z.cwiseAbs().maxCoeff())) << "frame " << frame << " row " << i;
    EXPECT_GE(mu[i], 0) << "frame " << frame << " row " << i;
    EXPECT_LT(std::abs(mu[i] * slack), 1e-8 * scale) << "frame " << frame << " row " << i;
  }
}

TEST(PhysicsOptimizer, EveryFrameQpSatisfiesKkt) {
  // docs/physics.md §9 item 9, over a stepping motion with changing contacts.
  const PhysicsOptimizer optimizer(test_character(), OptimizerOptions());
  PhysicsState state(optimizer);
  const SyntheticMotion motion = stepping_motion(45);
  std::array<int, 3> feet_in_contact{0, 0, 0};
  for (size_t f = 0; f < motion.input.size(); ++f) {
    const PhysicsOutput out = optimizer.step(state, motion.input[f]);
    if (f == 0) continue;
    ASSERT_EQ(out.info.qp_status, QpStatus::kOptimal) << "frame " << f;
    ASSERT_FALSE(out.info.qp_fallback) << "frame " << f;
    ++feet_in_contact[static_cast<size_t>(out.info.foot_contact[0] + out.info.foot_contact[1])];
    expect_frame_kkt(state, static_cast<int>(f));
  }
  EXPECT_GT(feet_in_contact[1], 0);  // single support happened
  EXPECT_GT(feet_in_contact[2], 0);  // and double support
}

TEST(PhysicsOptimizer, ReducedAndUnreducedFormulationsAgree) {
  // docs/physics.md §9 item 10: the QP in x = [q̈, λ, τ] with the equation of motion as 75
  // equalities (§4.7–4.10) has the same q̈ and λ; the recovered τ satisfies M·q̈ + h = τ + Jcᵀ·λ. The
  // root's row with its own weight, as by default.
  OptimizerOptions options = pip_per_frame();
  options.coeff_jvel_root = 3;
  const PhysicsOptimizer optimizer(test_character(), options);
  PhysicsState state(optimizer);
  const SyntheticMotion motion = stepping_motion(12);
  for (size_t f = 0; f < motion.input.size(); ++f) optimizer.step(state, motion.input[f]);
  const auto& p = state.problem();
  const int nc3 = 3 * p.num_contact_points;
  ASSERT_GT(nc3, 0);
  const int nv = 75, n = nv + nc3 + nv;
  const OptimizerOptions& o = optimizer.options();
  const Eigen::MatrixXd& mass = state.data().mass_matrix;
  const Eigen::VectorXd& h = state.data().nonlinear_effects;
  const Eigen::MatrixXd jc = p.contact_jacobian.topRows(nc3);
  // ½‖A·x − b‖² from its blocks: angle rows (DoFs 3–74), linear rows (the root's 3 with weight
  // coeff_jvel_root, the others coeff_jvel), D·λ, W·τ.
  Eigen::MatrixXd hess = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd w2 =
      Eigen::VectorXd::Constant(p.track_jacobian.rows(), o.coeff_jvel * o.coeff_jvel);
  w2.head<3>().setConstant(o.effective_coeff_jvel_root() * o.effective_coeff_jvel_root());
  hess.topLeftCorner(nv, nv) = p.track_jacobian.transpose() * w2.asDiagonal() * p.track_jacobian;
  hess.diagonal().segment(3, nv - 3).array() += 1;
  grad.head(nv) = -p.track_jacobian.transpose() * w2.asDiagonal() * p.track_target;
  grad.segment(3, nv - 3) -= p.angle_target.tail(nv - 3);
  hess.diagonal().segment(nv, nc3) = p.lambda_weight.head(nc3).cwiseAbs2();
  for (int i = 0; i < nv; ++i) {
    const double wt = i < 6 ? o.coeff_virtual : o.coeff_tau;
    hess(nv + nc3 + i, nv + nc3 + i) = wt * wt;
  }
  Eigen::MatrixXd a_eq(nv, n);
  a_eq << mass, -jc.transpose(), -Eigen::MatrixXd::Identity(nv, nv);
  const Eigen::VectorXd b_eq = -h;
  Eigen::MatrixXd a_in = Eigen::MatrixXd::Zero(p.m, n);
  a_in.leftCols(nv + nc3) = p.constraint_matrix.topLeftCorner(p.m, nv + nc3);
  QpSolver solver;
  ASSERT_EQ(solver.solve(hess, grad, a_eq, b_eq, a_in, p.constraint_bound.head(p.m)),
            QpStatus::kOptimal);
  const Eigen::VectorXd reduced = p.solution.head(nv + nc3);
  const Eigen::VectorXd full = solver.x().head(nv + nc3);
  EXPECT_LT((reduced - full).cwiseAbs().maxCoeff(), 1e-6 * (1 + reduced.cwiseAbs().maxCoeff()));
  const Eigen::VectorXd eom =
      mass * reduced.head(nv) + h - p.tau - jc.transpose() * reduced.tail(nc3);
  EXPECT_LT(eom.cwiseAbs().maxCoeff(), 1e-12 * (1 + h.cwiseAbs().maxCoeff()));
  EXPECT_LT((solver.x().tail(nv) - p.tau).cwiseAbs().maxCoeff(),
            1e-6 * (1 + p.tau.cwiseAbs().maxCoeff()));
}

// One second (30 frames) of the rest pose at the floor, both feet in contact; the last frame.
PhysicsOutput stand_still(const OptimizerOptions& options) {
  const PhysicsOptimizer optimizer(test_character(), options);
  PhysicsState state(optimizer);
  const PhysicsInput in = rest_input(8);
  PhysicsOutput out;
  for (int f = 0; f < 30; ++f) out = optimizer.step(state, in);
  EXPECT_TRUE(out.info.foot_contact[0] && out.info.foot_contact[1]);
  return out;
}

TEST(PhysicsOptimizer, StaticStandingIsCarriedByFootContacts) {
  // docs/physics.md §9 item 14: rest pose at the floor, zero velocities, contact probabilities ≈ 1.
  // The residual root force shares the weight by cost: 8 points at the floor cost (10·0.005)²/8 per
  // N² of their total, the root 0.1², so 32/33 ≈ 0.97 of m·g goes to the contacts (measured: 0.965
  // after 1 s). The soft formulation has no exact equilibrium: with the made-up skeleton's COM near
  // the back edge of the support squares the body leans back slowly (after 1 s: 0.36° root tilt,
  // 8 mm of root travel, 16 N of friction); the tolerances below are what "close" means here.
  const PhysicsOutput out = stand_still(pip_per_frame());
  const double weight = 9.81 * test_character().total_mass();
  EXPECT_EQ(out.info.contact_bodies, 2);
  EXPECT_GT(out.info.contact_force.y(), 0.94 * weight);
  EXPECT_LT(out.info.contact_force.y(), 0.99 * weight);
  EXPECT_LT(std::hypot(out.info.contact_force.x(), out.info.contact_force.z()), 0.06 * weight);
  for (size_t j = 0; j < kNumSmplJoints; ++j) {
    EXPECT_LT(Eigen::AngleAxisd(out.pose[j]).angle(), 0.01) << "joint " << j;
  }
  EXPECT_LT(out.translation.norm(), 0.02);
}

TEST(PhysicsOptimizer, DefaultResidualWeightSharesTheWeightWithTheContacts) {
  // With the default root residual weight 0.01 (optimizer_options.h) the same cost split gives the
  // contacts 0.01² / (0.01² + (10·0.005)²/8) ≈ 0.24 of m·g; the rest is the residual, which is what
  // lets the refinement follow a network's root motion without bending the joints to explain it.
  const PhysicsOutput out = stand_still(OptimizerOptions());
  const double weight = 9.81 * test_character().total_mass();
  EXPECT_GT(out.info.contact_force.y(), 0.18 * weight);
  EXPECT_LT(out.info.contact_force.y(), 0.30 * weight);
  for (size_t j = 0; j < kNumSmplJoints; ++j) {
    EXPECT_LT(Eigen::AngleAxisd(out.pose[j]).angle(), 0.01) << "joint " << j;
  }
}

TEST(PhysicsOptimizer, DetectsContactsOfBodiesBelowTheFloor) {
  // With the floor raised to 0.05 below the root, the hips (−0.09) and everything below are in
  // contact; knees, hips and the non-foot boxes join the problem (docs/physics.md §4.6, §4.10).
  OptimizerOptions o;
  o.floor_y = -0.05;
  const PhysicsOptimizer optimizer(test_character(), o);
  PhysicsState state(optimizer);
  optimizer.step(state, rest_input(-8));
  const PhysicsOutput out = optimizer.step(state, rest_input(-8));
  // Below y = −0.05: hips 1, 2, knees 4, 5, feet 10, 11 (ankles are not tested).
  EXPECT_EQ(out.info.contact_bodies, 6);
  EXPECT_EQ(state.problem().num_contact_points, 24);
  EXPECT_EQ(state.problem().m, 4 * 24 + 6 * 6);
  EXPECT_EQ(out.info.qp_status, QpStatus::kOptimal);
  expect_frame_kkt(state, 1);
}

TEST(PhysicsOptimizer, FootWithinMarginNeedsContactProbability) {
  // Feet 1 cm above the floor: in contact only with p > 0.5 (docs/physics.md §4.6).
  OptimizerOptions o;
  o.floor_y = -0.94;
  const PhysicsOptimizer optimizer(test_character(), o);
  for (const double logit : {2.0, -2.0}) {
    PhysicsState state(optimizer);
    optimizer.step(state, rest_input(logit));
    const PhysicsOutput out = optimizer.step(state, rest_input(logit));
    EXPECT_EQ(out.info.contact_bodies, logit > 0 ? 2 : 0) << "logit " << logit;
  }
  // The threshold is an option: p = sigmoid(2) = 0.88 is not enough for 0.9.
  o.foot_contact_probability = 0.9;
  const PhysicsOptimizer strict(test_character(), o);
  PhysicsState state(strict);
  strict.step(state, rest_input(2.0));
  EXPECT_EQ(strict.step(state, rest_input(2.0)).info.contact_bodies, 0);
  EXPECT_EQ(strict.step(state, rest_input(3.0)).info.contact_bodies, 2);  // p = 0.95
}

TEST(PhysicsOptimizer, InitialVelocityFromInputStartsWithTheMotion) {
  // Left elbow (joint 18) turning about z at 1.5 rad/s from frame 0 and the root moving at
  // 0.6 m/s in x. PIP's start (q̇ = 0) lags on the first solved frames; with the option the second
  // frame passes through with q̇ = (q̂_1 − q̂_0)/Δt and the root velocity, so the servo starts one
  // frame later from no lag. (With kd·Δt = 1 the angle servo forgets q̇ in one step, so both
  // converge to the same ramp lag; the pure-PD estimate of frames 2–5 is 0.088 vs 0.096 rad.)
  auto input_at = [](int t) {
    PhysicsInput in = rest_input(-8);
    in.pose[18] = Eigen::AngleAxisd(1.5 * t / 30.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    in.joint_velocity.col(0).setConstant(0.6);
    return in;
  };
  double lag[2] = {0, 0};
  for (const bool init : {false, true}) {
    OptimizerOptions o;
    o.floor_y = -5;  // no contacts
    o.initial_velocity_from_input = init;
    const PhysicsOptimizer optimizer(test_character(), o);
    PhysicsState state(optimizer);
    optimizer.step(state, input_at(0));
    const PhysicsOutput second = optimizer.step(state, input_at(1));
    EXPECT_EQ(second.info.velocity_init, init);
    EXPECT_EQ(state.stats().qp_solves, init ? 0 : 1);
    if (init) {
      const int dof = optimizer.model().joint_first_dof(18) + 2;
      EXPECT_NEAR(state.qd()[dof], 1.5, 1e-9);
      EXPECT_NEAR(state.qd()[0], 0.6, 1e-12);
      EXPECT_NEAR(second.translation.x(), 0.6 / 30, 1e-12);
      for (size_t j = 0; j < kNumSmplJoints; ++j) EXPECT_EQ(second.pose[j], input_at(1).pose[j]);
    }
    for (int t = 2; t < 6; ++t) {
      const PhysicsOutput out = optimizer.step(state, input_at(t));
      lag[init ? 1 : 0] +=
          Eigen::AngleAxisd(out.pose[18].transpose() * input_at(t).pose[18]).angle();
    }
    // A reset starts over: the next frame is a first frame again.
    state.reset();
    EXPECT_TRUE(optimizer.step(state, input_at(0)).info.first_frame);
  }
  EXPECT_LT(lag[1], lag[0]) << lag[0] << " vs " << lag[1];
}

TEST(PhysicsOptimizer, StaysStrictlyConvexAtRootGimbalLock) {
  // Root pitched by π/2 about y (root Euler b = π/2, where M is singular, see dynamics_test): the
  // angle rows keep the QP strictly convex (docs/physics.md §6.1), so frames stay optimal and
  // finite.
  const PhysicsOptimizer optimizer(test_character(), OptimizerOptions());
  PhysicsState state(optimizer);
  PhysicsInput in = rest_input(-8);
  in.pose[0] = Eigen::AngleAxisd(core::kPi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (int f = 0; f < 5; ++f) {
    const PhysicsOutput out = optimizer.step(state, in);
    EXPECT_FALSE(out.info.passed_through);
    EXPECT_FALSE(out.info.qp_fallback);
    EXPECT_LT((out.pose[0] - in.pose[0]).norm(), 1e-2) << "frame " << f;
  }
  expect_frame_kkt(state, 4);
}

TEST(PhysicsOptimizer, NonFiniteInputPassesThroughAndResets) {
  const PhysicsOptimizer optimizer(test_character(), OptimizerOptions());
  PhysicsState state(optimizer);
  const SyntheticMotion motion = stepping_motion(8);
  for (int f = 0; f < 4; ++f) optimizer.step(state, motion.input[static_cast<size_t>(f)]);
  PhysicsInput bad = motion.input[4];
  bad.pose[5](1, 2) = std::numeric_limits<double>::quiet_NaN();
  const PhysicsOutput out = optimizer.step(state, bad);
  EXPECT_TRUE(out.info.passed_through);
  EXPECT_EQ(out.pose[3], bad.pose[3]);
  EXPECT_TRUE(std::isnan(out.pose[5](1, 2)));
  EXPECT_TRUE(out.translation.allFinite());
  EXPECT_FALSE(state.has_state());
  EXPECT_EQ(state.stats().passed_through, 1);
  // The next good frame starts over; then NaN velocities do the same.
  EXPECT_TRUE(optimizer.step(state, motion.input[5]).info.first_frame);
  bad = motion.input[6];
  bad.joint_velocity(3, 0) = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(optimizer.step(state, bad).info.passed_through);
  EXPECT_EQ(state.stats().passed_through, 2);
  EXPECT_EQ(state.stats().frames, 7);
}

TEST(PhysicsOptimizer, IterationLimitFallsBackAndStaysFinite) {
  // One active-set change per frame cannot finish a contact frame: the solver stops, the frame uses
  // the inequality-free solution (docs/physics.md §8.5) and the count goes up.
  OptimizerOptions o;
  o.max_qp_iterations = 1;
  const PhysicsOptimizer optimizer(test_character(), o);
  PhysicsState state(optimizer);
  const SyntheticMotion motion = stepping_motion(10);
  for (const auto& in : motion.input) {
    const PhysicsOutput out = optimizer.step(state, in);
    EXPECT_LE(out.info.qp_iterations, 1);
    EXPECT_TRUE(out.translation.allFinite());
  }
  EXPECT_GT(state.stats().qp_fallbacks, 0);
  EXPECT_EQ(state.stats().max_qp_iterations, 1);
}

TEST(PhysicsOptimizer, LiteralPipGainsAt30FpsDivergeWhereScaledOnesSettle) {
  // Why the defaults scale PIP's gains with Δt (optimizer_options.h): the hand DoFs are driven by
  // the angle PD alone. A 0.2-rad step of the left-hand target settles with the scaled gains
  // (per-frame eigenvalues 0 and 2/3 with the default stiffness, 0 and 1/3 with PIP's per-frame
  // one) but grows with kp 2400, kd 60 at Δt = 1/30 (eigenvalue −3). Error of the last of 20 frames
  // (0.2·(2/3)^20 = 6e-5) and the worst one; a frame the optimizer had to pass through (diverged
  // state) counts as infinite.
  auto errors = [](const OptimizerOptions& o) {
    const PhysicsOptimizer optimizer(test_character(), o);
    PhysicsState state(optimizer);
    PhysicsInput in = rest_input(8);
    optimizer.step(state, in);
    in.pose[22] = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix();
    double last = 0, worst = 0;
    for (int f = 0; f < 20; ++f) {
      const PhysicsOutput out = optimizer.step(state, in);
      last = out.info.passed_through
                 ? std::numeric_limits<double>::infinity()
                 : Eigen::AngleAxisd(out.pose[22].transpose() * in.pose[22]).angle();
      worst = std::max(worst, last);
    }
    return std::pair{last, worst};
  };
  auto final_error = [&](const OptimizerOptions& o) { return errors(o).first; };
  EXPECT_LT(final_error(OptimizerOptions()), 1e-3);
  EXPECT_LT(final_error(pip_per_frame()), 1e-3);
  OptimizerOptions literal;
  literal.kp_angular = 2400;
  literal.kd_angular = 60;
  literal.kd_linear = 60;  // kp_linear follows: 1800 (D18(b) as written)
  EXPECT_GT(errors(literal).second, 0.2);
}

TEST(PhysicsState, ResetForgetsStateButKeepsCounters) {
  const PhysicsOptimizer optimizer(test_character(), OptimizerOptions());
  PhysicsState state(optimizer);
  const SyntheticMotion motion = stepping_motion(5);
  for (const auto& in : motion.input) optimizer.step(state, in);
  EXPECT_NE(state.qd().norm(), 0);
  state.reset();
  EXPECT_FALSE(state.has_state());
  EXPECT_EQ(state.qd().norm(), 0);
  EXPECT_EQ(state.stats().frames, 5);
  EXPECT_TRUE(optimizer.step(state, motion.input[0]).info.first_frame);
}

TEST(PhysicsState, ReverseTimeNegatesVelocityAndKeepsConfiguration) {
  const PhysicsOptimizer optimizer(test_character(), OptimizerOptions());
  PhysicsState state(optimizer);
  for (const auto& in : stepping_motion(6).input) optimizer.step(state, in);
  PhysicsState reversed = state;
  reversed.reverse_time();
  EXPECT_EQ(reversed.q(), state.q());
  EXPECT_EQ(reversed.qd(), -state.qd());
  EXPECT_GT(state.qd().norm(), 0);
  EXPECT_TRUE(reversed.has_state());
}

TEST(PhysicsState, ContinueFromStepsAsACopyWould) {
  // The streaming smoother reuses one state's buffers: taking another state's motion must give
  // the same next frames as a copy of it, whatever that state held before.
  const PhysicsOptimizer optimizer(test_character(), OptimizerOptions());
  const SyntheticMotion motion = stepping_motion(12);
  PhysicsState source(optimizer), reused(optimizer);
  for (size_t f = 0; f < 6; ++f) optimizer.step(source, motion.input[f]);
  for (size_t f = 6; f < 12; ++f) optimizer.step(reused, motion.input[f]);  // other contents
  PhysicsState copy = source;
  reused.continue_from(source);
  EXPECT_EQ(reused.stats().frames, 6);
  for (size_t f = 6; f < 12; ++f) {
    const PhysicsOutput a = optimizer.step(copy, motion.input[f]);
    const PhysicsOutput b = optimizer.step(reused, motion.input[f]);
    EXPECT_EQ(a.translation, b.translation) << "frame " << f;
    for (size_t j = 0; j < kNumSmplJoints; ++j) EXPECT_EQ(a.pose[j], b.pose[j]) << "frame " << f;
  }
  EXPECT_EQ(copy.qd(), reused.qd());
}

// 40 frames of the rest pose with the root velocity 1 m/s along +z and every other joint at 1 m/s
// along +x (velocities no pose can have: the rows that track them have to bend the body), feet far
// above the floor. Returns the root's z advance over the last frame and the largest joint-angle
// deviation from the target pose.
std::pair<double, double> track_root_velocity(double coeff_jvel, std::optional<double> root_w) {
  OptimizerOptions o;
  o.floor_y = -5;
  o.coeff_jvel = coeff_jvel;
  o.coeff_jvel_root = root_w;
  const PhysicsOptimizer optimizer(test_character(), o);
  std::vector<PhysicsInput> frames(40, rest_input(-8));
  for (auto& f : frames) {
    f.joint_velocity.rowwise() = Eigen::RowVector3d(1, 0, 0);
    f.joint_velocity.row(0) = Eigen::RowVector3d(0, 0, 1);
  }
  const auto out = optimize_sequence(optimizer, frames);
  double deviation = 0;
  for (const auto& frame : out) {
    for (size_t j = 0; j < kNumSmplJoints; ++j) {
      deviation = std::max(deviation, Eigen::AngleAxisd(frame.pose[j]).angle());
    }
  }
  return {out[39].translation.z() - out[38].translation.z(), deviation};
}

TEST(PhysicsOptimizer, RootVelocityRowMovesTheRootWithoutBendingThePose) {
  // Default: the joint rows off, the root's on (coeff_jvel_root = 2): the translation follows the
  // root velocity (1 m/s → Δt per frame) and the pose stays the target.
  const auto [root_step, root_bend] = track_root_velocity(0, 2);
  EXPECT_NEAR(root_step, 1.0 / 30, 2e-3);
  EXPECT_LT(root_bend, 1e-3);
  // Without it nothing drives the root along z.
  const double free_step = track_root_velocity(0, 0).first;
  EXPECT_LT(std::abs(free_step), 0.1 / 30);
  // Every row (PIP: empty = coeff_jvel for the root too): the impossible joint velocities bend
  // the body.
  const double all_bend = track_root_velocity(1, std::nullopt).second;
  EXPECT_GT(all_bend, 20 * root_bend);
  EXPECT_GT(all_bend, 1e-2);
}

TEST(OptimizeSequence, BackwardPassRunsOnACopyAndStartsAtTheHorizontalOrigin) {
  const SyntheticMotion motion = stepping_motion(30);
  OptimizerOptions causal_options;
  causal_options.offline_backward_pass = false;
  const PhysicsOptimizer causal(test_character(), causal_options);
  const PhysicsOptimizer two_pass(test_character(), OptimizerOptions());
  PhysicsState causal_state(causal), state(two_pass);
  const auto one = optimize_sequence(causal, causal_state, motion.input);
  PhysicsStats stats;
  const auto two = optimize_sequence(two_pass, state, motion.input, &stats);
  ASSERT_EQ(two.size(), motion.input.size());
  // The caller's state is the causal pass's end; the stats count 30 + 29 steps.
  EXPECT_EQ(state.q(), causal_state.q());
  EXPECT_EQ(state.stats().frames, 30);
  EXPECT_EQ(stats.frames, 59);
  // The last frame is the causal one (its translation shifted horizontally only); the others
  // changed.
  for (size_t j = 0; j < kNumSmplJoints; ++j) EXPECT_EQ(two.back().pose[j], one.back().pose[j]);
  EXPECT_EQ(two.back().translation.y(), one.back().translation.y());
  EXPECT_GT((two[10].translation - one[10].translation).norm() +
                Eigen::AngleAxisd(two[10].pose[1].transpose() * one[10].pose[1]).angle(),
            1e-6);
  EXPECT_EQ(two.front().translation.x(), 0);
  EXPECT_EQ(two.front().translation.z(), 0);
}

TEST(FixedLagSmoother, IsTheOfflineBackwardPassOverItsLastFrames) {
  // With lag L = T − 1, the last of T calls runs the backward pass over the whole sequence, the
  // same as optimize_sequence: frame 0's pose is the offline one (its translation before the
  // offline horizontal shift). The first L calls emit nothing; lag 0 is the causal step.
  const SyntheticMotion motion = stepping_motion(10);
  OptimizerOptions o;
  o.online_lag_frames = 9;
  const PhysicsOptimizer optimizer(test_character(), o);
  FixedLagSmoother smoother(optimizer);
  EXPECT_EQ(smoother.lag(), 9);
  std::optional<PhysicsOutput> emitted;
  for (size_t f = 0; f < 10; ++f) {
    emitted = smoother.step(motion.input[f]);
    EXPECT_EQ(emitted.has_value(), f == 9) << "call " << f;
  }
  ASSERT_TRUE(emitted.has_value());
  const auto offline = optimize_sequence(optimizer, motion.input);
  for (size_t j = 0; j < kNumSmplJoints; ++j) EXPECT_EQ(emitted->pose[j], offline[0].pose[j]);
  EXPECT_EQ(emitted->translation.y(), offline[0].translation.y());
  // A reset starts over: nothing is emitted for another L calls.
  smoother.reset();
  EXPECT_FALSE(smoother.step(motion.input[0]).has_value());

  OptimizerOptions causal_options;
  causal_options.online_lag_frames = 0;
  const PhysicsOptimizer causal(test_character(), causal_options);
  FixedLagSmoother at_once(causal);
  PhysicsState state(causal);
  for (size_t f = 0; f < 10; ++f) {
    const auto a = at_once.step(motion.input[f]);
    ASSERT_TRUE(a.has_value());
    const PhysicsOutput b = causal.step(state, motion.input[f]);
    EXPECT_EQ(a->translation, b.translation) << "frame " << f;
  }
}

TEST(OptimizeSequence, StartsFromFreshStateAndTracksTranslation) {
  // A pure root translation at 1 m/s along +z with feet off the floor (raised floor far below):
  // the physics translation follows the root velocity servo (docs/physics.md §4.13 output is
  // q[0:3]), which the velocity rows drive (off by default: the fused translation is the default
  // output).
  OptimizerOptions o = pip_per_frame();
  o.floor_y = -5;
  const PhysicsOptimizer optimizer(test_character(), o);
  std::vector<PhysicsInput> frames(40, rest_input(-8));
  for (auto& f : frames) f.joint_velocity.rowwise() = Eigen::RowVector3d(0, 0, 1);
  PhysicsStats stats;
  const auto out = optimize_sequence(optimizer, frames, &stats);
  ASSERT_EQ(out.size(), frames.size());
  EXPECT_EQ(stats.frames, 40);
  EXPECT_EQ(out.front().translation, Eigen::Vector3d::Zero());
  // After the servo settles the root advances ≈ Δt·1 m/s per frame.
  EXPECT_NEAR(out[39].translation.z() - out[38].translation.z(), 1.0 / 30, 2e-3);
}

}  // namespace
}  // namespace mp::physics
