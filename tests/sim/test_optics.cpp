#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/core/units.h"
#include "fingertrack/sim/optics.h"
#include "fingertrack/sim/wrist.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

struct Fixture {
  hand::HandModel model = hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
  SimOptions options = testing::default_options();
  HandAxes axes = hand_axes(model, 1);
  hand::HandData data = model.make_data();
  std::vector<double> q = std::vector<double>(size_t(model.num_dofs()), 0.0);
  void pose(double yaw, double pitch, double roll, const Eigen::Vector3d& p = {0, 0, 1.1}) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = hand_orientation(axes, yaw, pitch, roll);
    X.translation() = p;
    model.forward_kinematics(X, q.data(), &data);
  }
};

TEST(Optics, CameraRingsSurroundAndLookAtTheVolume) {
  CameraOptions c;
  c.rings = {CameraRing{8, 2.5, 2.6, 0.0, {0, 0, 1.1}}};
  c.cameras = {CameraSpec{{0, 0, 3}, {0, 0, 1}}};
  const std::vector<Camera> cams = make_cameras(c);
  ASSERT_EQ(cams.size(), 9u);
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(std::hypot(cams[size_t(i)].p_W.x(), cams[size_t(i)].p_W.y()), 2.5, 1e-12);
    EXPECT_NEAR(cams[size_t(i)].p_W.z(), 2.6, 1e-12);
    const Eigen::Vector3d to_centre = (Eigen::Vector3d(0, 0, 1.1) - cams[size_t(i)].p_W).normalized();
    EXPECT_NEAR(cams[size_t(i)].axis_W.dot(to_centre), 1.0, 1e-12);
  }
  EXPECT_NEAR(cams[8].axis_W.z(), -1.0, 1e-12);
}

TEST(Optics, GeometryExcludesTheMarkersOwnLinks) {
  Fixture f;
  const OcclusionGeometry g = make_occlusion_geometry(f.model, f.axes, f.options.optics);
  EXPECT_GE(g.palm_bone, 0);
  EXPECT_GT(g.capsules.size(), 10u);
  const int lmif = f.model.marker_index("LMIF");
  int excluded = 0;
  for (size_t i = 0; i < g.capsules.size(); ++i) {
    if (!((g.marker_excluded[size_t(lmif)] >> i) & 1)) continue;
    ++excluded;
    EXPECT_EQ(f.model.bones()[size_t(g.capsules[i].to_bone)].name, "index_tip");
  }
  EXPECT_EQ(excluded, 1);
  EXPECT_TRUE(g.marker_on_palm[size_t(f.model.marker_index("LEHAL"))]);
  EXPECT_FALSE(g.marker_on_palm[size_t(lmif)]);
  // Back-of-hand LEDs face the dorsal side.
  EXPECT_NEAR(g.normal_B[size_t(f.model.marker_index("LEHAL"))].dot(f.axes.dorsal_H), 1.0, 1e-9);
}

TEST(Optics, OpenHandPalmDownIsSeenPalmUpHidesTheBackOfHandFromHighCameras) {
  Fixture f;
  OpticsOptions o = f.options.optics;
  o.noise_mm = 0.0;
  o.dropout_rate_hz = 0.0;
  CameraOptions high;
  high.rings = {CameraRing{8, 2.5, 2.6, 0.0, {0, 0, 1.1}}};
  OpticalModel optics(f.model, f.axes, o, high, 60.0);
  Rng rng(1);
  std::vector<float> p(size_t(3 * f.model.num_markers()));
  std::vector<uint8_t> vis(size_t(f.model.num_markers()));
  f.pose(0, 0, 0);
  optics.observe(f.data, rng, p.data(), vis.data());
  for (int m = 0; m < f.model.num_markers(); ++m) {
    EXPECT_EQ(vis[size_t(m)], 1) << f.model.markers()[size_t(m)].name;
    // Noise-free: exactly the model's marker position (float storage).
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(p[size_t(3 * m + k)], f.data.p_WM(k, m), 1e-6);
  }
  f.pose(0, 0, 180);
  optics.observe(f.data, rng, p.data(), vis.data());
  for (int m : f.model.alignment_markers()) EXPECT_EQ(vis[size_t(m)], 0);
  for (int m = 0; m < f.model.num_markers(); ++m)
    if (!vis[size_t(m)]) {
      EXPECT_TRUE(std::isnan(p[size_t(3 * m)]));
    }
}

TEST(Optics, ALinkBetweenMarkerAndCameraBlocksTheView) {
  Fixture f;
  OpticsOptions o = f.options.optics;
  CameraOptions one;
  one.rings.clear();
  one.cameras = {CameraSpec{{0, 0, 3.0}, {0, 0, 1.1}}};
  OpticalModel optics(f.model, f.axes, o, one, 60.0);
  f.pose(0, 0, 0);
  optics.set_pose(f.data);
  Eigen::Matrix3Xd p(3, f.model.num_markers());
  optics.true_markers(f.data, &p);
  const int lmif = f.model.marker_index("LMIF");
  const Eigen::Vector3d tip = p.col(lmif);
  EXPECT_EQ(optics.camera_count(lmif, tip, 5), 1);
  // Straight through the middle finger's proximal phalanx.
  const int m1 = f.model.bone_index("middle1"), m2 = f.model.bone_index("middle2");
  const Eigen::Vector3d mid = 0.5 * (f.data.X_WB[size_t(m1)].translation() + f.data.X_WB[size_t(m2)].translation());
  EXPECT_TRUE(optics.segment_blocked(lmif, tip, tip + 10.0 * (mid - tip)));
  // Its own distal phalanx never blocks it.
  const int i3 = f.model.bone_index("index3"), it = f.model.bone_index("index_tip");
  const Eigen::Vector3d own = 0.5 * (f.data.X_WB[size_t(i3)].translation() + f.data.X_WB[size_t(it)].translation());
  EXPECT_FALSE(optics.segment_blocked(lmif, tip, own));
  // A marker resting on another link's surface is hidden only behind that surface.
  const Eigen::Vector3d surface = mid + 0.9 * f.model.bones()[size_t(m2)].radius * o.capsule_scale *
                                            (f.data.X_WB[size_t(m1)].linear() * Eigen::Vector3d::UnitX());
  const Eigen::Vector3d out = (surface - mid).normalized();
  EXPECT_FALSE(optics.segment_blocked(lmif, surface, surface + out));
  EXPECT_TRUE(optics.segment_blocked(lmif, surface, surface - out));
}

TEST(Optics, DropoutsFollowTheConfiguredRateAndLength) {
  Fixture f;
  OpticsOptions o = f.options.optics;
  o.occlusion = false;
  o.dropout_rate_hz = 1.0;
  o.dropout_mean_s = 0.1;
  OpticalModel optics(f.model, f.axes, o, f.options.cameras, 100.0);
  Rng rng(3);
  const int M = f.model.num_markers();
  std::vector<float> p(static_cast<size_t>(3 * M));
  std::vector<uint8_t> vis(static_cast<size_t>(M)), prev(static_cast<size_t>(M), 1);
  f.pose(0, 0, 0);
  int64_t missing = 0, starts = 0;
  const int T = 100 * 600;
  for (int t = 0; t < T; ++t) {
    optics.observe(f.data, rng, p.data(), vis.data());
    for (int m = 0; m < M; ++m) {
      missing += !vis[size_t(m)];
      starts += prev[size_t(m)] && !vis[size_t(m)];
    }
    prev = vis;
  }
  const double rate = double(starts) / (M * T / 100.0);
  const double mean_len = double(missing) / double(starts) / 100.0;
  EXPECT_NEAR(rate, 1.0 * (1 - 0.1), 0.1);  // starts only while on
  EXPECT_NEAR(mean_len, 0.1, 0.015);
}

}  // namespace
}  // namespace fingertrack::sim
