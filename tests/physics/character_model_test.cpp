// Character construction (docs/physics.md §3): layout, masses, COMs, inertias, rest-pose FK,
// validation.
#include "physics/character_model.h"

#include <gtest/gtest.h>

#include <string>

#include "core/error.h"
#include "core/random.h"
#include "physics/dynamics.h"
#include "physics/euler.h"
#include "physics/physics_fixtures.h"

namespace mp::physics {
namespace {

using testing::test_character;

TEST(CharacterModel, HasPipLayout) {
  const auto& model = test_character();
  ASSERT_EQ(model.nv(), 75);
  EXPECT_EQ(model.joint_first_dof(0), 3);
  EXPECT_EQ(model.joint_first_dof(1), 6);    // triple 0: left hip
  EXPECT_EQ(model.joint_first_dof(3), 30);   // triple 8: spine1
  EXPECT_EQ(model.joint_first_dof(13), 39);  // triple 11: left collar
  EXPECT_EQ(model.joint_first_dof(12), 69);  // triple 21: neck
  EXPECT_EQ(model.joint_first_dof(15), 72);  // triple 22: head
  for (int j = 0; j < kNumSmplJoints; ++j) {
    EXPECT_EQ(model.joint_body(j), model.joint_first_dof(j) + 2);
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(model.body(i).type, JointType::kPrismatic);
  for (int i = 3; i < 75; ++i) {
    EXPECT_EQ(model.body(i).type, JointType::kRevolute);
    EXPECT_EQ(model.body(i).axis, Eigen::Vector3d::Unit(i % 3));  // x, y, z within each triple
  }
}

TEST(CharacterModel, HasPipMassDistribution) {
  // 40 kg of segments and pelvis (docs/physics.md §3.3) + 46 virtual + 23 joint-centre + 4
  // foot-marker links of 1e-5 kg = 40.00073 kg (PIP: 40.00074).
  const auto& model = test_character();
  EXPECT_NEAR(model.total_mass(), 40.00073, 1e-12);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(model.body(i).mass, 0) << "root body " << i;
  EXPECT_NEAR(model.body(model.joint_body(0)).mass, 17, 1e-12);
  EXPECT_NEAR(model.body(model.joint_body(1)).mass, 2 + 1e-5, 1e-12);
  EXPECT_NEAR(model.body(model.joint_body(20)).mass, 0.5 + 1e-5, 1e-12);
  EXPECT_NEAR(model.body(model.joint_body(10)).mass, 3e-5, 1e-15);  // joint link + toe + heel
  EXPECT_NEAR(model.body(model.joint_body(15)).mass, 1e-5, 1e-15);
  // Virtual bodies of a triple: 1e-5 kg with 0.1·I₃ at the joint centre (docs/physics.md §3.2).
  const BodySpec& virtual_body = model.body(model.joint_first_dof(4));
  EXPECT_EQ(virtual_body.mass, 1e-5);
  EXPECT_EQ(virtual_body.inertia, 0.1 * Eigen::Matrix3d::Identity());
}

TEST(CharacterModel, MergesLinksByParallelAxisTheorem) {
  // Pelvis body: 15 kg at the centre + 2 kg at the middle of pelvis → spine1; COM = (2/17)·d,
  // d = 0.5·(j3 − j0); inertia = 2·0.1·I₃ + Σ m_k·(|r_k|²·I − r_k·r_kᵀ) about that COM.
  const auto& model = test_character();
  const RestJoints rest = builtin_rest_joints();
  const Eigen::Vector3d d = 0.5 * (rest.row(3) - rest.row(0)).transpose();
  const BodySpec& pelvis = model.body(model.joint_body(0));
  const Eigen::Vector3d com = 2.0 / 17 * d;
  EXPECT_LT((pelvis.com - com).norm(), 1e-14);
  auto term = [](double m, const Eigen::Vector3d& r) {
    return Eigen::Matrix3d(m * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose()));
  };
  const Eigen::Matrix3d inertia =
      0.2 * Eigen::Matrix3d::Identity() + term(15, -com) + term(2, d - com);
  EXPECT_LT((pelvis.inertia - inertia).cwiseAbs().maxCoeff(), 1e-14);
  // Upper arm COM one third of the way to the elbow (docs/physics.md §3.4).
  const BodySpec& shoulder = model.body(model.joint_body(16));
  const Eigen::Vector3d arm = (rest.row(18) - rest.row(16)).transpose();
  EXPECT_LT((shoulder.com - (1.0 / (1 + 1e-5)) * arm / 3).norm(), 1e-12);
}

TEST(CharacterModel, RestPoseForwardKinematicsPlacesBodiesAtRestJoints) {
  // FK at q = 0 puts joint_body(j)'s origin at rest joint j (docs/physics.md §3.1), also when the
  // input's root is not at the origin (it is shifted there).
  RestJoints rest = builtin_rest_joints();
  rest.rowwise() += Eigen::RowVector3d(0.3, 1.1, -0.2);
  const CharacterModel model = build_character_model(rest, kSmplParents);
  CharacterData data(model);
  forward_kinematics(model, data, Eigen::VectorXd::Zero(75));
  for (int j = 0; j < kNumSmplJoints; ++j) {
    const Eigen::Vector3d expected = (rest.row(j) - rest.row(0)).transpose();
    EXPECT_LT((data.position[static_cast<size_t>(model.joint_body(j))] - expected).norm(), 1e-14)
        << "joint " << j;
  }
}

TEST(CharacterModel, TripleOrientationIsIntrinsicXyz) {
  // R_parentᵀ·R_j = Rx(a)·Ry(b)·Rz(c) of the triple's angles (docs/physics.md §9 item 8).
  const auto& model = test_character();
  CharacterData data(model);
  core::Random rng(3);
  const Eigen::VectorXd q = testing::random_q(rng);
  forward_kinematics(model, data, q);
  EXPECT_LT((data.rotation[static_cast<size_t>(model.joint_body(0))] -
             euler_xyz_to_matrix(q.segment<3>(3)))
                .norm(),
            1e-14);
  for (int j = 1; j < kNumSmplJoints; ++j) {
    const auto& parent =
        data.rotation[static_cast<size_t>(model.joint_body(kSmplParents[static_cast<size_t>(j)]))];
    const Eigen::Matrix3d local =
        parent.transpose() * data.rotation[static_cast<size_t>(model.joint_body(j))];
    EXPECT_LT((local - euler_xyz_to_matrix(q.segment<3>(model.joint_first_dof(j)))).norm(), 1e-13)
        << "joint " << j;
  }
}

TEST(CharacterModel, RejectsNonSmplTree) {
  std::array<int, kNumSmplJoints> parents = kSmplParents;
  parents[15] = 9;
  try {
    build_character_model(builtin_rest_joints(), parents);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("parents[15]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected 12, found 9"), std::string::npos) << e.what();
  }
}

TEST(CharacterModel, RejectsNonFiniteRestJoints) {
  RestJoints rest = builtin_rest_joints();
  rest(4, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(build_character_model(rest, kSmplParents), Error);
}

TEST(CharacterOptions, RejectsNegativeMassAndBadFraction) {
  CharacterOptions options;
  options.segment_mass_kg[4] = -1;
  try {
    options.validate();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("segment_mass_kg[4] = -1"), std::string::npos) << e.what();
  }
  options = CharacterOptions();
  options.segment_com_fraction[16] = 1.5;
  EXPECT_THROW(options.validate(), Error);
}

TEST(CharacterModel, FromBodiesRejectsChildBeforeParentAndNonUnitAxis) {
  BodySpec a, b;
  b.parent = 1;
  EXPECT_THROW(CharacterModel::from_bodies({a, b}), Error);
  a.axis = Eigen::Vector3d(1, 1, 0);
  EXPECT_THROW(CharacterModel::from_bodies({a}), Error);
}

TEST(CharacterModel, ScalesWithConfigurableMasses) {
  CharacterOptions options;
  options.joint_mass_kg[0] = 25;  // a heavier pelvis: +10 kg
  const CharacterModel model = build_character_model(builtin_rest_joints(), kSmplParents, options);
  EXPECT_NEAR(model.total_mass(), 50.00073, 1e-12);
}

}  // namespace
}  // namespace mp::physics
