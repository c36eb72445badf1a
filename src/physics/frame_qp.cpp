// The QP of one frame (docs/physics.md §4.5–4.13, §8.4, §8.5), in z = [q̈; λ] with τ eliminated
// exactly: τ = M·q̈ + h − Jcᵀ·λ, so the equation of motion disappears and only the friction and
// velocity inequalities remain. Tracking targets, contacts, cost, inequalities, condensing, the
// solve with its fallback, and the semi-implicit Euler step; the frame around it: optimizer.cpp.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "physics/detail/problem_layout.h"
#include "physics/dynamics.h"
#include "physics/euler.h"
#include "physics/optimizer.h"

namespace mp::physics {

using detail::is_foot;
using detail::kFootJoints;
using detail::kNv;
using detail::pose_to_q_into;

struct PhysicsOptimizer::FrameContacts {
  // A velocity box lo ≤ ṗ⁺ ≤ hi on a test body's origin (§4.10).
  struct Box {
    int body;
    Eigen::Vector3d lo, hi;
  };
  std::array<Box, kContactTestJoints.size()> boxes;
  int num_boxes = 0;
};

bool PhysicsOptimizer::solve_frame(PhysicsState& state, const PhysicsInput& input,
                                   PhysicsFrameInfo& info) const {
  // Kinematics and dynamics at the current state (docs/physics.md §4.5).
  compute_all_terms(model_, state.data_, state.q_, state.qd_);
  set_tracking_targets(state, input);
  FrameContacts contacts;
  find_contacts(state, input, info, contacts);
  assemble_cost(state);
  assemble_inequalities(state, contacts);
  // A finite but diverged state (e.g. unstable user gains) can overflow M or h; such a frame is
  // treated like bad input rather than handed to the solver.
  if (!problem_is_finite(state.problem_)) return false;
  if (!condense(state)) return false;
  if (!solve_condensed(state, info)) return false;
  integrate(state, info);
  return true;
}

bool PhysicsOptimizer::problem_is_finite(const PhysicsState::Problem& pr) {
  const auto g_vec = pr.constraint_bound.head(pr.m);
  return pr.hessian.topLeftCorner(pr.n, pr.n).allFinite() && pr.gradient.head(pr.n).allFinite() &&
         pr.constraint_matrix.topLeftCorner(pr.m, pr.n).allFinite() &&
         !(g_vec.array() != g_vec.array()).any();
}

void PhysicsOptimizer::set_tracking_targets(PhysicsState& state, const PhysicsInput& input) const {
  const CharacterData& data = state.data_;
  PhysicsState::Problem& pr = state.problem_;
  const Eigen::VectorXd& q = state.q_;
  const Eigen::VectorXd& qd = state.qd_;
  // Angle PD targets (§4.8 item 1); only the difference is wrapped.
  pose_to_q_into(model_, input.pose, state.q_target_);
  pr.angle_target.head<3>().setZero();
  for (int i = 3; i < kNv; ++i) {
    pr.angle_target[i] = kp_angular_ * wrap_angle(state.q_target_[i] - q[i]) - kd_angular_ * qd[i];
  }
  // Linear PD (§4.8 item 2): J·q̈ + J̇q̇ ≈ kp·Δt·v̂ − kd·J·q̇.
  for (size_t r = 0; r < kLinearTrackedJoints.size(); ++r) {
    const int joint = kLinearTrackedJoints[r];
    const int body = model_.joint_body(joint);
    const Eigen::Vector3d& p = data.position[static_cast<size_t>(body)];
    point_jacobian(model_, data, body, p,
                   pr.track_jacobian.middleRows(3 * static_cast<Eigen::Index>(r), 3));
    const Eigen::Vector3d v_hat = input.joint_velocity.row(joint).transpose();
    pr.track_target.segment<3>(3 * static_cast<Eigen::Index>(r)) =
        kp_linear_ * delta_t_ * v_hat - kd_linear_ * point_velocity(data, body, p) -
        point_bias_acceleration(data, body, p);
  }
}

void PhysicsOptimizer::find_contacts(PhysicsState& state, const PhysicsInput& input,
                                     PhysicsFrameInfo& info, FrameContacts& contacts) const {
  const OptimizerOptions& o = options_;
  const CharacterData& data = state.data_;
  PhysicsState::Problem& pr = state.problem_;
  // Contact detection (§4.6) and the velocity boxes (§4.10).
  const std::array<double, 2> prob{1 / (1 + std::exp(-input.contact_logits[0])),
                                   1 / (1 + std::exp(-input.contact_logits[1]))};
  int nc = 0;
  for (const int joint : kContactTestJoints) {
    const int body = model_.joint_body(joint);
    const Eigen::Vector3d& origin = data.position[static_cast<size_t>(body)];
    const double y = origin.y();
    const bool foot = is_foot(joint);
    const int side = joint == kFootJoints[0] ? 0 : 1;
    const bool contact =
        y <= floor_y_ || (foot && prob[static_cast<size_t>(side)] > o.foot_contact_probability &&
                          y <= floor_y_ + o.foot_contact_margin_m);
    if (contact) {
      ++info.contact_bodies;
      if (foot) info.foot_contact[static_cast<size_t>(side)] = true;
      const double weight = o.coeff_lambda * std::max(y - floor_y_, o.min_contact_height_m);
      const double e = o.support_half_side_m;
      for (const auto& corner : {Eigen::Vector2d(e, e), Eigen::Vector2d(e, -e),
                                 Eigen::Vector2d(-e, e), Eigen::Vector2d(-e, -e)}) {
        const Eigen::Vector3d point = origin + Eigen::Vector3d(corner[0], 0, corner[1]);
        point_jacobian(model_, data, body, point, pr.contact_jacobian.middleRows(3 * nc, 3));
        state.contact_body_[static_cast<size_t>(nc)] = body;
        pr.lambda_weight.segment<3>(3 * nc).setConstant(weight);
        ++nc;
      }
    }
    if (foot) {
      // Both feet, every frame: th from the contact probability; th_y returns a foot to the floor.
      const double th = foot_velocity_bound(prob[static_cast<size_t>(side)], o);
      const double th_y = (floor_y_ - y) / delta_t_;
      contacts.boxes[static_cast<size_t>(contacts.num_boxes++)] = {
          body, Eigen::Vector3d(-th, th_y, -th),
          Eigen::Vector3d(th, std::max(th, th_y) + o.foot_bound_eps_mps, th)};
    } else if (y <= floor_y_) {
      const double slide = o.nonfoot_max_slide_mps;
      contacts.boxes[static_cast<size_t>(contacts.num_boxes++)] = {
          body, Eigen::Vector3d(-slide, 0, -slide),
          Eigen::Vector3d(slide, o.nonfoot_max_rise_mps, slide)};
    }
  }
  pr.num_contact_points = nc;
  pr.n = kNv + 3 * nc;
}

void PhysicsOptimizer::assemble_cost(PhysicsState& state) const {
  const OptimizerOptions& o = options_;
  PhysicsState::Problem& pr = state.problem_;
  const Eigen::MatrixXd& mass = state.data_.mass_matrix;
  const int nc = pr.num_contact_points;
  const int n = pr.n;
  // Reduced Hessian and gradient (§8.4), with T = W·[M, −Jcᵀ] the weighted torque rows:
  // H = TᵀT + blockdiag(S + w²·ΣJᵀJ, D²), c = Tᵀ·W·h − [S·s + w²·ΣJᵀb; 0]. Only the lower triangle
  // is accumulated. Point Jacobians vanish outside the point's supporting DoFs (≤ 27 of 75), which
  // the tracking and contact-coupling blocks exploit; M·W²·M is a dense product.
  Eigen::Matrix<double, kNv, 1> w;
  w.head<6>().setConstant(o.coeff_virtual);
  w.tail<kNv - 6>().setConstant(o.coeff_tau);
  auto t_rows = state.tau_rows_.leftCols(n);
  auto wm = t_rows.leftCols(kNv);
  wm.noalias() = w.asDiagonal() * mass;
  auto hess = pr.hessian.topLeftCorner(n, n);
  hess.setZero();
  hess.topLeftCorner(kNv, kNv).selfadjointView<Eigen::Lower>().rankUpdate(wm.transpose());
  const double w_jvel_sq = o.coeff_jvel * o.coeff_jvel;
  const double w_root_sq = o.effective_coeff_jvel_root() * o.effective_coeff_jvel_root();
  // Row 0 is joint 0's (kLinearTrackedJoints starts with the root).
  for (size_t r = 0; r < kLinearTrackedJoints.size(); ++r) {
    const std::vector<int>& dofs =
        model_.supporting_dofs(model_.joint_body(kLinearTrackedJoints[r]));
    // Fixed maximum sizes keep these small temporaries on the stack.
    const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNv> j_sub =
        pr.track_jacobian.middleRows(3 * static_cast<Eigen::Index>(r), 3)(Eigen::all, dofs);
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kNv, kNv> jtj;
    jtj.noalias() = (r == 0 ? w_root_sq : w_jvel_sq) * j_sub.transpose() * j_sub;
    hess(dofs, dofs) += jtj;  // both triangles; the upper one is overwritten in condense()
  }
  hess.diagonal().segment(3, kNv - 3).array() += 1;
  if (nc > 0) {
    auto wjc = t_rows.rightCols(3 * nc);
    wjc.noalias() = -(w.asDiagonal() * pr.contact_jacobian.topRows(3 * nc).transpose());
    // H_aλ = (W·M)ᵀ·(−W·Jcᵀ): column by column over the point's supporting DoFs (M symmetric, so
    // row i of W·M is w_i·M.col(i)ᵀ).
    auto coupling = state.coupling_.leftCols(3 * nc);
    coupling.setZero();
    for (int k = 0; k < nc; ++k) {
      for (const int i : model_.supporting_dofs(state.contact_body_[static_cast<size_t>(k)])) {
        for (int col = 3 * k; col < 3 * k + 3; ++col) {
          coupling.col(col).noalias() += (w[i] * wjc(i, col)) * mass.col(i);
        }
      }
    }
    hess.bottomLeftCorner(3 * nc, kNv) = coupling.transpose();
    hess.bottomRightCorner(3 * nc, 3 * nc)
        .selfadjointView<Eigen::Lower>()
        .rankUpdate(wjc.transpose());
    hess.diagonal().tail(3 * nc) += pr.lambda_weight.head(3 * nc).cwiseAbs2();
  }
  state.weighted_h_ = w.cwiseProduct(state.data_.nonlinear_effects);
  auto grad = pr.gradient.head(n);
  grad.noalias() = t_rows.transpose() * state.weighted_h_;
  grad.segment(3, kNv - 3) -= pr.angle_target.tail(kNv - 3);
  grad.head(kNv).noalias() -=
      w_jvel_sq * (pr.track_jacobian.bottomRows(pr.track_jacobian.rows() - 3).transpose() *
                   pr.track_target.tail(pr.track_target.size() - 3));
  grad.head(kNv).noalias() -=
      w_root_sq * (pr.track_jacobian.topRows<3>().transpose() * pr.track_target.head<3>());
}

void PhysicsOptimizer::assemble_inequalities(PhysicsState& state,
                                             const FrameContacts& contacts) const {
  const CharacterData& data = state.data_;
  PhysicsState::Problem& pr = state.problem_;
  const int nc = pr.num_contact_points;
  // Inequalities G·z ≤ g (§4.10): friction pyramids on λ, velocity boxes Δt·J·q̈ ∈ [lo, hi] − v.
  const int m = 4 * nc + 6 * contacts.num_boxes;
  pr.m = m;
  auto g_mat = pr.constraint_matrix.topLeftCorner(m, pr.n);
  auto g_vec = pr.constraint_bound.head(m);
  g_mat.setZero();
  g_vec.setZero();
  int row = 0;
  const double sqrt2 = std::sqrt(2.0);
  for (int k = 0; k < nc; ++k) {
    const int base = kNv + 3 * k;
    for (const int tangent : {0, 2}) {
      for (const double sign : {1.0, -1.0}) {
        g_mat(row, base + tangent) = sign * sqrt2;  // √2·|λ_t| ≤ μ·λ_y
        g_mat(row, base + 1) = -options_.friction_mu;
        ++row;
      }
    }
  }
  for (int b = 0; b < contacts.num_boxes; ++b) {
    const FrameContacts::Box& box = contacts.boxes[static_cast<size_t>(b)];
    const Eigen::Vector3d& origin = data.position[static_cast<size_t>(box.body)];
    point_jacobian(model_, data, box.body, origin, state.point_jacobian_);
    const Eigen::Vector3d v = point_velocity(data, box.body, origin);
    for (int a = 0; a < 3; ++a) {
      g_mat.row(row).head(kNv) = delta_t_ * state.point_jacobian_.row(a);
      g_vec[row++] = box.hi[a] - v[a];
      g_mat.row(row).head(kNv) = -delta_t_ * state.point_jacobian_.row(a);
      g_vec[row++] = v[a] - box.lo[a];
    }
  }
  MP_CHECK(row == m, "constraint row count");
}

bool PhysicsOptimizer::condense(PhysicsState& state) const {
  PhysicsState::Problem& pr = state.problem_;
  const int n = pr.n, m = pr.m;
  auto hess = pr.hessian.topLeftCorner(n, n);
  const auto grad = pr.gradient.head(n);
  const auto g_mat = pr.constraint_matrix.topLeftCorner(m, n);
  // Condensing (a numerical choice; PIP hands the whole problem to quadprog): q̈ DoFs that no
  // inequality touches (usually spine, arms and head, 45 of 75) are minimised out exactly by a
  // Schur complement, H_red = H_CC − H_CF·H_FF⁻¹·H_FC, c_red = c_C − H_CF·H_FF⁻¹·c_F. The QP then
  // has 30 + 3·nc instead of 75 + 3·nc unknowns (its factorisations cost ∝ n³), which about halves
  // the frame time; the optimum is the same because the eliminated block is unconstrained:
  // z_F = −H_FF⁻¹·(c_F + H_FC·z_C).
  hess.triangularView<Eigen::StrictlyUpper>() = hess.transpose();
  std::vector<int>& free_dofs = state.free_;
  std::vector<int>& kept = state.kept_;
  free_dofs.clear();
  kept.clear();
  for (int i = 0; i < n; ++i) {
    const bool constrained = i >= kNv || (m > 0 && g_mat.col(i).cwiseAbs().maxCoeff() > 0);
    (constrained ? kept : free_dofs).push_back(i);
  }
  const int nf = static_cast<int>(free_dofs.size());
  const int nk = static_cast<int>(kept.size());
  auto h_red = state.h_red_.topLeftCorner(nk, nk);
  auto c_red = state.c_red_.head(nk);
  auto g_red = state.g_red_.topLeftCorner(m, nk);
  h_red = hess(kept, kept);
  c_red = grad(kept);
  g_red = g_mat(Eigen::all, kept);
  if (nf == 0) return true;
  Eigen::Ref<Eigen::MatrixXd> h_ff = state.h_ff_.topLeftCorner(nf, nf);
  h_ff = hess(free_dofs, free_dofs);
  // In place: h_ff then holds L_F, which solve_condensed() uses to expand the solution.
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> llt_free(h_ff);
  // H is positive definite, so only overflow can fail here.
  if (llt_free.info() != Eigen::Success) return false;
  auto x_fc = state.x_fc_.topLeftCorner(nf, nk);
  auto y_f = state.y_f_.head(nf);
  x_fc = hess(free_dofs, kept);
  llt_free.matrixL().solveInPlace(x_fc);  // L_F⁻¹·H_FC
  y_f = grad(free_dofs);
  llt_free.matrixL().solveInPlace(y_f);  // L_F⁻¹·c_F
  h_red.selfadjointView<Eigen::Lower>().rankUpdate(x_fc.transpose(), -1.0);
  c_red.noalias() -= x_fc.transpose() * y_f;
  return true;
}

bool PhysicsOptimizer::solve_condensed(PhysicsState& state, PhysicsFrameInfo& info) const {
  PhysicsState::Problem& pr = state.problem_;
  const int n = pr.n, m = pr.m;
  const std::vector<int>& free_dofs = state.free_;
  const std::vector<int>& kept = state.kept_;
  const int nf = static_cast<int>(free_dofs.size());
  const int nk = static_cast<int>(kept.size());
  const auto h_red = state.h_red_.topLeftCorner(nk, nk);
  const auto c_red = state.c_red_.head(nk);
  const auto g_red = state.g_red_.topLeftCorner(m, nk);
  const auto g_vec = pr.constraint_bound.head(m);
  // L_F from condense(), as LLT's matrixL() and matrixU() view it.
  const Eigen::Ref<Eigen::MatrixXd> h_ff = state.h_ff_.topLeftCorner(nf, nf);
  const auto l_free = h_ff.triangularView<Eigen::Lower>();
  const auto u_free = h_ff.adjoint().triangularView<Eigen::Upper>();
  const auto x_fc = state.x_fc_.topLeftCorner(nf, nk);
  auto y_f = state.y_f_.head(nf);

  QpOptions qp_options;
  qp_options.max_iterations = options_.max_qp_iterations;
  const Eigen::MatrixXd no_equalities(0, nk);
  const Eigen::VectorXd no_bounds(0);
  const QpStatus status =
      state.solver_.solve(h_red, c_red, no_equalities, no_bounds, g_red, g_vec, qp_options);
  ++state.stats_.qp_solves;
  info.qp_status = status;
  info.qp_iterations = state.solver_.iterations();
  state.stats_.max_qp_iterations =
      std::max<int64_t>(state.stats_.max_qp_iterations, state.solver_.iterations());
  auto z_kept = state.z_kept_.head(nk);
  if (status == QpStatus::kOptimal) z_kept = state.solver_.x();
  auto z = pr.solution.head(n);
  auto expand = [&]() {
    z(kept) = z_kept;
    if (nf > 0) {
      y_f.noalias() += x_fc * z_kept;
      u_free.solveInPlace(y_f);
      z(free_dofs) = -y_f;
    }
  };
  if (status == QpStatus::kOptimal) expand();
  if (status != QpStatus::kOptimal || z.norm() > options_.blowup_norm) {
    // Fallback of PIP's live-demo branch (docs/physics.md §4.12, §8.5): drop the inequalities.
    info.qp_fallback = true;
    ++state.stats_.qp_fallbacks;
    if (status == QpStatus::kNotConvex) return false;
    if (status == QpStatus::kOptimal) {  // y_f was consumed by the expansion above
      y_f = pr.gradient.head(n)(free_dofs);
      if (nf > 0) l_free.solveInPlace(y_f);
    }
    z_kept = state.solver_.unconstrained_x();
    expand();
  }
  return true;
}

void PhysicsOptimizer::integrate(PhysicsState& state, PhysicsFrameInfo& info) const {
  PhysicsState::Problem& pr = state.problem_;
  const int nc = pr.num_contact_points;
  const auto z = pr.solution.head(pr.n);
  const auto qdd = z.head(kNv);
  pr.tau.noalias() = state.data_.mass_matrix * qdd + state.data_.nonlinear_effects;
  if (nc > 0) pr.tau.noalias() -= pr.contact_jacobian.topRows(3 * nc).transpose() * z.tail(3 * nc);
  for (int k = 0; k < nc; ++k) info.contact_force += z.segment<3>(kNv + 3 * k);

  // Semi-implicit Euler (§4.13).
  state.qd_ += delta_t_ * qdd;
  state.q_ += delta_t_ * state.qd_;
}

}  // namespace mp::physics
