// Shared fixtures of the physics tests: the built-in body's character and random states.
#pragma once

#include <Eigen/Core>
#include <algorithm>

#include "core/constants.h"
#include "core/random.h"
#include "physics/character_model.h"
#include "physics/synthetic_motion.h"

namespace mp::physics::testing {

inline const CharacterModel& test_character() {
  static const CharacterModel model = build_character_model(builtin_rest_joints(), kSmplParents);
  return model;
}

// m, y of the lowest rest foot joint (10, 11) of test_character(): where its soles' joints stand.
inline double test_foot_y() {
  const RestJoints& rest = test_character().rest_joints();
  return std::min(rest(10, 1), rest(11, 1));
}

// Angles uniform in [−π, π], translations in [−1, 1] m.
inline Eigen::VectorXd random_q(core::Random& rng) {
  Eigen::VectorXd q(kNumCharacterDofs);
  for (int i = 0; i < kNumCharacterDofs; ++i)
    q[i] = i < 3 ? rng.uniform(-1, 1) : rng.uniform(-core::kPi, core::kPi);
  return q;
}

inline Eigen::VectorXd random_vector(core::Random& rng, int n, double scale) {
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = rng.normal(0, scale);
  return v;
}

}  // namespace mp::physics::testing
