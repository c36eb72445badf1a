// Building the optional physics refinement of method.md §9 / D18 for a body model (the optimizer
// itself is physics'). Used by offline.h / streaming.h through PhysicsHook.
#pragma once

#include <memory>

#include "physics/optimizer.h"

namespace mp::body {
class BodyModel;
}

namespace mp::infer {

// The 75-DoF character of the body model's mean-shape rest joints (physics.md §3) with `options`
// (validated; kBadInput on bad options).
std::unique_ptr<physics::PhysicsOptimizer> make_physics_optimizer(
    const body::BodyModel& model, const physics::OptimizerOptions& options);

}  // namespace mp::infer
