#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/session.h"
#include "fingertrack/io/session_stats.h"
#include "fingertrack/sim/simulator.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

using fingertrack::testing::TempDir;

SessionPlan plan(const std::string& subject, int index, int64_t frames) {
  return SessionPlan{subject, subject + "_01", "train", index, frames};
}

template <typename T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool same_session_bytes(const io::Session& a, const io::Session& b) {
  return a.subject == b.subject && a.session == b.session && a.hand_model == b.hand_model &&
         a.marker_names == b.marker_names && a.sensor_names == b.sensor_names &&
         a.joint_names == b.joint_names && a.fps == b.fps && a.created_by == b.created_by &&
         same_bytes(a.time, b.time) && same_bytes(a.markers_p_W, b.markers_p_W) &&
         same_bytes(a.markers_visible, b.markers_visible) && same_bytes(a.imu_q_WS, b.imu_q_WS) &&
         same_bytes(a.truth_angles, b.truth_angles) && same_bytes(a.truth_X_WH, b.truth_X_WH);
}

// Byte-identical content for a seed. (The files' bytes are identical too, except that
// HDF5 stamps each dataset's modification time unless the writer turns that off.)
TEST(Simulator, SameSeedGivesBitIdenticalSessionsDifferentSeedDiffers) {
  TempDir dir;
  SimOptions o = testing::default_options();
  const Simulator a(o);
  const io::Session s1 = simulate_session(a, plan("S1", 0, 600), "test").session;
  const io::Session s2 = simulate_session(a, plan("S1", 0, 600), "test").session;
  EXPECT_TRUE(same_session_bytes(s1, s2));
  io::write_session(dir.file("a.h5"), s1);
  EXPECT_TRUE(same_session_bytes(s1, io::read_session(dir.file("a.h5"))));
  o.seed = 2;
  const Simulator c(o);
  const io::Session s3 = simulate_session(c, plan("S1", 0, 600), "test").session;
  EXPECT_FALSE(same_bytes(s1.markers_p_W, s3.markers_p_W));
  EXPECT_FALSE(same_bytes(s1.truth_angles, s3.truth_angles));
  // Another session index gives another session.
  const io::Session s4 = simulate_session(a, plan("S1", 1, 600), "test").session;
  EXPECT_FALSE(same_bytes(s1.truth_angles, s4.truth_angles));
}

// The seeds every simulated session and subject is drawn from, computed by the code before
// its splitmix64 and FNV-1a moved to core/hash.h: a change here changes every dataset.
TEST(Simulator, SessionAndSubjectSeedsArePinned) {
  SimOptions o = testing::default_options();
  o.seed = 1;
  const Simulator a(o);
  EXPECT_EQ(a.session_seed(3), 0xead4a6f94c61a530ull);
  EXPECT_EQ(a.subject_seed("S1"), 0xba2cf77b0bc2a02aull);
  EXPECT_EQ(a.subject_seed("S4"), 0x523177c3c6b7d808ull);
  o.seed = 7;
  const Simulator b(o);
  EXPECT_EQ(b.session_seed(3), 0xcb64210618f5bb70ull);
  EXPECT_EQ(b.subject_seed("S1"), 0x35e5fb7ba1d53a25ull);
  EXPECT_EQ(b.subject_seed("S4"), 0x03788affeedf2a04ull);
}

TEST(Simulator, SessionAttributesAndTruth) {
  const Simulator sim(testing::default_options());
  const SimulatedSession out = simulate_session(sim, plan("S2", 3, 1200), "fingertrack 9.9");
  const io::Session& s = out.session;
  EXPECT_NO_THROW(io::validate_session(s, "simulated"));
  EXPECT_EQ(s.subject, "S2");
  EXPECT_EQ(s.session, "S2_01");
  EXPECT_EQ(s.source, io::SessionSource::kSimulated);
  EXPECT_EQ(s.hand, sim.base_model().hand_side());
  EXPECT_EQ(s.created_by, "fingertrack 9.9");
  EXPECT_EQ(s.hand_model, sim.base_model().config_text());  // base, not the subject's
  EXPECT_EQ(s.num_frames, 1200);
  EXPECT_EQ(s.marker_names.size(), 9u);
  EXPECT_EQ(s.joint_names.size(), 26u);
  EXPECT_EQ(s.sensor_names.size(), size_t(sim.base_model().num_sensors()));
  EXPECT_NEAR(s.time[60], 1.0, 1e-12);
  const Eigen::VectorXd lo = sim.base_model().lower_limits(), hi = sim.base_model().upper_limits();
  for (int64_t t = 0; t < s.num_frames; ++t)
    for (int j = 0; j < s.num_joints(); ++j) {
      const float q = s.truth_angles[size_t(t * s.num_joints() + j)];
      ASSERT_GE(q, float(lo[j]) - 1e-6f);
      ASSERT_LE(q, float(hi[j]) + 1e-6f);
    }
  EXPECT_NE(out.shape.length_scale, 1.0);  // S2 is not the base hand
}

TEST(Simulator, TakesStartWithTheCalibrationPoseHeldNearTheRestPose) {
  SimOptions o = testing::default_options();
  ASSERT_EQ(o.motion.calibration_pose_s, 3.0);  // configs/sim/default.toml
  const Simulator sim(o);
  const SimulatedSession out = simulate_session(sim, plan("S1", 2, 600), "t");
  const io::Session& s = out.session;
  ASSERT_TRUE(s.has_calibration_pose());
  EXPECT_EQ(s.calibration_pose_begin_s, 0.0);
  EXPECT_EQ(s.calibration_pose_end_s, 3.0);
  const int J = s.num_joints();
  const int64_t pose_end = 180;  // 3 s at 60 Hz
  double se = 0, wander = 0, after = 0;
  for (int j = 0; j < J; ++j) {
    const float q0 = s.truth_angles[size_t(j)];
    for (int64_t t = 0; t < pose_end; ++t) {
      const float q = s.truth_angles[size_t(t * J + j)];
      se += double(q) * q;
      wander = std::max(wander, double(std::abs(q - q0)));
    }
    for (int64_t t = pose_end + 60; t < s.num_frames; ++t)
      after = std::max(after, double(std::abs(s.truth_angles[size_t(t * J + j)])));
  }
  // Held: a constant offset of ~3 deg per DoF (jitter) plus the tremor; then the motion starts.
  const double rms_deg = std::sqrt(se / double(pose_end * J)) * core::kDegPerRad;
  EXPECT_GT(rms_deg, 1.0);
  EXPECT_LT(rms_deg, 5.0);
  EXPECT_LT(wander * core::kDegPerRad, 1.5);
  EXPECT_GT(after * core::kDegPerRad, 20.0);

  o.motion.calibration_pose_s = 0.0;
  const Simulator plain(o);
  EXPECT_FALSE(simulate_session(plain, plan("S1", 2, 600), "t").session.has_calibration_pose());
}

TEST(Simulator, VisibleMarkersAreForwardKinematicsOfTheTruthPlusNoise) {
  SimOptions o = testing::default_options();
  const Simulator sim(o);
  const SimulatedSession out = simulate_session(sim, plan("S3", 2, 1800), "test");
  const io::Session& s = out.session;
  const hand::HandModel hand = sim.base_model().with_shape(out.shape);
  hand::HandData data = hand.make_data();
  const int M = s.num_markers(), J = s.num_joints();
  std::vector<double> q(static_cast<size_t>(J));
  double sum2 = 0.0;
  int64_t n = 0, visible = 0;
  for (int64_t t = 0; t < s.num_frames; ++t) {
    for (int j = 0; j < J; ++j) q[size_t(j)] = s.truth_angles[size_t(t * J + j)];
    const Eigen::Isometry3d X = core::pose_from_array7(s.truth_X_WH.data() + t * 7);
    hand.forward_kinematics(X, q.data(), &data);
    for (int m = 0; m < M; ++m) {
      if (!s.markers_visible[size_t(t * M + m)]) {
        ASSERT_TRUE(std::isnan(s.markers_p_W[size_t((t * M + m) * 3)]));
        continue;
      }
      ++visible;
      const Eigen::Vector3d p =
          data.X_WB[size_t(hand.markers()[size_t(m)].bone)] * out.marker_offsets_B[size_t(m)];
      for (int k = 0; k < 3; ++k) {
        const double e = s.markers_p_W[size_t((t * M + m) * 3 + k)] - p[k];
        sum2 += e * e;
        ++n;
      }
    }
  }
  ASSERT_GT(visible, M * s.num_frames / 2);
  // Float storage and float truth angles add ~1e-5 m; the noise is 0.5 mm per axis.
  EXPECT_NEAR(std::sqrt(sum2 / double(n)), o.optics.noise_mm / core::kMmPerM, 0.05e-3);
  // The placement jitter moved the markers from the model's positions by millimetres.
  double jitter = 0.0;
  for (int m = 0; m < M; ++m) jitter += (out.marker_offsets_B[size_t(m)] - hand.markers()[size_t(m)].p_BM).norm();
  EXPECT_GT(jitter / M, 1e-3);
  EXPECT_LT(jitter / M, 10e-3);
}

TEST(Simulator, GloveOrientationErrorHasTheConfiguredMagnitude) {
  SimOptions o = testing::default_options();
  o.imu.misalignment_deg = 0.0;
  o.imu.drift_deg_per_min = 0.0;
  o.imu.drift_walk_deg_per_min = 0.0;
  o.imu.disturbance_per_min = 0.0;
  for (SubjectOptions& s : o.subjects) s.glove_misalignment_deg = 0.0;
  o.imu.noise_deg = 1.0;
  const Simulator sim(o);
  const SimulatedSession out = simulate_session(sim, plan("S1", 0, 1200), "test");
  const io::Session& s = out.session;
  const hand::HandModel hand = sim.base_model().with_shape(out.shape);
  hand::HandData data = hand.make_data();
  const int S = s.num_sensors(), J = s.num_joints();
  std::vector<double> q(static_cast<size_t>(J));
  double sum2 = 0.0;
  int64_t n = 0;
  for (int64_t t = 0; t < s.num_frames; ++t) {
    for (int j = 0; j < J; ++j) q[size_t(j)] = s.truth_angles[size_t(t * J + j)];
    hand.forward_kinematics(core::pose_from_array7(s.truth_X_WH.data() + t * 7), q.data(), &data);
    for (int k = 0; k < S; ++k) {
      const double a = core::rotation_angle_between(core::quat_from_wxyz(s.imu_q_WS.data() + (t * S + k) * 4),
                                              data.R_WS[size_t(k)]);
      sum2 += a * a;
      ++n;
    }
  }
  // exp of a 3-axis normal rotation vector: RMS angle = sqrt(3) sigma.
  EXPECT_NEAR(std::sqrt(sum2 / double(n)) * core::kDegPerRad, std::sqrt(3.0) * 1.0, 0.1);
}

TEST(Simulator, HeadingDriftGrowsAtTheConfiguredRate) {
  SimOptions o = testing::default_options();
  o.imu.noise_deg = 0.0;
  o.imu.misalignment_deg = 0.0;
  o.imu.drift_walk_deg_per_min = 0.0;
  o.imu.disturbance_per_min = 0.0;
  for (SubjectOptions& s : o.subjects) s.glove_misalignment_deg = 0.0;
  o.imu.drift_deg_per_min = 6.0;
  const Simulator sim(o);
  double sum2 = 0.0;
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const SimulatedSession out = simulate_session(sim, plan("S1", i, 3600), "test");  // 1 min
    const io::Session& s = out.session;
    const hand::HandModel hand = sim.base_model().with_shape(out.shape);
    hand::HandData data = hand.make_data();
    const int S = s.num_sensors(), J = s.num_joints();
    const int64_t t = s.num_frames - 1;
    std::vector<double> q(static_cast<size_t>(J));
    for (int j = 0; j < J; ++j) q[size_t(j)] = s.truth_angles[size_t(t * J + j)];
    hand.forward_kinematics(core::pose_from_array7(s.truth_X_WH.data() + t * 7), q.data(), &data);
    for (int k = 0; k < S; ++k) {
      // The error is a rotation about the world vertical.
      const Eigen::Quaterniond err =
          core::quat_from_wxyz(s.imu_q_WS.data() + (t * S + k) * 4) * data.R_WS[size_t(k)].inverse();
      const Eigen::AngleAxisd aa(err);
      if (aa.angle() > 1e-3) {
        EXPECT_GT(std::abs(aa.axis().z()), 0.99);
      }
      const double heading = out.heading_rad[size_t(t * S + k)];
      EXPECT_NEAR(aa.angle(), std::abs(heading), 2e-4);
      sum2 += heading * heading;
      ++n;
    }
  }
  // After one minute the heading errors spread with the configured rate (std).
  EXPECT_NEAR(std::sqrt(sum2 / n) * core::kDegPerRad, 6.0, 2.0);
}

TEST(Simulator, DefaultScenarioOcclusionsLookLikeRealCaptures) {
  const Simulator sim(testing::default_options());
  const hand::HandModel& m = sim.base_model();
  std::vector<double> durations;
  std::vector<int64_t> missing(size_t(m.num_markers()), 0), at_once(size_t(m.num_markers() + 1), 0);
  int64_t frames = 0;
  for (int i = 0; i < 3; ++i) {  // 3 x 2 minutes, three subjects
    const SimulatedSession out = simulate_session(sim, plan("S" + std::to_string(i + 1), i, 7200), "test");
    const io::OcclusionStats st = io::compute_occlusion_stats(out.session);
    durations.insert(durations.end(), st.event_durations_s.begin(), st.event_durations_s.end());
    for (size_t k = 0; k < missing.size(); ++k) missing[k] += st.markers[k].missing_frames;
    for (size_t k = 0; k < at_once.size(); ++k) at_once[k] += st.occluded_at_once[k];
    frames += st.num_frames;
  }
  const io::DurationSummary d = io::summarize_durations(durations, 0.36);
  EXPECT_GT(d.count, 100);
  EXPECT_LT(d.p90_s, 0.5);
  EXPECT_GT(d.short_fraction, 0.8);
  // Fingertip markers (markers on end sites) miss a few percent of the frames.
  int tips = 0;
  for (int k = 0; k < m.num_markers(); ++k) {
    const hand::BoneSpec& b = m.bones()[size_t(m.markers()[size_t(k)].bone)];
    if (b.num_dofs != 0 || b.finger.empty()) continue;
    ++tips;
    const double pct = 100.0 * double(missing[size_t(k)]) / double(frames);
    EXPECT_GE(pct, 0.3) << m.markers()[size_t(k)].name;
    EXPECT_LE(pct, 15.0) << m.markers()[size_t(k)].name;
  }
  EXPECT_EQ(tips, 5);
  const int64_t few = at_once[0] + at_once[1] + at_once[2];
  EXPECT_GT(double(few) / double(frames), 0.95);
}

// A hand model without glove sensors (the 13-marker Qualisys layout) simulates
// markers only: no orientations in memory or in the file, and the session is valid.
TEST(Simulator, MarkersOnlyLayoutWritesNoImuData) {
  TempDir dir;
  const SimOptions o = load_sim_options(fingertrack::testing::config_path("sim/qualisys13.toml"));
  const Simulator sim(o);
  ASSERT_EQ(sim.base_model().num_sensors(), 0);
  EXPECT_EQ(sim.base_model().num_markers(), 13);
  const SimulatedSession out = simulate_session(sim, plan("S3", 2, 1500), "test");  // 3 s pose + 12 s
  const io::Session& s = out.session;
  EXPECT_EQ(s.num_sensors(), 0);
  EXPECT_TRUE(s.imu_q_WS.empty());
  EXPECT_EQ(s.num_markers(), 13);
  EXPECT_EQ(s.fps, 100.0);
  EXPECT_NO_THROW(io::validate_session(s, "sim"));
  // The fingers move and most markers are seen.
  const int J = s.num_joints(), pip = sim.base_model().dof_index("middle2.y");
  float lo = 1e9f, hi = -1e9f;
  for (int64_t t = 0; t < s.num_frames; ++t) {
    lo = std::min(lo, s.truth_angles[size_t(t * J + pip)]);
    hi = std::max(hi, s.truth_angles[size_t(t * J + pip)]);
  }
  EXPECT_GT(hi - lo, 0.3f);
  int64_t seen = 0;
  for (uint8_t v : s.markers_visible) seen += v;
  EXPECT_GT(double(seen) / double(s.markers_visible.size()), 0.8);
  io::write_session(dir.file("q.h5"), s);
  const io::Session back = io::read_session(dir.file("q.h5"));
  EXPECT_TRUE(back.sensor_names.empty());
  EXPECT_TRUE(back.imu_q_WS.empty());
  EXPECT_TRUE(same_bytes(back.truth_angles, s.truth_angles));
}

}  // namespace
}  // namespace fingertrack::sim
