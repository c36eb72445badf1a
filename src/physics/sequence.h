// Whole sequences and streams through the per-frame optimizer (docs/physics.md §8.7, §8.8):
// optimize_sequence (offline: the causal pass, then one backward in time) and FixedLagSmoother
// (streams: a backward pass over the last frames). The step they repeat: optimizer.h.
#pragma once

#include <deque>
#include <optional>
#include <vector>

#include "physics/optimizer.h"

namespace mp::physics {

// The input of a backward-in-time step over a frame whose causal pass gave `causal_pose`: that
// pose as the target, the velocities negated, the same contact logits (optimize_sequence,
// FixedLagSmoother).
PhysicsInput reversed_input(const PhysicsInput& input, const Pose& causal_pose);

// The backward pass for streams (OptimizerOptions::online_lag_frames = L). Each step() advances
// the causal state by one frame; once L frames are held it runs the backward pass over them from
// the causal state (continue_from, reverse_time; the backward state keeps its buffers) and
// returns the output of the frame L calls ago. L = 0: the causal output of this frame.
class FixedLagSmoother {
 public:
  explicit FixedLagSmoother(const PhysicsOptimizer& optimizer);

  std::optional<PhysicsOutput> step(const PhysicsInput& input);
  // The causal state's reset (docs/physics.md §5) and no held frames.
  void reset();
  int lag() const { return lag_; }

 private:
  const PhysicsOptimizer* optimizer_;
  int lag_;
  PhysicsState causal_, backward_;
  std::deque<PhysicsInput> held_;  // the last lag + 1 frames as reversed_input of their outputs
};

// Refines a whole sequence (offline) from `state` as it is; one output per input. With
// offline_backward_pass, frames T−2 … 0 run again, backward in time, from a copy of the final state
// with q̇ negated (PhysicsState::reverse_time): targets the causal outputs, velocities negated, the
// same contact logits; frame T−1 is the causal state already. The translation is then shifted
// horizontally so that frame 0 is at x = z = 0, as in the causal pass (the height is the floor's).
// `state` ends at the causal pass's last frame (compat carries it on); `stats`, if given, counts
// the steps of both passes.
std::vector<PhysicsOutput> optimize_sequence(const PhysicsOptimizer& optimizer, PhysicsState& state,
                                             const std::vector<PhysicsInput>& frames,
                                             PhysicsStats* stats = nullptr);
// The same from a fresh state (D18(c)).
std::vector<PhysicsOutput> optimize_sequence(const PhysicsOptimizer& optimizer,
                                             const std::vector<PhysicsInput>& frames,
                                             PhysicsStats* stats = nullptr);

}  // namespace mp::physics
