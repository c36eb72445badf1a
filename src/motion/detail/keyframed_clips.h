// Keyframed clips of the generated motions (motions.h): poses interpolated between keys, with
// per-key foot contacts; their translation comes afterwards from translation_solver.h. Gait
// clips: gait.h.
#pragma once

#include <cstdint>
#include <vector>

#include "core/random.h"
#include "motion/detail/motion_pose.h"

namespace mp::motion::detail {

// `frames` poses at `fps` Hz each; Pose::contact says which feet may bear weight.
std::vector<Pose> jumping(core::Random& rng, int64_t frames, double fps);
std::vector<Pose> jumping_jacks(core::Random& rng, int64_t frames, double fps);
std::vector<Pose> standing_still(core::Random& rng, int64_t frames, double fps);
std::vector<Pose> arm_waving(core::Random& rng, int64_t frames, double fps);
std::vector<Pose> squats(core::Random& rng, int64_t frames, double fps);
std::vector<Pose> sitting_down(core::Random& rng, int64_t frames, double fps);

}  // namespace mp::motion::detail
