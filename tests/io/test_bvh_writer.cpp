// BVH writer: write -> read round trips for every rotation order, with and without
// position channels, and refusals instead of silent loss.
#include <cmath>
#include <random>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/io/bvh.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

// Root with positions, then one joint per rotation order (each a child of the previous),
// a joint with positions after rotations, and End Sites.
GloveRecording make_glove(int frames, unsigned seed) {
  GloveRecording g;
  g.frame_time_s = 1.0 / 90.0;
  g.source = "synthetic";
  GloveJoint root;
  root.name = "Hips";
  root.offset_P = {0.0, 1.0, 0.0};
  root.channels = {BvhChannel::kXposition, BvhChannel::kYposition, BvhChannel::kZposition,
                   BvhChannel::kZrotation, BvhChannel::kXrotation, BvhChannel::kYrotation};
  g.joints.push_back(root);
  const BvhChannel X = BvhChannel::kXrotation, Y = BvhChannel::kYrotation, Z = BvhChannel::kZrotation;
  const std::vector<std::vector<BvhChannel>> orders = {{X, Y, Z}, {X, Z, Y}, {Y, X, Z},
                                                       {Y, Z, X}, {Z, X, Y}, {Z, Y, X}};
  for (size_t i = 0; i < orders.size(); ++i) {
    GloveJoint j;
    j.name = "LeftHandIndex" + std::to_string(i + 1);
    j.parent = int(g.joints.size()) - 1;
    j.offset_P = {0.03, 0.001 * double(i), -0.002};
    j.channels = orders[i];
    g.joints.push_back(j);
  }
  g.joints.back().end_sites_P = {{0.02, 0.0, 0.0}};
  GloveJoint thumb;
  thumb.name = "LeftHandThumb1";
  thumb.parent = 1;
  thumb.offset_P = {0.01, -0.02, 0.03};
  thumb.channels = {Y, X, Z, BvhChannel::kZposition, BvhChannel::kXposition, BvhChannel::kYposition};
  thumb.end_sites_P = {{0.0, 0.0, 0.04}};
  g.joints.push_back(thumb);
  g.resize(frames);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < frames; ++t) {
    for (int j = 0; j < g.num_joints(); ++j) {
      Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
      q.normalize();
      if (q.w() < 0) q.coeffs() = -q.coeffs();
      double* qo = &g.q_PJ[(size_t(t) * size_t(g.num_joints()) + size_t(j)) * 4];
      core::quat_to_wxyz(q, qo);
      if (g.joints[size_t(j)].has_position_channels()) {
        double* po = &g.p_PJ[(size_t(t) * size_t(g.num_joints()) + size_t(j)) * 3];
        for (int k = 0; k < 3; ++k) po[k] = 0.5 * u(rng);
      }
    }
  }
  return g;
}

void expect_same(const GloveRecording& a, const GloveRecording& b, double rot_tol, double pos_tol) {
  ASSERT_EQ(a.joint_names(), b.joint_names());
  ASSERT_EQ(a.num_frames(), b.num_frames());
  EXPECT_NEAR(a.frame_time_s, b.frame_time_s, 1e-15);
  for (int j = 0; j < a.num_joints(); ++j) {
    EXPECT_EQ(a.joints[size_t(j)].parent, b.joints[size_t(j)].parent);
    EXPECT_EQ(a.joints[size_t(j)].channels, b.joints[size_t(j)].channels);
    EXPECT_TRUE(a.joints[size_t(j)].offset_P.isApprox(b.joints[size_t(j)].offset_P, 1e-9));
    EXPECT_EQ(a.joints[size_t(j)].end_sites_P.size(), b.joints[size_t(j)].end_sites_P.size());
  }
  double worst_rot = 0, worst_pos = 0;
  for (int64_t t = 0; t < a.num_frames(); ++t)
    for (int j = 0; j < a.num_joints(); ++j) {
      worst_rot = std::max(worst_rot, core::rotation_angle_between(a.rotation(t, j), b.rotation(t, j)));
      worst_pos = std::max(worst_pos, (a.translation(t, j) - b.translation(t, j)).cwiseAbs().maxCoeff());
    }
  EXPECT_LE(worst_rot, rot_tol);
  EXPECT_LE(worst_pos, pos_tol);
}

TEST(BvhWriter, RoundTripEveryRotationOrder) {
  const GloveRecording g = make_glove(40, 1);
  validate_glove_recording(g, "synthetic");
  const GloveRecording back = bvh_from_string(bvh_to_string(g), "rt.bvh");
  // 6 decimals of a degree: < 1e-6 deg per angle; centimetres with 6 decimals: 1e-8 m.
  expect_same(g, back, 1e-7, 1e-8);
}

TEST(BvhWriter, RoundTripIsStableOnReRead) {
  const GloveRecording g = make_glove(5, 2);
  const std::string once = bvh_to_string(bvh_from_string(bvh_to_string(g), "a.bvh"));
  const std::string twice = bvh_to_string(bvh_from_string(once, "b.bvh"));
  EXPECT_EQ(once, twice);
}

TEST(BvhWriter, OptionsUnitsAndFile) {
  const GloveRecording g = make_glove(3, 3);
  BvhWriteOptions wo;
  wo.metres_per_unit = 1.0;
  wo.decimals = 9;
  BvhReadOptions ro;
  ro.metres_per_unit = 1.0;
  testing::TempDir dir;
  write_bvh(dir.file("g.bvh"), g, wo);
  expect_same(g, read_bvh(dir.file("g.bvh"), ro), 1e-9, 1e-9);
  const std::string text = bvh_to_string(g, wo);
  EXPECT_NE(text.find("OFFSET 0.000000000 1.000000000 0.000000000"), std::string::npos);
  wo.decimals = 0;
  EXPECT_THROW(bvh_to_string(g, wo), core::InputError);
}

TEST(BvhWriter, TwoRotationChannelsWhenTheRotationFits) {
  GloveRecording g;
  g.frame_time_s = 0.01;
  GloveJoint j;
  j.name = "root";
  j.channels = {BvhChannel::kZrotation, BvhChannel::kXrotation};
  g.joints.push_back(j);
  g.resize(2);
  const double a[3] = {0.7, -0.3, 0.0};
  Eigen::Quaterniond q(core::euler_to_matrix(a, core::EulerOrder::ZXY));
  core::quat_to_wxyz(q, &g.q_PJ[4]);  // frame 1
  const GloveRecording back = bvh_from_string(bvh_to_string(g), "two.bvh");
  EXPECT_LT(core::rotation_angle_between(back.rotation(1, 0), q), 1e-7);
  // A rotation about Y cannot be written with Z and X channels: refused, not dropped.
  core::quat_to_wxyz(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY())), &g.q_PJ[4]);
  try {
    bvh_to_string(g);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 1 joint 'root'"), std::string::npos) << e.what();
  }
}

TEST(BvhWriter, RefusesTranslationWithoutPositionChannels) {
  GloveRecording g = make_glove(2, 4);
  g.p_PJ[(1 * size_t(g.num_joints()) + 2) * 3] += 0.01;  // joint 2 has rotations only
  EXPECT_THROW(bvh_to_string(g), core::InputError);
  GloveRecording h = make_glove(2, 4);
  h.joints[3].name = "bad\nname";
  EXPECT_THROW(bvh_to_string(h), core::InputError);
}

TEST(BvhWriter, WorldRotationsComposeDownTheChain) {
  const GloveRecording g = make_glove(3, 5);
  const std::vector<double> q_WJ = glove_world_rotations(g);
  const size_t J = size_t(g.num_joints());
  for (int64_t t = 0; t < 3; ++t) {
    Eigen::Quaterniond chain = Eigen::Quaterniond::Identity();
    for (int j = 0; j <= 6; ++j) {  // Hips -> LeftHandIndex6 is a single chain
      chain = chain * g.rotation(t, j);
      const Eigen::Quaterniond got = core::quat_from_wxyz(&q_WJ[(size_t(t) * J + size_t(j)) * 4]);
      // Coefficients, not the angle: acos near 1 only resolves ~1e-8 rad.
      const double d = std::min((got.coeffs() - chain.coeffs()).norm(), (got.coeffs() + chain.coeffs()).norm());
      EXPECT_LT(d, 1e-12);
    }
  }
}

}  // namespace
}  // namespace fingertrack::io
