// Shared fixtures of the physics tests: the made-up skeleton's character and random states.
#pragma once

#include <Eigen/Core>
#include <random>

#include "physics/character_model.h"
#include "physics/synthetic_motion.h"

namespace mp::physics::testing {

inline const CharacterModel& test_character() {
  static const CharacterModel model = build_character_model(synthetic_rest_joints(), kSmplParents);
  return model;
}

// Angles uniform in [−π, π], translations in [−1, 1] m.
inline Eigen::VectorXd random_q(std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(-3.14159, 3.14159), offset(-1, 1);
  Eigen::VectorXd q(kNumCharacterDofs);
  for (int i = 0; i < kNumCharacterDofs; ++i) q[i] = i < 3 ? offset(rng) : angle(rng);
  return q;
}

inline Eigen::VectorXd random_vector(std::mt19937& rng, int n, double scale) {
  std::normal_distribution<double> normal(0, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = normal(rng);
  return v;
}

}  // namespace mp::physics::testing
