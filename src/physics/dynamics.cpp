// Featherstone-style recursions for single-DoF trees in world coordinates. Working in one
// coordinate system makes CRBA's ancestor walk a plain dot product (no frame transforms) and the
// bias term of a joint (v_i ×m S_i)·q̇_i, because in world coordinates Ṡ_i = v_i ×m S_i
// (Featherstone 2008, §5.3).
#include "physics/dynamics.h"

#include <Eigen/Geometry>

#include "core/error.h"

namespace mp::physics {
namespace {

// Spatial base acceleration that stands for gravity in RNEA: a_0 = −g (Featherstone 2008, §5.3).
Vector6d gravity_acceleration(const CharacterModel& model) {
  Vector6d a = Vector6d::Zero();
  a.tail<3>() = -model.gravity();
  return a;
}

void check_size(const CharacterModel& model, const Eigen::VectorXd& v, const char* name) {
  MP_CHECK(v.size() == model.nv(), std::string(name) + " must have nv entries");
}

// Forces of every body in the world (f_i = I_i·a_i + v_i ×* I_i·v_i) accumulated to the root; fills
// data.force and returns the joint forces S_iᵀ·f_i in `tau`. `acceleration` holds a_i.
void backward_pass(const CharacterModel& model, CharacterData& data, bool with_velocity,
                   Eigen::VectorXd& tau) {
  const int nv = model.nv();
  for (int i = 0; i < nv; ++i) {
    const auto u = static_cast<size_t>(i);
    const SpatialInertia& inertia = data.body_inertia[u];
    data.force[u] = inertia * data.acceleration[u];
    if (with_velocity) data.force[u] += cross_force(data.velocity[u], inertia * data.velocity[u]);
  }
  for (int i = nv - 1; i >= 0; --i) {
    const auto u = static_cast<size_t>(i);
    tau[i] = data.motion_subspace[u].dot(data.force[u]);
    const int p = model.parent(i);
    if (p >= 0) data.force[static_cast<size_t>(p)] += data.force[u];
  }
}

}  // namespace

CharacterData::CharacterData(const CharacterModel& model) {
  const auto nv = static_cast<size_t>(model.nv());
  rotation.assign(nv, Eigen::Matrix3d::Identity());
  position.assign(nv, Eigen::Vector3d::Zero());
  motion_subspace.assign(nv, Vector6d::Zero());
  velocity.assign(nv, Vector6d::Zero());
  bias_acceleration.assign(nv, Vector6d::Zero());
  body_inertia.assign(nv, SpatialInertia());
  composite_inertia.assign(nv, SpatialInertia());
  acceleration.assign(nv, Vector6d::Zero());
  force.assign(nv, Vector6d::Zero());
  mass_matrix = Eigen::MatrixXd::Zero(model.nv(), model.nv());
  nonlinear_effects = Eigen::VectorXd::Zero(model.nv());
  tau = Eigen::VectorXd::Zero(model.nv());
}

void forward_kinematics(const CharacterModel& model, CharacterData& data,
                        const Eigen::VectorXd& q) {
  check_size(model, q, "q");
  for (int i = 0; i < model.nv(); ++i) {
    const auto u = static_cast<size_t>(i);
    const BodySpec& body = model.body(i);
    const int p = body.parent;
    const Eigen::Matrix3d parent_rotation =
        p < 0 ? Eigen::Matrix3d::Identity() : data.rotation[static_cast<size_t>(p)];
    const Eigen::Vector3d parent_position =
        p < 0 ? Eigen::Vector3d::Zero() : data.position[static_cast<size_t>(p)];
    const Eigen::Vector3d axis_world = parent_rotation * body.axis;
    if (body.type == JointType::kRevolute) {
      data.rotation[u] = parent_rotation * Eigen::AngleAxisd(q[i], body.axis).toRotationMatrix();
      data.position[u] = parent_position + parent_rotation * body.offset;
      data.motion_subspace[u] << axis_world, data.position[u].cross(axis_world);
    } else {
      data.rotation[u] = parent_rotation;
      data.position[u] = parent_position + parent_rotation * (body.offset + body.axis * q[i]);
      data.motion_subspace[u] << Eigen::Vector3d::Zero(), axis_world;
    }
    const Eigen::Matrix3d& r = data.rotation[u];
    data.body_inertia[u] = SpatialInertia::from_com(body.mass, data.position[u] + r * body.com,
                                                    r * body.inertia * r.transpose());
  }
}

void forward_kinematics(const CharacterModel& model, CharacterData& data, const Eigen::VectorXd& q,
                        const Eigen::VectorXd& qd) {
  forward_kinematics(model, data, q);
  check_size(model, qd, "qd");
  for (int i = 0; i < model.nv(); ++i) {
    const auto u = static_cast<size_t>(i);
    const int p = model.parent(i);
    const Vector6d& s = data.motion_subspace[u];
    if (p < 0) {
      data.velocity[u] = s * qd[i];
      data.bias_acceleration[u].setZero();
    } else {
      const auto pu = static_cast<size_t>(p);
      data.velocity[u] = data.velocity[pu] + s * qd[i];
      data.bias_acceleration[u] =
          data.bias_acceleration[pu] + cross_motion(data.velocity[u], s) * qd[i];
    }
  }
}

namespace {

// CRBA on the stored position pass (Featherstone 2008, Table 6.2, with every quantity in world
// coordinates so that F needs no transform on the way up).
void crba_from_kinematics(const CharacterModel& model, CharacterData& data) {
  const int nv = model.nv();
  for (int i = 0; i < nv; ++i) {
    data.composite_inertia[static_cast<size_t>(i)] = data.body_inertia[static_cast<size_t>(i)];
  }
  for (int i = nv - 1; i >= 0; --i) {
    const int p = model.parent(i);
    if (p >= 0) {
      data.composite_inertia[static_cast<size_t>(p)] +=
          data.composite_inertia[static_cast<size_t>(i)];
    }
  }
  Eigen::MatrixXd& m = data.mass_matrix;
  m.setZero();
  for (int i = 0; i < nv; ++i) {
    const auto u = static_cast<size_t>(i);
    const Vector6d f = data.composite_inertia[u] * data.motion_subspace[u];
    m(i, i) = data.motion_subspace[u].dot(f);
    for (int j = model.parent(i); j >= 0; j = model.parent(j)) {
      m(i, j) = data.motion_subspace[static_cast<size_t>(j)].dot(f);
      m(j, i) = m(i, j);
    }
  }
}

}  // namespace

const Eigen::MatrixXd& crba(const CharacterModel& model, CharacterData& data,
                            const Eigen::VectorXd& q) {
  forward_kinematics(model, data, q);
  crba_from_kinematics(model, data);
  return data.mass_matrix;
}

const Eigen::VectorXd& rnea(const CharacterModel& model, CharacterData& data,
                            const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                            const Eigen::VectorXd& qdd) {
  check_size(model, qdd, "qdd");
  forward_kinematics(model, data, q, qd);
  const Vector6d a_gravity = gravity_acceleration(model);
  for (int i = 0; i < model.nv(); ++i) {
    const auto u = static_cast<size_t>(i);
    const int p = model.parent(i);
    const Vector6d& parent_acceleration =
        p < 0 ? a_gravity : data.acceleration[static_cast<size_t>(p)];
    const Vector6d velocity_term =
        p < 0 ? Vector6d::Zero()
              : Vector6d(cross_motion(data.velocity[u], data.motion_subspace[u]) * qd[i]);
    data.acceleration[u] = parent_acceleration + data.motion_subspace[u] * qdd[i] + velocity_term;
  }
  backward_pass(model, data, true, data.tau);
  return data.tau;
}

const Eigen::VectorXd& nonlinear_effects(const CharacterModel& model, CharacterData& data,
                                         const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  forward_kinematics(model, data, q, qd);
  const Vector6d a_gravity = gravity_acceleration(model);
  // With q̈ = 0 the acceleration of body i is its bias acceleration plus the uniform gravity term.
  for (size_t u = 0; u < data.acceleration.size(); ++u) {
    data.acceleration[u] = data.bias_acceleration[u] + a_gravity;
  }
  backward_pass(model, data, true, data.nonlinear_effects);
  return data.nonlinear_effects;
}

void compute_all_terms(const CharacterModel& model, CharacterData& data, const Eigen::VectorXd& q,
                       const Eigen::VectorXd& qd) {
  nonlinear_effects(model, data, q, qd);
  crba_from_kinematics(model, data);
}

void point_jacobian(const CharacterModel& model, const CharacterData& data, int body,
                    const Eigen::Vector3d& point_world, Eigen::Ref<Eigen::MatrixXd> jacobian) {
  MP_CHECK(jacobian.rows() == 3 && jacobian.cols() == model.nv(), "point Jacobian must be 3 × nv");
  jacobian.setZero();
  // Linear velocity of the point for a unit rate of joint j: v_O + ω × p (world Plücker
  // coordinates).
  for (int j = body; j >= 0; j = model.parent(j)) {
    const Vector6d& s = data.motion_subspace[static_cast<size_t>(j)];
    jacobian.col(j) = s.tail<3>() + s.head<3>().cross(point_world);
  }
}

Eigen::Vector3d point_velocity(const CharacterData& data, int body,
                               const Eigen::Vector3d& point_world) {
  const Vector6d& v = data.velocity[static_cast<size_t>(body)];
  return v.tail<3>() + v.head<3>().cross(point_world);
}

Eigen::Vector3d point_bias_acceleration(const CharacterData& data, int body,
                                        const Eigen::Vector3d& point_world) {
  const Vector6d& a = data.bias_acceleration[static_cast<size_t>(body)];
  const Vector6d& v = data.velocity[static_cast<size_t>(body)];
  const Eigen::Vector3d point_vel = v.tail<3>() + v.head<3>().cross(point_world);
  return a.tail<3>() + a.head<3>().cross(point_world) + v.head<3>().cross(point_vel);
}

Eigen::Vector3d center_of_mass(const CharacterModel& model, const CharacterData& data) {
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (const auto& inertia : data.body_inertia) moment += inertia.first_moment;
  return model.total_mass() > 0 ? Eigen::Vector3d(moment / model.total_mass())
                                : Eigen::Vector3d::Zero();
}

void com_jacobian(const CharacterModel& model, const CharacterData& data,
                  Eigen::Ref<Eigen::MatrixXd> jacobian) {
  MP_CHECK(jacobian.rows() == 3 && jacobian.cols() == model.nv(), "COM Jacobian must be 3 × nv");
  jacobian.setZero();
  Eigen::MatrixXd body_jacobian(3, model.nv());
  for (int i = 0; i < model.nv(); ++i) {
    const SpatialInertia& inertia = data.body_inertia[static_cast<size_t>(i)];
    if (inertia.mass <= 0) continue;
    point_jacobian(model, data, i, inertia.first_moment / inertia.mass, body_jacobian);
    jacobian += inertia.mass * body_jacobian;
  }
  if (model.total_mass() > 0) jacobian /= model.total_mass();
}

}  // namespace mp::physics
