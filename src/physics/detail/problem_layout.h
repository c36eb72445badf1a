// Sizes and joint sets of the per-frame problem (docs/physics.md §4.6, §4.11) shared by the
// optimizer's state (optimizer.cpp), its QP step (frame_qp.cpp) and its options (the floor from the
// feet, optimizer_options.cpp).
#pragma once

#include <Eigen/Core>
#include <array>

#include "physics/character_model.h"
#include "physics/optimizer.h"

namespace mp::physics::detail {

constexpr int kNv = kNumCharacterDofs;
constexpr std::array<int, 2> kFootJoints{10, 11};  // left, right: contact logits 0, 1
static_assert(kMaxContactPoints == 4 * static_cast<int>(kContactTestJoints.size()),
              "4 points per test body");
// z = [q̈; λ] of the τ-free QP (§8.4) at its largest.
constexpr int kMaxUnknowns = kNv + 3 * kMaxContactPoints;
// 4 friction rows per point, 6 box rows per non-foot test body and per foot (§4.10).
constexpr int kMaxInequalities =
    4 * kMaxContactPoints + 6 * static_cast<int>(kContactTestJoints.size());

inline bool is_foot(int joint) { return joint == kFootJoints[0] || joint == kFootJoints[1]; }

// pose_to_q into `q` (75), without allocating.
void pose_to_q_into(const CharacterModel& model, const Pose& pose, Eigen::Ref<Eigen::VectorXd> q);

}  // namespace mp::physics::detail
