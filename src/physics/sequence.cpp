// The backward passes over the per-frame optimizer (docs/physics.md §8.7, §8.8): offline over a
// whole sequence, online over the last frames of a stream.
#include "physics/sequence.h"

#include <Eigen/Core>

namespace mp::physics {

PhysicsInput reversed_input(const PhysicsInput& input, const Pose& causal_pose) {
  PhysicsInput reversed = input;
  reversed.pose = causal_pose;
  reversed.joint_velocity = -input.joint_velocity;
  return reversed;
}

FixedLagSmoother::FixedLagSmoother(const PhysicsOptimizer& optimizer)
    : optimizer_(&optimizer),
      lag_(optimizer.options().online_lag_frames),
      causal_(optimizer),
      backward_(optimizer) {}

std::optional<PhysicsOutput> FixedLagSmoother::step(const PhysicsInput& input) {
  PhysicsOutput out = optimizer_->step(causal_, input);
  if (lag_ == 0) return out;
  held_.push_back(reversed_input(input, out.pose));
  if (static_cast<int>(held_.size()) <= lag_) return std::nullopt;
  if (static_cast<int>(held_.size()) > lag_ + 1) held_.pop_front();
  backward_.continue_from(causal_);
  backward_.reverse_time();
  for (int i = lag_ - 1; i >= 0; --i)
    out = optimizer_->step(backward_, held_[static_cast<size_t>(i)]);
  return out;
}

void FixedLagSmoother::reset() {
  causal_.reset();
  held_.clear();
}

std::vector<PhysicsOutput> optimize_sequence(const PhysicsOptimizer& optimizer, PhysicsState& state,
                                             const std::vector<PhysicsInput>& frames,
                                             PhysicsStats* stats) {
  std::vector<PhysicsOutput> out;
  out.reserve(frames.size());
  for (const auto& frame : frames) out.push_back(optimizer.step(state, frame));
  if (stats) *stats = state.stats();
  if (!optimizer.options().offline_backward_pass || frames.size() < 2 || !state.has_state()) {
    return out;
  }
  PhysicsState backward = state;
  backward.reverse_time();
  for (size_t t = frames.size() - 1; t-- > 0;) {
    out[t] = optimizer.step(backward, reversed_input(frames[t], out[t].pose));
  }
  const Eigen::Vector3d origin(out.front().translation.x(), 0, out.front().translation.z());
  for (auto& frame : out) frame.translation -= origin;
  if (stats) *stats = backward.stats();
  return out;
}

std::vector<PhysicsOutput> optimize_sequence(const PhysicsOptimizer& optimizer,
                                             const std::vector<PhysicsInput>& frames,
                                             PhysicsStats* stats) {
  PhysicsState state(optimizer);
  return optimize_sequence(optimizer, state, frames, stats);
}

}  // namespace mp::physics
