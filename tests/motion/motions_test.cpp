// Generated motions: declared length and rate, AMASS conventions, planted feet, plausible speeds,
// ballistic flight, determinism, and the written library read back.
#include "motion/motions.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <set>
#include <vector>

#include "body/body_model.h"
#include "body/forward_kinematics.h"
#include "core/constants.h"
#include "core/error.h"
#include "core/rotations.h"

namespace mp::motion {
namespace {

MotionClipSpec clip(MotionKind kind, double duration_s, double fps) {
  return {"test_clip", kind, duration_s, fps, "S1"};
}

// World joints (y up, m) of a generated clip through the AMASS reader's conversion and the
// built-in body's FK, as IMU synthesis sees them.
struct World {
  at::Tensor joints;  // [T,24,3] float64
  at::Tensor tran;    // [T,3]
  double fps;
};

World to_world(const data::AmassMotion& motion) {
  data::AmassConversionOptions options;
  options.target_fps = motion.mocap_framerate;
  const data::SmplSequence seq = data::convert_amass(motion, options);
  const auto model = body::BodyModel::builtin();
  const auto rest = body::rest_shape(*model, at::Tensor()).joints;
  const auto fk = body::forward_kinematics(seq.local_rot.to(at::kDouble), rest.to(at::kDouble),
                                           seq.tran.to(at::kDouble));
  return {fk.joints, seq.tran.to(at::kDouble), seq.fps};
}

// Height of the foot joints (10, 11) above the floor when standing flat: the built-in body's
// forefoot is 2.5 cm thick there.
constexpr double kFootJointHeight = 0.025;

struct FootStats {
  // m/s, horizontal, over frames with the foot joint within 3 mm of its flat-standing height
  double mean_contact_speed = 0;
  int64_t contact_frames = 0;
  double min_lowest = 1e9, max_lowest = -1e9;  // m, lower foot joint height per frame
};

FootStats foot_stats(const World& w) {
  FootStats s;
  const auto j = w.joints.accessor<double, 3>();
  double speed_sum = 0;
  for (int64_t f = 0; f < j.size(0); ++f) {
    const double lowest = std::min(j[f][10][1], j[f][11][1]);
    s.min_lowest = std::min(s.min_lowest, lowest);
    s.max_lowest = std::max(s.max_lowest, lowest);
    if (f == 0) continue;
    for (int k : {10, 11}) {
      const double on_floor = kFootJointHeight + 0.003;
      if (j[f][k][1] < on_floor && j[f - 1][k][1] < on_floor) {
        speed_sum += std::hypot(j[f][k][0] - j[f - 1][k][0], j[f][k][2] - j[f - 1][k][2]) * w.fps;
        ++s.contact_frames;
      }
    }
  }
  s.mean_contact_speed =
      s.contact_frames > 0 ? speed_sum / static_cast<double>(s.contact_frames) : 0;
  return s;
}

// Largest horizontal distance a foot joint covers during one stretch (>= 5 frames) on the floor
// (within 3 mm of its flat-standing height), m: a sliding stance foot shows up here.
double max_contact_drift(const World& w) {
  const auto j = w.joints.accessor<double, 3>();
  const int64_t frames = j.size(0);
  double worst = 0;
  for (int k : {10, 11}) {
    int64_t start = -1;
    for (int64_t f = 0; f <= frames; ++f) {
      const bool on = f < frames && j[f][k][1] < kFootJointHeight + 0.003;
      if (on && start < 0) start = f;
      if (!on && start >= 0) {
        if (f - start >= 5) {
          worst = std::max(
              worst, std::hypot(j[f - 1][k][0] - j[start][k][0], j[f - 1][k][2] - j[start][k][2]));
        }
        start = -1;
      }
    }
  }
  return worst;
}

// Mean horizontal pelvis speed over windows of `window_s`, m/s (path speed, robust to turns).
double path_speed(const World& w, double window_s) {
  const auto t = w.tran.accessor<double, 2>();
  const int64_t step = std::max<int64_t>(1, std::llround(window_s * w.fps));
  double length = 0;
  int64_t last = 0;
  for (int64_t f = step; f < t.size(0); f += step) {
    length += std::hypot(t[f][0] - t[f - step][0], t[f][2] - t[f - step][2]);
    last = f;
  }
  return length / (static_cast<double>(last) / w.fps);
}

TEST(DefaultMotionLibrary, CoversTheActivitiesForAFewMinutesAtSeveralRates) {
  const auto library = default_motion_library();
  double total_s = 0;
  std::set<double> rates;
  std::set<std::string> names;
  std::set<MotionKind> kinds;
  for (const auto& spec : library) {
    total_s += spec.duration_s;
    rates.insert(spec.fps);
    names.insert(spec.name);
    kinds.insert(spec.kind);
  }
  EXPECT_GE(total_s, 180);
  EXPECT_LE(total_s, 400);
  EXPECT_EQ(rates, (std::set<double>{60, 100, 120}));
  EXPECT_EQ(names.size(), library.size());
  EXPECT_EQ(kinds.size(), 10u);  // every MotionKind
}

TEST(GenerateMotion, HasTheDeclaredLengthRateAndAmassLayout) {
  const auto m = generate_motion(clip(MotionKind::kWalking, 2.5, 60), 1);
  EXPECT_EQ(m.poses.sizes(), (std::vector<int64_t>{150, 156}));  // 2.5 s · 60 Hz
  EXPECT_EQ(m.trans.sizes(), (std::vector<int64_t>{150, 3}));
  EXPECT_EQ(m.betas.sizes(), (std::vector<int64_t>{16}));
  EXPECT_EQ(m.poses.scalar_type(), at::kDouble);
  EXPECT_EQ(m.trans.scalar_type(), at::kDouble);
  EXPECT_EQ(m.mocap_framerate, 60);
  EXPECT_EQ(m.gender, "neutral");
  // Hand joints 22-51 are zero (SMPL+H layout, docs/formats.md §1.5).
  EXPECT_EQ(m.poses.narrow(1, 66, 90).abs().max().item<double>(), 0.0);
  const auto m120 = generate_motion(clip(MotionKind::kJumping, 1.0, 120), 1);
  EXPECT_EQ(m120.poses.size(0), 120);
  EXPECT_EQ(m120.mocap_framerate, 120);
}

TEST(GenerateMotion, UsesTheAmassZUpConvention) {
  // Standing: trans z (up in AMASS) is the pelvis height, ~0.96 m; the body's up axis, SMPL +y
  // rotated by the root orientation, is AMASS +z (docs/formats.md §1.4).
  const auto m = generate_motion(clip(MotionKind::kStandingStill, 2, 60), 3);
  const auto trans = m.trans;
  EXPECT_NEAR(trans.select(1, 2).mean().item<double>(), 0.9625, 0.02);
  const auto root = core::axis_angle_to_matrix(m.poses.narrow(1, 0, 3));  // [T,3,3]
  const auto up = root.select(2, 1);                                      // R·e_y
  EXPECT_GT(up.select(1, 2).min().item<double>(), 0.99);
}

TEST(GenerateMotion, WalkingKeepsTheStanceFootPlanted) {
  const World w = to_world(generate_motion(clip(MotionKind::kWalking, 12, 60), 7));
  const FootStats s = foot_stats(w);
  EXPECT_GT(s.contact_frames, 200);
  EXPECT_LT(s.mean_contact_speed, 0.02);   // m/s
  EXPECT_LT(max_contact_drift(w), 0.015);  // m per step
  // The lower foot stays on the floor (no flight, no sinking).
  EXPECT_GT(s.min_lowest, kFootJointHeight - 0.005);
  EXPECT_LT(s.max_lowest, kFootJointHeight + 0.005);
}

TEST(GenerateMotion, WalkingAdvancesAtAWalkingSpeed) {
  const World w = to_world(generate_motion(clip(MotionKind::kWalking, 12, 60), 7));
  const double speed = path_speed(w, 1.0);
  EXPECT_GT(speed, 0.8);
  EXPECT_LT(speed, 1.8);
}

TEST(GenerateMotion, JoggingIsFasterThanWalkingAndLeavesTheGround) {
  const World w = to_world(generate_motion(clip(MotionKind::kJogging, 8, 60), 7));
  const double speed = path_speed(w, 1.0);
  EXPECT_GT(speed, 1.8);
  EXPECT_LT(speed, 4.5);
  const FootStats s = foot_stats(w);
  EXPECT_GT(s.max_lowest, kFootJointHeight + 0.01);  // both feet off the ground between steps
  EXPECT_LT(s.mean_contact_speed, 0.02);
  EXPECT_LT(max_contact_drift(w), 0.015);
}

TEST(GenerateMotion, HopsKeepTheFeetPlantedWhileOnTheGround) {
  for (MotionKind kind : {MotionKind::kJumping, MotionKind::kJumpingJacks}) {
    const World w = to_world(generate_motion(clip(kind, 8, 60), 9));
    const FootStats s = foot_stats(w);
    EXPECT_GT(s.contact_frames, 300) << static_cast<int>(kind);
    EXPECT_LT(max_contact_drift(w), 0.005) << static_cast<int>(kind);
    EXPECT_LT(s.mean_contact_speed, 0.01) << static_cast<int>(kind);
    EXPECT_GT(s.min_lowest, kFootJointHeight - 0.005) << static_cast<int>(kind);
  }
}

TEST(GenerateMotion, JumpingHasBallisticFlight) {
  const World w = to_world(generate_motion(clip(MotionKind::kJumping, 8, 120), 5));
  const auto j = w.joints.accessor<double, 3>();
  const auto t = w.tran.accessor<double, 2>();
  // Longest run of frames with both feet clearly off the floor.
  int64_t run = 0, longest = 0, longest_end = 0;
  for (int64_t f = 0; f < j.size(0); ++f) {
    const bool up = std::min(j[f][10][1], j[f][11][1]) > kFootJointHeight + 0.05;
    run = up ? run + 1 : 0;
    if (run > longest) {
      longest = run;
      longest_end = f;
    }
  }
  EXPECT_GT(static_cast<double>(longest) / w.fps, 0.2);  // s
  // In the air the pelvis falls freely: second difference of its height = -g.
  const int64_t mid = longest_end - longest / 2;
  const double acc = (t[mid + 1][1] - 2 * t[mid][1] + t[mid - 1][1]) * w.fps * w.fps;
  EXPECT_NEAR(acc, -9.81, 0.05);
}

TEST(GenerateMotion, StationaryClipsKeepTheFeetInPlace) {
  for (MotionKind kind : {MotionKind::kSquats, MotionKind::kSittingDown, MotionKind::kArmWaving,
                          MotionKind::kStandingStill}) {
    const World w = to_world(generate_motion(clip(kind, 10, 60), 2));
    const auto j = w.joints.accessor<double, 3>();
    const int64_t last = j.size(0) - 1;
    for (int k : {10, 11}) {
      const double drift = std::hypot(j[last][k][0] - j[0][k][0], j[last][k][2] - j[0][k][2]);
      EXPECT_LT(drift, 0.02) << static_cast<int>(kind) << " foot " << k;
    }
    const FootStats s = foot_stats(w);
    EXPECT_GT(s.min_lowest, kFootJointHeight - 0.01) << static_cast<int>(kind);
    EXPECT_LT(s.max_lowest, kFootJointHeight + 0.01) << static_cast<int>(kind);
  }
}

TEST(GenerateMotion, SquatsAndSittingLowerThePelvis) {
  for (MotionKind kind : {MotionKind::kSquats, MotionKind::kSittingDown}) {
    const World w = to_world(generate_motion(clip(kind, 10, 60), 2));
    const auto height = w.tran.select(1, 1);
    EXPECT_GT(height.max().item<double>(), 0.93) << static_cast<int>(kind);
    EXPECT_LT(height.min().item<double>(), 0.65) << static_cast<int>(kind);
  }
}

TEST(GenerateMotion, TurningClipsChangeTheHeading) {
  for (MotionKind kind : {MotionKind::kWalkingTurns, MotionKind::kTurningInPlace}) {
    const World w = to_world(generate_motion(clip(kind, 15, 120), 4));
    EXPECT_LT(max_contact_drift(w), 0.015) << static_cast<int>(kind);  // pivots, no sliding
    // Heading = direction of the left-to-right hip axis in the horizontal plane, unwrapped.
    const auto j = w.joints.accessor<double, 3>();
    double turned = 0, previous = 0;
    for (int64_t f = 0; f < j.size(0); ++f) {
      const double heading = std::atan2(j[f][1][2] - j[f][2][2], j[f][1][0] - j[f][2][0]);
      if (f > 0) turned += std::abs(std::remainder(heading - previous, 2 * core::kPi));
      previous = heading;
    }
    EXPECT_GT(turned, core::kPi / 2) << static_cast<int>(kind);
  }
}

TEST(GenerateMotion, IsDeterministicForASeed) {
  const auto spec = clip(MotionKind::kWalkingTurns, 5, 60);
  const auto a = generate_motion(spec, 11), b = generate_motion(spec, 11),
             c = generate_motion(spec, 12);
  EXPECT_TRUE(at::equal(a.poses, b.poses));
  EXPECT_TRUE(at::equal(a.trans, b.trans));
  EXPECT_FALSE(at::equal(a.poses, c.poses));
}

// Frames of the default library under seed 42 as `mobileposer motions` wrote them before the
// generator was split into detail/ files; the generator is deterministic, so any change to a gait,
// keyframe, IK or translation step moves these. Tolerance 1e-9 (m, rad) allows rounding only.
TEST(GenerateMotion, ReproducesPinnedFramesOfTheDefaultLibrary) {
  struct Pinned {
    const char* name;
    int64_t frame;
    std::array<double, 3> trans, root, left_hip;
  };
  const std::vector<Pinned> pinned = {
      {"walking",
       1000,
       {-13.629324727301514, -11.399117303286745, 0.9389266107073126},
       {1.5322578623930974, -0.6367364881488123, -0.6563909274388094},
       {-0.6793236831418371, 0.06586276054010799, 0.09889782279192325}},
      {"jumping",
       1500,
       {-1.5687594038633013, 0.09634654511639891, 1.089141141195999},
       {1.2045018420057378, -1.280746722752188, -1.2368027335327358},
       {-0.1951733728254358, 0.0, 0.0}},
      {"jumping_jacks",
       500,
       {0.1871623886729679, 0.024662094124587045, 1.0227448229064657},
       {1.255296155622263, -1.2026622189602352, -1.1613974047344666},
       {-0.06387664952663578, 0.006110877942708277, 0.19068784392391402}},
      {"sitting_down",
       900,
       {0.34977848239317627, -0.14680827182078543, 0.5817637315906289},
       {1.030142908628325, -1.546308981922639, -1.4575459544653127},
       {-1.5707905345390778, 4.3508681275836476e-05, 4.35081091942904e-05}},
  };
  const auto library = default_motion_library();
  for (const auto& p : pinned) {
    const auto spec = std::find_if(library.begin(), library.end(),
                                   [&](const MotionClipSpec& s) { return s.name == p.name; });
    ASSERT_NE(spec, library.end()) << p.name;
    const data::AmassMotion motion = generate_motion(*spec, 42);
    const auto trans = motion.trans[p.frame];
    const auto poses = motion.poses[p.frame];
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(trans[i].item<double>(), p.trans[i], 1e-9) << p.name << " trans " << i;
      EXPECT_NEAR(poses[i].item<double>(), p.root[i], 1e-9) << p.name << " root " << i;
      EXPECT_NEAR(poses[3 + i].item<double>(), p.left_hip[i], 1e-9) << p.name << " hip " << i;
    }
  }
}

TEST(GenerateMotion, RejectsNonPositiveDurationAndRate) {
  EXPECT_THROW(generate_motion(clip(MotionKind::kWalking, 0, 60), 0), mp::Error);
  EXPECT_THROW(generate_motion(clip(MotionKind::kWalking, 1, -60), 0), mp::Error);
}

TEST(MotionsOptions, RejectsBadValues) {
  MotionsOptions o;
  o.duration_scale = 0;
  try {
    o.validate();
    FAIL() << "expected an error";
  } catch (const mp::Error& e) {
    EXPECT_EQ(e.kind(), mp::Error::Kind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("motions.duration_scale"), std::string::npos);
  }
  o = MotionsOptions();
  o.clips = {"moonwalk"};
  EXPECT_THROW(o.validate(), mp::Error);
  o = MotionsOptions();
  o.fps = {0};
  EXPECT_THROW(o.validate(), mp::Error);
  o = MotionsOptions();
  o.sub_dataset = "a/b";
  EXPECT_THROW(o.validate(), mp::Error);
}

TEST(WriteMotionLibrary, WritesAmassFilesThatReadBack) {
  const std::string out = testing::TempDir() + "/motions_library_test";
  std::filesystem::remove_all(out);
  MotionsOptions o;
  o.duration_scale = 0.05;  // 0.75-1.5 s clips
  o.clips = {"walking", "jumping", "standing_still"};
  const MotionsSummary s = write_motion_library(out, o);
  ASSERT_EQ(s.clips, 3);
  ASSERT_EQ(s.files.size(), 3u);
  EXPECT_EQ(s.files[0], out + "/Generated/S1/walking_poses.npz");
  EXPECT_EQ(s.files[2], out + "/Generated/S3/standing_still_poses.npz");
  int64_t frames = 0;
  for (const auto& path : s.files) {
    const data::AmassMotion m = data::read_amass_npz(path);
    frames += m.poses.size(0);
  }
  EXPECT_EQ(frames, s.frames);
  // walking 1.5 s · 60 Hz + jumping 1 s · 120 Hz + standing 1.5 s · 100 Hz
  EXPECT_EQ(s.frames, 90 + 120 + 150);
  EXPECT_NEAR(s.duration_s, 4.0, 1e-9);
  const data::AmassMotion back = data::read_amass_npz(s.files[1]);
  const data::AmassMotion direct =
      generate_motion({"jumping", MotionKind::kJumping, 1.0, 120, "S2"}, 0);
  EXPECT_TRUE(at::allclose(back.poses, direct.poses));
  EXPECT_TRUE(at::allclose(back.trans, direct.trans));
  EXPECT_EQ(back.mocap_framerate, 120);
  EXPECT_EQ(back.gender, "neutral");
}

TEST(WriteMotionLibrary, WritesEachClipOncePerRequestedRate) {
  const std::string out = testing::TempDir() + "/motions_rates_test";
  std::filesystem::remove_all(out);
  MotionsOptions o;
  o.duration_scale = 0.02;
  o.clips = {"squats"};
  o.fps = {60, 120};
  const MotionsSummary s = write_motion_library(out, o);
  ASSERT_EQ(s.files.size(), 2u);
  EXPECT_EQ(s.files[0], out + "/Generated/S2/squats_60hz_poses.npz");
  EXPECT_EQ(data::read_amass_npz(s.files[1]).mocap_framerate, 120);
}

}  // namespace
}  // namespace mp::motion
