// Shared fixtures of the physics tests: the made-up skeleton's character and random states.
#pragma once

#include <Eigen/Core>

#include "core/constants.h"
#include "core/random.h"
#include "physics/character_model.h"
#include "physics/synthetic_motion.h"

namespace mp::physics::testing {

inline const CharacterModel& test_character() {
  static const CharacterModel model = build_character_model(synthetic_rest_joints(), kSmplParents);
  return model;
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
