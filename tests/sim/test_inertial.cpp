#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/sim/inertial.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

struct Fixture {
  hand::HandModel model = hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
  hand::HandData data = model.make_data();
  Fixture() {
    const std::vector<double> q(size_t(model.num_dofs()), 0.1);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = core::exp_so3(Eigen::Vector3d(0.3, -0.2, 1.0));
    model.forward_kinematics(X, q.data(), &data);
  }
};

ImuOptions quiet() {
  ImuOptions o;
  o.noise_deg = o.misalignment_deg = o.drift_deg_per_min = o.drift_walk_deg_per_min = 0.0;
  o.disturbance_per_min = 0.0;
  return o;
}

TEST(Inertial, NoiseFreeGloveReportsTheBoneOrientations) {
  Fixture f;
  Rng subject(1), session(2), rng(3);
  InertialModel imu(f.model, quiet(), 60.0, 0.0, subject, session);
  std::vector<float> q(size_t(4 * f.model.num_sensors()));
  imu.observe(f.data, rng, q.data());
  for (int s = 0; s < f.model.num_sensors(); ++s) {
    EXPECT_LT(core::rotation_angle_between(core::quat_from_wxyz(q.data() + 4 * s), f.data.R_WS[size_t(s)]), 1e-6);
    EXPECT_GE(q[size_t(4 * s)], 0.0f);
  }
}

TEST(Inertial, MisalignmentIsConstantWithTheConfiguredSpread) {
  Fixture f;
  ImuOptions o = quiet();
  o.misalignment_deg = 3.0;
  double sum2 = 0.0;
  int n = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    Rng subject(100 + seed), session(seed), rng(7);
    InertialModel imu(f.model, o, 60.0, 0.0, subject, session);
    std::vector<float> q0(size_t(4 * f.model.num_sensors())), q1 = q0;
    imu.observe(f.data, rng, q0.data());
    imu.observe(f.data, rng, q1.data());
    EXPECT_EQ(q0, q1);  // constant over the session
    for (int s = 0; s < f.model.num_sensors(); ++s) {
      const double a = core::rotation_angle_between(core::quat_from_wxyz(q0.data() + 4 * s), f.data.R_WS[size_t(s)]);
      sum2 += a * a;
      ++n;
    }
  }
  EXPECT_NEAR(std::sqrt(sum2 / n) * core::kDegPerRad, std::sqrt(3.0) * 3.0, 0.6);
}

TEST(Inertial, MagneticDisturbanceBuildsUpAndRecovers) {
  Fixture f;
  ImuOptions o = quiet();
  o.disturbance_per_min = 30.0;
  o.disturbance_deg = {10.0, 10.0};
  o.disturbance_rise_s = {1.0, 1.0};
  o.disturbance_hold_s = {0.5, 0.5};
  o.disturbance_recover_s = {2.0, 2.0};
  Rng subject(1), session(2), rng(3);
  InertialModel imu(f.model, o, 100.0, 0.0, subject, session);
  std::vector<float> q(size_t(4 * f.model.num_sensors()));
  double peak = 0.0;
  int active = 0, longest = 0;
  for (int t = 0; t < 100 * 60; ++t) {
    imu.observe(f.data, rng, q.data());
    const double d = std::abs(imu.disturbance_rad());
    peak = std::max(peak, d);
    active = d > 0 ? active + 1 : 0;
    longest = std::max(longest, active);
    // Disturbances rotate about the vertical only.
    const Eigen::Quaterniond err = core::quat_from_wxyz(q.data()) * f.data.R_WS[0].inverse();
    const Eigen::AngleAxisd aa(err);
    if (aa.angle() > 1e-3) {
      ASSERT_GT(std::abs(aa.axis().z()), 0.999);
    }
  }
  EXPECT_NEAR(peak * core::kDegPerRad, 10.0, 0.01);
  EXPECT_NEAR(longest / 100.0, 3.5, 0.05);  // rise + hold + recover
}

}  // namespace
}  // namespace fingertrack::sim
