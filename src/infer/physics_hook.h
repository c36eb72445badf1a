// Building the optional physics refinement of docs/method.md §9 / D18 for a body model (the
// optimizer itself is physics'). Used by offline.h / streaming.h through PhysicsHook.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <memory>

#include "physics/optimizer.h"
#include "physics/sequence.h"

namespace mp::body {
class BodyModel;
}

namespace mp::infer {

// The 75-DoF character of the body model's mean-shape rest joints (docs/physics.md §3) with
// `options` (validated; kBadInput on bad options).
std::unique_ptr<physics::PhysicsOptimizer> make_physics_optimizer(
    const body::BodyModel& model, const physics::OptimizerOptions& options);

// One network frame through the optimizer (docs/method.md §9), on the float buffers the pipelines
// hold, via the stream's smoother (online_lag_frames). pose [24·9] local rotations (row-major,
// joint 0 global), velocity [24·3] the Velocity output (network units), logits [2] the contact
// logits. When the smoother emits (true; with lag L the frame L calls ago), pose becomes that
// frame's refined pose and tran [3] its physics translation when the options keep it (D18(d)),
// else tran is left alone; false: nothing emitted yet, buffers untouched.
bool refine_frame(const physics::PhysicsOptimizer& optimizer, physics::FixedLagSmoother& smoother,
                  float* pose, const float* velocity, const float* logits, float* tran);

// A whole sequence of `frames` frames (buffers of frames × the sizes above) through
// physics::optimize_sequence from `state`: the causal pass and, with offline_backward_pass, the
// backward one.
void refine_sequence(const physics::PhysicsOptimizer& optimizer, physics::PhysicsState& state,
                     int64_t frames, float* pose, const float* velocity, const float* logits,
                     float* tran);

// Joint positions of refined poses [N,24,3,3] on the optimizer's rest joints (the body model's
// mean shape, root at the origin), [N,24,3]: what `joints` reports once physics changed the pose.
at::Tensor refined_joints(const physics::PhysicsOptimizer& optimizer, const at::Tensor& pose_local);

}  // namespace mp::infer
