#include "fingertrack/fusion/stream_alignment.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"

namespace fingertrack::fusion {
namespace {

// A smooth, non-periodic hand rotation: angles made of incommensurate sines.
Eigen::Quaterniond hand_rotation(double t) {
  const Eigen::Vector3d w(0.9 * std::sin(1.3 * t) + 0.4 * std::sin(3.7 * t + 0.5),
                          0.7 * std::sin(0.8 * t + 1.0) + 0.3 * std::sin(5.1 * t),
                          0.6 * std::sin(2.2 * t + 2.0) + 0.2 * std::sin(7.3 * t + 0.3));
  return Eigen::Quaterniond(core::exp_so3(w));
}

const Eigen::Vector3d kBody[3] = {{0.0, -0.08, -0.03}, {-0.03, 0.0, 0.0}, {-0.015, -0.087, 0.032}};

// Markers: the three rigid back-of-hand markers plus one fingertip, at `rate` Hz.
MarkerStream make_markers(double rate, double duration, double noise_m, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise_m);
  MarkerStream s;
  s.num_markers = 4;
  const int count = int(duration * rate);
  for (int i = 0; i < count; ++i) {
    const double t = i / rate;
    s.time.push_back(t);
    const Eigen::Matrix3d R = hand_rotation(t).toRotationMatrix();
    const Eigen::Vector3d p(0.1 * std::sin(0.5 * t), 0.2, 1.0 + 0.05 * std::cos(0.7 * t));
    for (int m = 0; m < 4; ++m) {
      const Eigen::Vector3d body = m < 3 ? kBody[m] : Eigen::Vector3d(0.0, -0.18, 0.0);
      const Eigen::Vector3d x = p + R * body + Eigen::Vector3d(n(rng), n(rng), n(rng));
      for (int c = 0; c < 3; ++c) s.p_W.push_back(x[c]);
      s.visible.push_back(1);
    }
  }
  return s;
}

// The glove's hand sensor on a clock lagging the markers: glove time tg shows the hand at
// marker time tg + offset, with a fixed mounting rotation and noise.
OrientationStream make_glove(double rate, double duration, double offset, double noise_rad,
                             uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise_rad);
  const Eigen::Quaterniond mount(core::exp_so3(Eigen::Vector3d(0.2, -0.1, 0.3)));
  OrientationStream s;
  s.num_sensors = 1;
  const int count = int(duration * rate);
  for (int i = 0; i < count; ++i) {
    const double tg = i / rate;
    s.time.push_back(tg);
    const Eigen::Quaterniond q =
        hand_rotation(tg + offset) * mount * Eigen::Quaterniond(core::exp_so3({n(rng), n(rng), n(rng)}));
    s.q_WS.insert(s.q_WS.end(), {q.w(), q.x(), q.y(), q.z()});
  }
  return s;
}

TEST(StreamAlignment, ResampleMarkersInterpolatesOnlyBetweenObservedNeighbours) {
  MarkerStream s;
  s.num_markers = 1;
  s.time = {0.0, 0.01, 0.02, 0.03};
  s.p_W = {0, 0, 0, 1, 0, 0, NAN, NAN, NAN, 3, 0, 0};
  s.visible = {1, 1, 0, 1};
  const MarkerStream r = resample_markers(s, {0.0, 0.005, 0.01, 0.015, 0.025, 0.03, 0.04});
  ASSERT_EQ(r.visible.size(), 7u);
  EXPECT_EQ(r.visible[0], 1);
  EXPECT_DOUBLE_EQ(r.p_W[0], 0.0);
  EXPECT_EQ(r.visible[1], 1);
  EXPECT_NEAR(r.p_W[3], 0.5, 1e-12);
  EXPECT_EQ(r.visible[2], 1);  // on a sample next to a gap: still observed
  EXPECT_NEAR(r.p_W[6], 1.0, 1e-12);
  EXPECT_EQ(r.visible[3], 0);  // between an observed and a missing sample
  EXPECT_TRUE(std::isnan(r.p_W[9]));
  EXPECT_EQ(r.visible[4], 0);
  EXPECT_EQ(r.visible[5], 1);
  EXPECT_EQ(r.visible[6], 0);  // past the end
}

TEST(StreamAlignment, ResampleMarkersWithShift) {
  MarkerStream s;
  s.num_markers = 1;
  s.time = {0.0, 1.0};
  s.p_W = {0, 0, 0, 2, 4, 6};
  s.visible = {1, 1};
  // Session time 10.25 is stream time 0.25.
  const MarkerStream r = resample_markers(s, {10.25}, 10.0);
  ASSERT_EQ(r.visible[0], 1);
  EXPECT_NEAR(r.p_W[0], 0.5, 1e-12);
  EXPECT_NEAR(r.p_W[1], 1.0, 1e-12);
  EXPECT_NEAR(r.p_W[2], 1.5, 1e-12);
}

TEST(StreamAlignment, ResampleOrientationsSlerps) {
  OrientationStream s;
  s.num_sensors = 1;
  s.time = {0.0, 0.1};
  // Stored with a negative w to check the short-way interpolation.
  const Eigen::Quaterniond b(Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitZ()));
  s.q_WS = {1, 0, 0, 0, -b.w(), -b.x(), -b.y(), -b.z()};
  const ResampledOrientations r = resample_orientations(s, {0.025, 0.05, 0.2});
  EXPECT_EQ(r.covered[0], 1);
  EXPECT_EQ(r.covered[2], 0);
  const Eigen::Quaterniond q1 = core::quat_from_wxyz(&r.stream.q_WS[0]);
  const Eigen::Quaterniond q2 = core::quat_from_wxyz(&r.stream.q_WS[4]);
  EXPECT_NEAR(core::rotation_angle_between(q1, Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()))), 0, 1e-9);
  EXPECT_NEAR(core::rotation_angle_between(q2, Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()))), 0, 1e-9);
  EXPECT_NEAR(r.stream.q_WS[8], 1.0, 0.0);  // identity where not covered
}

TEST(StreamAlignment, AngularSpeedsAgreeBetweenDevices) {
  const MarkerStream m = make_markers(100.0, 5.0, 0.0, 1);
  const OrientationStream g = make_glove(100.0, 5.0, 0.0, 0.0, 2);
  const TimeSignal ms = marker_angular_speed(m, {0, 1, 2}, 0.02);
  const TimeSignal gs = sensor_angular_speed(g, 0, 0.02);
  int compared = 0;
  for (size_t i = 0; i < ms.value.size(); ++i) {
    if (!std::isfinite(ms.value[i]) || !std::isfinite(gs.value[i])) continue;
    EXPECT_NEAR(ms.value[i], gs.value[i], 1e-6);
    ++compared;
  }
  EXPECT_GT(compared, 400);
}

struct OffsetCase {
  double marker_rate, glove_rate, offset;
};

class KnownOffset : public ::testing::TestWithParam<OffsetCase> {};

TEST_P(KnownOffset, IsRecoveredWithinAFractionOfASample) {
  const OffsetCase c = GetParam();
  const MarkerStream m = make_markers(c.marker_rate, 30.0, 0.0005, 3);
  const OrientationStream g = make_glove(c.glove_rate, 28.0, c.offset, 0.01, 4);
  const OffsetEstimate est = estimate_time_offset(m, {0, 1, 2}, g, 0);
  ASSERT_TRUE(est.ok) << est.message;
  EXPECT_GT(est.correlation, 0.9);
  // Sub-sample: well below one interval of the finer stream.
  const double finer = 1.0 / std::max(c.marker_rate, c.glove_rate);
  EXPECT_NEAR(est.offset_s, c.offset, 0.25 * finer) << "estimated " << est.offset_s;
}

INSTANTIATE_TEST_SUITE_P(Rates, KnownOffset,
                         ::testing::Values(OffsetCase{100, 60, 0.137}, OffsetCase{120, 90, -0.0523},
                                           OffsetCase{100, 90, 0.0}, OffsetCase{120, 60, 0.3111}));

TEST(StreamAlignment, OffsetOutsideTheSearchRangeIsFlagged) {
  const MarkerStream m = make_markers(100.0, 30.0, 0.0005, 5);
  const OrientationStream g = make_glove(60.0, 25.0, 0.9, 0.01, 6);
  OffsetOptions o;
  o.max_offset_s = 0.3;
  const OffsetEstimate est = estimate_time_offset(m, {0, 1, 2}, g, 0, o);
  EXPECT_FALSE(est.ok);
  EXPECT_FALSE(est.message.empty());
}

TEST(StreamAlignment, UnrelatedMotionCorrelatesWeakly) {
  const MarkerStream m = make_markers(100.0, 30.0, 0.0005, 7);
  // A glove on another hand: constant slow spin with noise.
  OrientationStream g;
  g.num_sensors = 1;
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0.0, 0.02);
  for (int i = 0; i < 1800; ++i) {
    g.time.push_back(i / 60.0);
    const Eigen::Quaterniond q(core::exp_so3({0.1 * i / 60.0 + n(rng), n(rng), n(rng)}));
    g.q_WS.insert(g.q_WS.end(), {q.w(), q.x(), q.y(), q.z()});
  }
  const OffsetEstimate est = estimate_time_offset(m, {0, 1, 2}, g, 0);
  EXPECT_FALSE(est.ok);
}

TEST(StreamAlignment, OverlapTimeline) {
  const std::vector<double> tm = {0.0, 1.0, 2.0, 3.0};
  const std::vector<double> tg = {0.0, 1.0, 2.0};
  const std::vector<double> t = overlap_timeline(tm, tg, 0.5, 10.0, "test");
  ASSERT_FALSE(t.empty());
  EXPECT_DOUBLE_EQ(t.front(), 0.5);
  EXPECT_NEAR(t.back(), 2.5, 1e-9);
  EXPECT_EQ(t.size(), 21u);
  try {
    overlap_timeline(tm, tg, 5.0, 10.0, "rec.bvh");
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("do not overlap"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rec.bvh"), std::string::npos);
  }
}

TEST(StreamAlignment, ValidationNamesTheBrokenSample) {
  MarkerStream s;
  s.num_markers = 1;
  s.time = {0.0, 0.01, 0.01};
  s.p_W.assign(9, 0.0);
  s.visible.assign(3, 1);
  EXPECT_THROW(validate_stream(s, "x.c3d"), core::InputError);
  s.time = {0.0, 0.01, 0.02};
  s.p_W[4] = INFINITY;
  try {
    validate_stream(s, "x.c3d");
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sample 1"), std::string::npos) << e.what();
  }
  s.visible[1] = 0;
  EXPECT_NO_THROW(validate_stream(s, "x.c3d"));

  OrientationStream g;
  g.num_sensors = 1;
  g.time = {0.0, 0.01};
  g.q_WS = {1, 0, 0, 0, NAN, 0, 0, 0};
  EXPECT_THROW(validate_stream(g, "x.bvh"), core::InputError);
}

}  // namespace
}  // namespace fingertrack::fusion
