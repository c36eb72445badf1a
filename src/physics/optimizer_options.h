// The options of the per-frame physics optimizer (docs/physics.md §4.3, docs/method.md D18): the
// table of defaults, PIP's values (compat), the Δt-derived gains, validation and the [physics] TOML
// section. The optimizer that reads them: optimizer.h; why each default is what it is:
// docs/physics.md §4.3 and §11, with the measurements in bench/figures/README.md ("Physics
// refinement: effect study").
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "physics/character_model.h"

namespace mp::core {
class Config;
}

namespace mp::physics {

// Which translation the caller keeps (D18(d)); the optimizer always outputs its own. kRefined runs
// the method's contact-weighted fusion (docs/method.md §7, §8) again on the refined pose, so the
// feet the optimizer holds in contact also hold the root; kFused keeps the network's fusion.
enum class TranslationSource { kFused, kPhysics, kRefined };
// The value of a config or flag name ("fused", "physics", "refined"); none for any other name.
std::optional<TranslationSource> translation_source_from_name(const std::string& name);
// Every name, for messages: "'fused', 'physics' or 'refined'" with quote "'".
std::string translation_source_names(const std::string& quote);

// PIP's tuning rate: its gains are per-frame-equivalent at this Δt (docs/physics.md §4.3).
constexpr double kPipDeltaT = 1.0 / 60;

// Parameters of docs/physics.md §4.3 (names as PIP's parameter file) and the fixes of D18; every
// field is a key of [physics] with its name. Gains left empty are derived from Δt so that one frame
// behaves like one of PIP's frames at 60 fps: kp = kp_PIP·(Δt_PIP/Δt)², kd = kd_PIP·(Δt_PIP/Δt),
// and kp_linear·Δt = kd_linear (unit servo gain; docs/physics.md §6.2). At 30 fps: kp_angular 600,
// kd_angular 30, kp_linear 900, kd_linear 30. PIP's literal gains at 30 fps are unstable (kd·Δt = 2
// makes the explicit damping flip the velocity every frame, §6.2). Some defaults differ from PIP's
// because PIP's values made a trained model's output worse (docs/physics.md §4.3, §11): the joint
// velocity rows are off but the root's, no foot pin, a 10× cheaper root residual, the optimizer's
// root as the output translation, and backward passes offline and online. pip_compat() restores
// PIP's values. Ranges below are what validate() enforces.
struct OptimizerOptions {
  // Hz, rate of the data; Δt = 1/fps unless delta_t is set (D18(b)). Finite, > 0.
  double fps = 30;
  // s, explicit Δt of the semi-implicit Euler step (§4.13); empty = 1/fps. In (0, 0.1]. Compat:
  // PIP's 0.0166667, also on 30-fps data (§6.2).
  std::optional<double> delta_t;
  // m, floor height relative to the initial root height, the plane of contact detection (§4.6)
  // and of the velocity boxes (§4.10); empty = the lowest rest-pose foot joint (§6.1). Finite.
  // Compat: PIP's −0.87.
  std::optional<double> floor_y;
  // Angle PD (§4.8 item 1), q̈_i ≈ kp·wrap(q̂_i − q_i) − kd·q̇_i on DoFs 3–74: stiffness 1/s², empty =
  // 2400·(Δt_PIP/Δt)²; damping 1/s, empty = 60·(Δt_PIP/Δt). Finite, >= 0. With kd·Δt = 1 the servo
  // is the filter q ← q + kp·Δt²·(q̂ − q): lower kp smooths more and lags more; kd·Δt < 1 makes the
  // per-frame eigenvalues of §6.2 complex, so the servo overshoots. Compat: 2400, 60.
  std::optional<double> kp_angular;
  std::optional<double> kd_angular;
  // Joint position PD (§4.8 item 2), J·q̈ + J̇q̇ ≈ kp·Δt·v̂ − kd·J·q̇ on the joints of
  // kLinearTrackedJoints: stiffness 1/s², empty = kd_linear/Δt (servo gain 1); damping 1/s, empty =
  // 60·(Δt_PIP/Δt). Finite, >= 0. Compat: 3600, 60.
  std::optional<double> kp_linear;
  std::optional<double> kd_linear;
  // Row weights; PIP multiplies rows, so they enter the cost squared (§4.8).
  // Weight of the linear PD rows of every tracked joint but the root (§4.8 item 2): how closely
  // the joints follow the Velocity net's per-frame velocities, against their angle targets.
  // Finite, >= 0 (PIP's tool: [0, 4]); 0 ignores the velocities, which are noisier than the pose
  // (§11). Compat: 1.
  double coeff_jvel = 0;
  // Weight of the root joint's linear PD row alone (§4.8 item 2); empty = coeff_jvel. It moves only
  // q[0:3], so it steers the physics translation along the Velocity net's root velocity without
  // bending the pose; at 0 the translation drifts with the cheap root residual forces, and high
  // weights bend the pose through the dynamics (§11). Finite, >= 0. Compat: empty (PIP weights
  // every row by coeff_jvel).
  std::optional<double> coeff_jvel_root = 2;
  // 1/m, contact-force regularisation (§4.8 item 3): λ_k costs (coeff_lambda·height above the
  // floor)², so forces at points above the floor are expensive. Finite, > 0 (strict convexity).
  double coeff_lambda = 10;
  // Weight of the 6 root residual ("virtual") forces τ_0…5 (§4.8 item 4): how far the QP may
  // explain the network's root motion by forces no contact provides rather than by bending the
  // joints. Finite, > 0 (strict convexity); PIP and compat: 0.1 (§4.3, §11).
  double coeff_virtual = 0.01;
  // Weight of the 69 joint torques τ_6…74 (§4.8 item 4). Finite, > 0 (strict convexity).
  double coeff_tau = 0.01;
  // Constants hard-coded in PIP's optimizer (§4.3, §4.6, §4.10), as PIP has them.
  // Friction coefficient μ of the pyramid √2·|λ_t| ≤ μ·λ_y (§4.10). Finite, > 0.
  double friction_mu = 0.6;
  // m, the 4 contact points of a body sit at (x ± this, y, z ± this) around its joint (§4.6).
  // Finite, >= 0.
  double support_half_side_m = 0.1;
  // m, a foot with contact probability > foot_contact_probability is in contact up to this above
  // the floor (§4.6). Finite, >= 0.
  double foot_contact_margin_m = 0.03;
  // Contact probability (sigmoid of the logit) above which a foot within foot_contact_margin_m
  // is in contact (§4.6). In [0, 1].
  double foot_contact_probability = 0.5;
  // m, lower clamp of the height in the λ weight (§4.8 item 3). Finite, > 0.
  double min_contact_height_m = 0.005;
  // m/s, horizontal half-width of the velocity box of a non-foot body below the floor (§4.10).
  // Finite, >= 0.
  double nonfoot_max_slide_mps = 0.1;
  // m/s, upper vertical bound of that box (its lower one is 0: the body stops sinking, §4.10).
  // Finite, >= 0.
  double nonfoot_max_rise_mps = 100;
  // Foot velocity bound th = −ln(min(p, clamp)/pin), m/s (§4.10, foot_velocity_bound): p above
  // the clamp bounds the foot's horizontal speed and rise by th, near 0 (pinned) for p ≥ clamp ≈
  // pin. Default (1, 1e-6): th = 13.8 m/s for every p, so no foot is pinned and the foot keeps its
  // contact points and the floor bound only. pin in (0, 1], clamp in (0, pin). Compat: PIP's
  // (0.85, 0.84999), which pins a foot from p = 0.85 on.
  double foot_prob_pin = 1;
  double foot_prob_clamp = 1e-6;
  // m/s added to the upper vertical foot bound (§4.10). Finite, >= 0.
  double foot_bound_eps_mps = 1e-6;
  // ‖[q̈; λ]‖ above this counts as a failed solve and falls back to the inequality-free minimiser
  // (§4.12). Finite, > 0.
  double blowup_norm = 1e4;
  // Active-set changes per frame; reaching it falls back like an infeasible QP (§4.12, §8.5). >= 1.
  int max_qp_iterations = 1000;
  // For the caller (D18(c), docs/physics.md §5): a fresh state at every sequence and stream reset.
  // Compat: false (the original never resets).
  bool reset_per_sequence = true;
  // After a reset PIP starts from q̇ = 0 (§4.4), so a moving first frame is a step the servo has to
  // catch up with. true: the second frame also passes through and sets q̇ from the first two frames
  // (angle rates by finite difference, root velocity from the joint-velocity input), and solving
  // starts on the third (§4.4). Compat: false.
  bool initial_velocity_from_input = false;
  // Which translation the caller keeps (D18(d), docs/physics.md §7): the optimizer's root q[0:3]
  // by default. Config names "fused", "physics", "refined". Compat: fused.
  TranslationSource physics_translation = TranslationSource::kPhysics;
  // Offline only (whole sequences, optimize_sequence; streaming stays causal): after the causal
  // pass a second pass runs backward in time over its output, from its final state with the
  // velocities reversed, so the servo's lag cancels as in a forward-backward filter and the PD,
  // contacts and QP apply in both directions (docs/physics.md §8.7). Compat: false.
  bool offline_backward_pass = true;
  // With the backward pass both offline passes use kp_angular × this (for_offline()): the pair has
  // no lag, so it keeps the pose error of the causal servo at a softer, smoother stiffness (§8.7).
  // Finite, > 0. Compat: 1.
  double offline_kp_scale = 0.9;
  // Streaming only: a fixed-lag smoother (FixedLagSmoother, docs/physics.md §8.8). Each call runs
  // the backward pass from a copy of the causal state over the last online_lag_frames frames and
  // emits the oldest of them, so the output comes that many frames later
  // (StreamingPipeline::latency_frames) and each frame costs 1 + online_lag_frames steps. Frames,
  // in [0, 30]; 0: the causal optimizer, no added latency. Compat: 0.
  int online_lag_frames = 3;
  // D18(a), docs/physics.md §7: add the root velocity to the Velocity net's root-relative non-root
  // velocities (physics_joint_velocity), as PIP expects global ones. Compat: false.
  bool global_joint_velocity = true;
  // MobilePoser's velocity scale: the Velocity net's output × this is m/s (docs/method.md §9,
  // physics_joint_velocity). Finite, > 0.
  double vel_scale = 2;

  // PIP's published parameters as the original MobilePoser uses them (D18 compat): Δt 0.0166667,
  // kp/kd 2400/60 angular, 3600/60 linear, floor_y −0.87, no reset, root-relative velocities.
  static OptimizerOptions pip_compat();
  // Section [physics] of a config (keys = field names; optional gains, delta_t and floor_y also
  // take "auto"; physics_translation is "fused", "physics" or "refined"). Starts from pip_compat()
  // when physics.compat (default: the `compat` argument) is true, else from the defaults. Unknown
  // keys and invalid values are kBadInput naming file and line.
  static OptimizerOptions from_config(const core::Config& config, bool compat = false);
  static const std::vector<std::string>& config_keys();  // keys accepted in [physics]

  double effective_delta_t() const;
  double effective_kp_angular() const;
  double effective_kd_angular() const;
  double effective_kp_linear() const;
  double effective_kd_linear() const;
  double effective_coeff_jvel_root() const;
  // The options of the offline (whole-sequence) refinement: kp_angular scaled by offline_kp_scale
  // when offline_backward_pass is on, else these. Streaming uses the options as they are.
  OptimizerOptions for_offline() const;
  double effective_floor_y(const CharacterModel& model) const;

  // kBadInput "physics.<field> = <value>: <rule>" for the first field that breaks its range.
  void validate() const;
};

// The foot velocity bound th = −ln(min(p, clamp)/pin) of docs/physics.md §4.10, m/s.
double foot_velocity_bound(double contact_probability, const OptimizerOptions& options);

}  // namespace mp::physics
