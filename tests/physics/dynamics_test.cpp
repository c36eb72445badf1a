// Dynamics invariants of docs/physics.md §9 items 1–7 on the character, and closed forms on
// pendulums.
#include "physics/dynamics.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "core/constants.h"
#include "core/random.h"
#include "physics/physics_fixtures.h"

namespace mp::physics {
namespace {

using testing::random_q;
using testing::random_vector;
using testing::test_character;

constexpr double kG = 9.81;

// Random states, every third one with the middle Euler angle of every joint triple at ±π/2 (gimbal
// lock, docs/physics.md §6.1); the root triple is left alone (see RootGimbalLockLeavesOneZeroMode).
Eigen::VectorXd test_q(core::Random& rng, int i) {
  Eigen::VectorXd q = random_q(rng);
  if (i % 3 == 2) {
    for (int k = 7; k < kNumCharacterDofs; k += 3) q[k] = (k % 2 ? 1 : -1) * (core::kPi / 2);
  }
  return q;
}

TEST(Crba, MassMatrixIsSymmetricPositiveDefiniteIncludingJointGimbalLock) {
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(1);
  for (int i = 0; i < 9; ++i) {
    const Eigen::MatrixXd m = crba(model, data, test_q(rng, i));
    EXPECT_LT((m - m.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    Eigen::LLT<Eigen::MatrixXd> llt(m);
    EXPECT_EQ(llt.info(), Eigen::Success) << "state " << i;
    // The 0.1·I₃ inertia of the virtual link on each triple's first body keeps M away from singular
    // when the triple's x and z axes align (docs/physics.md §3.5).
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m).eigenvalues().minCoeff(), 1e-4)
        << "state " << i;
  }
}

TEST(Crba, RootGimbalLockLeavesOneZeroMode) {
  // The root Rx and Ry bodies are massless (docs/physics.md §3.2, as RBDL's single Euler body), so
  // at root b = π/2, where the Rx and Rz axes coincide, q̇ = e₃ − e₅ moves nothing: M·q̇ = 0 and M is
  // only semi-definite. The optimizer's angle rows keep its QP strictly convex regardless (§8.4).
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(12);
  Eigen::VectorXd q = random_q(rng);
  q[4] = core::kPi / 2;
  const Eigen::MatrixXd m = crba(model, data, q);
  Eigen::VectorXd mode = Eigen::VectorXd::Zero(model.nv());
  mode[3] = 1;
  mode[5] = -1;
  EXPECT_LT((m * mode).norm(), 1e-12);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m).eigenvalues().minCoeff(), -1e-12);
}

TEST(Crba, TranslationBlockIsTotalMassTimesIdentity) {
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(2);
  for (int i = 0; i < 5; ++i) {
    const Eigen::MatrixXd m = crba(model, data, test_q(rng, i));
    EXPECT_LT((m.topLeftCorner(3, 3) - model.total_mass() * Eigen::Matrix3d::Identity())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-10);
  }
}

TEST(Crba, TranslationRowsAreTotalMassTimesComJacobian) {
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(3);
  Eigen::MatrixXd j_com(3, model.nv());
  for (int i = 0; i < 5; ++i) {
    const Eigen::MatrixXd m = crba(model, data, test_q(rng, i));
    com_jacobian(model, data, j_com);
    EXPECT_LT((m.topRows(3) - model.total_mass() * j_com).cwiseAbs().maxCoeff(), 1e-10);
  }
}

TEST(ComJacobian, MatchesFiniteDifferencesOfCenterOfMass) {
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(4);
  const Eigen::VectorXd q = random_q(rng);
  Eigen::MatrixXd j_com(3, model.nv());
  forward_kinematics(model, data, q);
  com_jacobian(model, data, j_com);
  const double eps = 1e-6;
  for (int i = 0; i < model.nv(); ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp[i] += eps;
    qm[i] -= eps;
    forward_kinematics(model, data, qp);
    const Eigen::Vector3d cp = center_of_mass(model, data);
    forward_kinematics(model, data, qm);
    const Eigen::Vector3d cm = center_of_mass(model, data);
    EXPECT_LT((j_com.col(i) - (cp - cm) / (2 * eps)).norm(), 1e-8) << "dof " << i;
  }
}

TEST(NonlinearEffects, TranslationRowsAreWeightAtRest) {
  // h[0:3] = (0, 9.81·m, 0) with q̇ = 0 for every q (docs/physics.md §9 item 4).
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(5);
  for (int i = 0; i < 5; ++i) {
    const Eigen::VectorXd h =
        nonlinear_effects(model, data, test_q(rng, i), Eigen::VectorXd::Zero(model.nv()));
    EXPECT_LT((h.head<3>() - Eigen::Vector3d(0, kG * model.total_mass(), 0)).norm(), 1e-9);
  }
}

TEST(NonlinearEffects, GravityPartIsComJacobianTransposeTimesWeight) {
  // h(q, 0) = −m·J_comᵀ·g: the gradient of the potential energy.
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(6);
  Eigen::MatrixXd j_com(3, model.nv());
  for (int i = 0; i < 5; ++i) {
    const Eigen::VectorXd q = test_q(rng, i);
    const Eigen::VectorXd h = nonlinear_effects(model, data, q, Eigen::VectorXd::Zero(model.nv()));
    com_jacobian(model, data, j_com);
    const Eigen::VectorXd expected = -model.total_mass() * j_com.transpose() * model.gravity();
    EXPECT_LT((h - expected).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(NonlinearEffects, TranslationRowsAreMassTimesComBiasAccelerationPlusWeight) {
  // h[0:3] = m·J̇_com·q̇ + (0, 9.81·m, 0); J̇_com·q̇ = d/dε [J_com(q + ε·q̇)·q̇], central differences.
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(7);
  const Eigen::VectorXd q = random_q(rng);
  const Eigen::VectorXd qd = random_vector(rng, model.nv(), 1.0);
  const Eigen::VectorXd h = nonlinear_effects(model, data, q, qd);
  Eigen::MatrixXd j_com(3, model.nv());
  const double eps = 1e-6;
  forward_kinematics(model, data, Eigen::VectorXd(q + eps * qd));
  com_jacobian(model, data, j_com);
  const Eigen::Vector3d vp = j_com * qd;
  forward_kinematics(model, data, Eigen::VectorXd(q - eps * qd));
  com_jacobian(model, data, j_com);
  const Eigen::Vector3d vm = j_com * qd;
  const Eigen::Vector3d expected =
      model.total_mass() * (vp - vm) / (2 * eps) + Eigen::Vector3d(0, kG * model.total_mass(), 0);
  EXPECT_LT((h.head<3>() - expected).norm(), 1e-5 * (1 + expected.norm()));
}

TEST(Rnea, DifferenceToBiasForcesIsMassMatrixTimesAcceleration) {
  // RNEA(q, q̇, q̈) − RNEA(q, q̇, 0) = M(q)·q̈ (docs/physics.md §9 item 5).
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(8);
  for (int i = 0; i < 6; ++i) {
    const Eigen::VectorXd q = test_q(rng, i);
    const Eigen::VectorXd qd = random_vector(rng, model.nv(), 2.0);
    const Eigen::VectorXd qdd = random_vector(rng, model.nv(), 10.0);
    const Eigen::VectorXd tau = rnea(model, data, q, qd, qdd);
    const Eigen::VectorXd h = nonlinear_effects(model, data, q, qd);
    const Eigen::MatrixXd m = crba(model, data, q);
    EXPECT_LT((tau - h - m * qdd).cwiseAbs().maxCoeff(), 1e-9 * (1 + tau.cwiseAbs().maxCoeff()))
        << "state " << i;
  }
}

TEST(Rnea, SatisfiesSkewSymmetryOfMassMatrixDerivative) {
  // q̇ᵀ·Ṁ·q̇ = 2·q̇ᵀ·(h(q, q̇) − h(q, 0)), Ṁ by central differences along q̇ (docs/physics.md §9 item
  // 7).
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(9);
  for (int i = 0; i < 4; ++i) {
    const Eigen::VectorXd q = test_q(rng, i);
    const Eigen::VectorXd qd = random_vector(rng, model.nv(), 1.0);
    const double eps = 1e-6;
    const Eigen::MatrixXd mp = crba(model, data, q + eps * qd);
    const Eigen::MatrixXd mm = crba(model, data, q - eps * qd);
    const double lhs = qd.dot((mp - mm) / (2 * eps) * qd);
    const Eigen::VectorXd h_v = nonlinear_effects(model, data, q, qd);
    const Eigen::VectorXd h_0 =
        nonlinear_effects(model, data, q, Eigen::VectorXd::Zero(model.nv()));
    const double rhs = 2 * qd.dot(h_v - h_0);
    EXPECT_NEAR(lhs, rhs, 1e-5 * (1 + std::abs(rhs))) << "state " << i;
  }
}

TEST(PointJacobian, MatchesFiniteDifferencesOfForwardKinematics) {
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(10);
  const Eigen::VectorXd q = random_q(rng);
  forward_kinematics(model, data, q);
  Eigen::MatrixXd jac(3, model.nv());
  for (const int joint : {0, 10, 15, 22, 23}) {
    const int body = model.joint_body(joint);
    const Eigen::Vector3d local(0.1, -0.05,
                                0.1);  // a point fixed in the body, away from its origin
    forward_kinematics(model, data, q);
    point_jacobian(
        model, data, body,
        data.position[static_cast<size_t>(body)] + data.rotation[static_cast<size_t>(body)] * local,
        jac);
    const double eps = 1e-6;
    for (int i = 0; i < model.nv(); ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += eps;
      qm[i] -= eps;
      forward_kinematics(model, data, qp);
      const Eigen::Vector3d pp = data.position[static_cast<size_t>(body)] +
                                 data.rotation[static_cast<size_t>(body)] * local;
      forward_kinematics(model, data, qm);
      const Eigen::Vector3d pm = data.position[static_cast<size_t>(body)] +
                                 data.rotation[static_cast<size_t>(body)] * local;
      EXPECT_LT((jac.col(i) - (pp - pm) / (2 * eps)).norm(), 1e-8)
          << "joint " << joint << " dof " << i;
    }
  }
}

TEST(PointJacobian, VelocityAndBiasAccelerationMatchFiniteDifferences) {
  // ṗ = J·q̇, and J̇·q̇ = d/dε [J(q + ε·q̇)·q̇] at the moved body-fixed point (docs/physics.md §9 item
  // 6).
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(11);
  const Eigen::VectorXd q = random_q(rng);
  const Eigen::VectorXd qd = random_vector(rng, model.nv(), 1.0);
  Eigen::MatrixXd jac(3, model.nv());
  for (const int joint : {0, 11, 20, 15}) {
    const int body = model.joint_body(joint);
    const Eigen::Vector3d local(-0.1, 0.02, 0.1);
    auto point_at = [&](const Eigen::VectorXd& qq) {
      forward_kinematics(model, data, qq, qd);
      return Eigen::Vector3d(data.position[static_cast<size_t>(body)] +
                             data.rotation[static_cast<size_t>(body)] * local);
    };
    const double eps = 1e-6;
    const Eigen::Vector3d p = point_at(q);
    point_jacobian(model, data, body, p, jac);
    const Eigen::Vector3d velocity = point_velocity(data, body, p);
    const Eigen::Vector3d bias = point_bias_acceleration(data, body, p);
    EXPECT_LT((velocity - jac * qd).norm(), 1e-12 * (1 + velocity.norm()));
    const Eigen::Vector3d pp = point_at(q + eps * qd);
    point_jacobian(model, data, body, pp, jac);
    const Eigen::Vector3d vp = jac * qd;
    const Eigen::Vector3d pm = point_at(q - eps * qd);
    point_jacobian(model, data, body, pm, jac);
    const Eigen::Vector3d vm = jac * qd;
    EXPECT_LT((bias - (vp - vm) / (2 * eps)).norm(), 1e-6 * (1 + bias.norm())) << "joint " << joint;
  }
}

// A point mass m at distance l below a revolute joint about z, plus an isotropic inertia i_c.
CharacterModel pendulum(double m, double l, double i_c) {
  BodySpec link;
  link.name = "link";
  link.axis = Eigen::Vector3d::UnitZ();
  link.mass = m;
  link.com = Eigen::Vector3d(0, -l, 0);
  link.inertia = i_c * Eigen::Matrix3d::Identity();
  return CharacterModel::from_bodies({link});
}

TEST(Pendulum, MassAndBiasMatchClosedForm) {
  // M = m·l² + I_c, h = m·g·l·sin θ (no velocity term for one DoF).
  const double m = 2.0, l = 0.7, i_c = 0.05;
  const CharacterModel model = pendulum(m, l, i_c);
  CharacterData data(model);
  for (const double theta : {-2.0, -0.3, 0.0, 0.9, 3.0}) {
    const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, theta);
    EXPECT_NEAR(crba(model, data, q)(0, 0), m * l * l + i_c, 1e-12);
    EXPECT_NEAR(nonlinear_effects(model, data, q, Eigen::VectorXd::Constant(1, 1.7))[0],
                m * kG * l * std::sin(theta), 1e-12);
  }
}

TEST(Pendulum, SmallOscillationFollowsClosedForm) {
  // θ(t) = θ₀·cos(ω·t), ω = sqrt(m·g·l / (m·l² + I_c)); integrating q̈ = −h/M with RK4 over 2 s.
  const double m = 1.5, l = 0.5, i_c = 0.02, theta0 = 1e-3;
  const CharacterModel model = pendulum(m, l, i_c);
  CharacterData data(model);
  auto accel = [&](double th, double thd) {
    const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, th),
                          qd = Eigen::VectorXd::Constant(1, thd);
    return -nonlinear_effects(model, data, q, qd)[0] / crba(model, data, q)(0, 0);
  };
  const double omega = std::sqrt(m * kG * l / (m * l * l + i_c));
  double th = theta0, thd = 0;
  const double dt = 1e-3;
  for (int step = 1; step <= 2000; ++step) {
    const double k1 = thd, l1 = accel(th, thd);
    const double k2 = thd + 0.5 * dt * l1, l2 = accel(th + 0.5 * dt * k1, thd + 0.5 * dt * l1);
    const double k3 = thd + 0.5 * dt * l2, l3 = accel(th + 0.5 * dt * k2, thd + 0.5 * dt * l2);
    const double k4 = thd + dt * l3, l4 = accel(th + dt * k3, thd + dt * l3);
    th += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    thd += dt / 6 * (l1 + 2 * l2 + 2 * l3 + l4);
    // Nonlinearity shifts ω by θ₀²/16 ≈ 6e-8 relative: far below the tolerance.
    if (step % 100 == 0) {
      EXPECT_NEAR(th, theta0 * std::cos(omega * step * dt), 2e-6 * theta0) << "t = " << step * dt;
    }
  }
}

TEST(Pendulum, DoublePendulumMatchesClosedForm) {
  // Point masses m1, m2 on massless links l1, l2, relative angle θ2 (e.g. Spong, Robot Modeling and
  // Control, §7.4): M11 = m1·l1² + m2·(l1² + l2² + 2·l1·l2·cos θ2), M12 = m2·(l2² + l1·l2·cos θ2),
  // M22 = m2·l2²; h1 = −m2·l1·l2·sin θ2·(2·θ̇1·θ̇2 + θ̇2²) + (m1 + m2)·g·l1·sin θ1 + m2·g·l2·sin(θ1 +
  // θ2), h2 = m2·l1·l2·sin θ2·θ̇1² + m2·g·l2·sin(θ1 + θ2).
  const double m1 = 1.3, m2 = 0.8, l1 = 0.6, l2 = 0.45;
  BodySpec a, b;
  a.axis = b.axis = Eigen::Vector3d::UnitZ();
  a.mass = m1;
  a.com = Eigen::Vector3d(0, -l1, 0);
  b.parent = 0;
  b.offset = Eigen::Vector3d(0, -l1, 0);
  b.mass = m2;
  b.com = Eigen::Vector3d(0, -l2, 0);
  const CharacterModel model = CharacterModel::from_bodies({a, b});
  CharacterData data(model);
  const double t1 = 0.7, t2 = -1.1, w1 = 1.3, w2 = -0.4;
  const Eigen::Vector2d q(t1, t2), qd(w1, w2);
  const Eigen::MatrixXd mm = crba(model, data, q);
  const double c2 = std::cos(t2), s2 = std::sin(t2);
  EXPECT_NEAR(mm(0, 0), m1 * l1 * l1 + m2 * (l1 * l1 + l2 * l2 + 2 * l1 * l2 * c2), 1e-12);
  EXPECT_NEAR(mm(0, 1), m2 * (l2 * l2 + l1 * l2 * c2), 1e-12);
  EXPECT_NEAR(mm(1, 1), m2 * l2 * l2, 1e-12);
  const Eigen::VectorXd h = nonlinear_effects(model, data, q, qd);
  EXPECT_NEAR(h[0],
              -m2 * l1 * l2 * s2 * (2 * w1 * w2 + w2 * w2) + (m1 + m2) * kG * l1 * std::sin(t1) +
                  m2 * kG * l2 * std::sin(t1 + t2),
              1e-12);
  EXPECT_NEAR(h[1], m2 * l1 * l2 * s2 * w1 * w1 + m2 * kG * l2 * std::sin(t1 + t2), 1e-12);
}

}  // namespace
}  // namespace mp::physics
