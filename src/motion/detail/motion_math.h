// Scalar curves and elementary rotations for the generated motions (motions.h): interpolation,
// easing, Hermite splines, rotations about the coordinate axes. Poses: motion_pose.h.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "core/constants.h"

namespace mp::motion::detail {

inline constexpr double kDeg = core::kPi / 180;  // rad per degree
inline constexpr double kGravity = 9.81;         // m/s², for the flight phases

inline double lerp(double a, double b, double t) { return a + (b - a) * t; }

inline double smoothstep(double edge0, double edge1, double x) {
  const double u = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return u * u * (3 - 2 * u);
}

inline double minimum_jerk(double u) { return u * u * u * (10 - 15 * u + 6 * u * u); }

// Cubic Hermite on u in [0, 1]: value p0 -> p1 with slopes m0, m1 (per unit u).
inline double hermite(double p0, double m0, double p1, double m1, double u) {
  const double u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1 +
         (u3 - u2) * m1;
}

inline Eigen::Vector3d hermite(const Eigen::Vector3d& p0, const Eigen::Vector3d& m0,
                               const Eigen::Vector3d& p1, const Eigen::Vector3d& m1, double u) {
  return {hermite(p0.x(), m0.x(), p1.x(), m1.x(), u), hermite(p0.y(), m0.y(), p1.y(), m1.y(), u),
          hermite(p0.z(), m0.z(), p1.z(), m1.z(), u)};
}

// Elementary rotations about the coordinate axes (rad, right-handed). Written out rather than
// through Eigen::AngleAxisd, whose Rodrigues form rounds differently and would move the pinned
// motions.
inline Eigen::Matrix3d rot_x(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return (Eigen::Matrix3d() << 1, 0, 0, 0, c, -s, 0, s, c).finished();
}
inline Eigen::Matrix3d rot_y(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return (Eigen::Matrix3d() << c, 0, s, 0, 1, 0, -s, 0, c).finished();
}
inline Eigen::Matrix3d rot_z(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return (Eigen::Matrix3d() << c, -s, 0, s, c, 0, 0, 0, 1).finished();
}

}  // namespace mp::motion::detail
