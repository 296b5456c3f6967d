#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/core/units.h"
#include "fingertrack/sim/wrist.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

TEST(Wrist, StaysInTheVolumeMovesSmoothlyAndTurnsThePalm) {
  const hand::HandModel m = hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
  const HandAxes axes = hand_axes(m, 1);
  WristOptions o = testing::default_options().wrist;
  WristTrajectory traj(o, axes, 42);
  const double dt = 1.0 / 60.0;
  Eigen::Isometry3d prev = traj.next(dt);
  double max_speed = 0.0, max_rot = 0.0;
  int palm_up = 0, palm_down = 0, side = 0;
  const int T = 60 * 300;
  for (int t = 1; t < T; ++t) {
    const Eigen::Isometry3d X = traj.next(dt);
    const Eigen::Vector3d d = X.translation() - o.volume_center;
    for (int k = 0; k < 3; ++k) ASSERT_LE(std::abs(d[k]), 0.5 * o.volume_size[k] + o.wobble_mm / 1000.0 + 1e-9);
    max_speed = std::max(max_speed, (X.translation() - prev.translation()).norm() / dt);
    max_rot = std::max(max_rot, Eigen::AngleAxisd(X.linear() * prev.linear().transpose()).angle() / dt);
    const double up = (X.linear() * axes.dorsal_H).z();
    palm_down += up > 0.7;
    palm_up += up < -0.7;
    side += std::abs(up) < 0.3;
    prev = X;
  }
  EXPECT_LT(max_speed, 2.0);                 // m/s: a moving hand, no teleports
  EXPECT_LT(max_rot, 400.0 * core::kRadPerDeg);    // rad/s
  EXPECT_GT(max_speed, 0.2);
  EXPECT_GT(palm_down, T / 20);
  EXPECT_GT(palm_up, T / 50);
  EXPECT_GT(side, T / 20);
}

TEST(Wrist, SameSeedSameTrajectory) {
  const hand::HandModel m = hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
  const HandAxes axes = hand_axes(m, 1);
  const WristOptions o;
  WristTrajectory a(o, axes, 5), b(o, axes, 5), c(o, axes, 6);
  bool differs = false;
  for (int t = 0; t < 600; ++t) {
    const Eigen::Isometry3d xa = a.next(0.01), xb = b.next(0.01), xc = c.next(0.01);
    ASSERT_TRUE(xa.matrix() == xb.matrix());
    differs = differs || !(xa.matrix() == xc.matrix());
  }
  EXPECT_TRUE(differs);
}

}  // namespace
}  // namespace fingertrack::sim
