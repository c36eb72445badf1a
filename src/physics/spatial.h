// Spatial (6D) vector algebra in world-aligned Plücker coordinates (Featherstone 2008, ch. 2):
// motion vectors [ω; v_O], force vectors [n_O; f], and rigid-body inertias. Used by dynamics.cpp.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mp::physics {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// Motion cross product m1 ×m m2 (Featherstone 2008, eq. 2.31), m = [ω; v].
inline Vector6d cross_motion(const Vector6d& m1, const Vector6d& m2) {
  Vector6d out;
  const Eigen::Vector3d w = m1.head<3>();
  const Eigen::Vector3d v = m1.tail<3>();
  out.head<3>() = w.cross(m2.head<3>());
  out.tail<3>() = v.cross(m2.head<3>()) + w.cross(m2.tail<3>());
  return out;
}

// Force cross product m ×* f (Featherstone 2008, eq. 2.32), f = [n; f].
inline Vector6d cross_force(const Vector6d& m, const Vector6d& f) {
  Vector6d out;
  const Eigen::Vector3d w = m.head<3>();
  const Eigen::Vector3d v = m.tail<3>();
  out.head<3>() = w.cross(f.head<3>()) + v.cross(f.tail<3>());
  out.tail<3>() = w.cross(f.tail<3>());
  return out;
}

// Rigid-body inertia about the coordinate origin, kept as its ten parameters instead of a 6×6
// matrix: mass m, first moment h = m·c and I_O = I_c + m·(|c|²·1 − c·cᵀ) (Featherstone 2008,
// eq. 2.63). A composite body's inertia is the sum of the parameters.
struct SpatialInertia {
  double mass = 0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotational = Eigen::Matrix3d::Zero();

  // From mass, COM c and rotational inertia about the COM, all in the same coordinates.
  static SpatialInertia from_com(double mass, const Eigen::Vector3d& com,
                                 const Eigen::Matrix3d& inertia_com) {
    SpatialInertia out;
    out.mass = mass;
    out.first_moment = mass * com;
    out.rotational = inertia_com + mass * (com.squaredNorm() * Eigen::Matrix3d::Identity() -
                                           com * com.transpose());
    return out;
  }

  // I·m for a motion vector m = [ω; v]: [I_O·ω + h × v; m·v − h × ω].
  Vector6d operator*(const Vector6d& motion) const {
    Vector6d out;
    const Eigen::Vector3d w = motion.head<3>();
    const Eigen::Vector3d v = motion.tail<3>();
    out.head<3>() = rotational * w + first_moment.cross(v);
    out.tail<3>() = mass * v - first_moment.cross(w);
    return out;
  }

  SpatialInertia& operator+=(const SpatialInertia& other) {
    mass += other.mass;
    first_moment += other.first_moment;
    rotational += other.rotational;
    return *this;
  }
};

}  // namespace mp::physics
