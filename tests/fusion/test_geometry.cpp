#include "fingertrack/fusion/geometry.h"

#include <gtest/gtest.h>

#include <random>

#include "fingertrack/core/rotation.h"
#include "test_support.h"

namespace fingertrack::fusion {
namespace {

TEST(Geometry, MatchesHandModelForwardKinematics) {
  const hand::HandModel model = hand::HandModel::load(testing::config_path("hand/pavllo2018.toml"));
  const HandGeometry g = HandGeometry::from_model(model);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  hand::HandData data = model.make_data();
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<double> q(size_t(model.num_dofs()));
    for (int k = 0; k < model.num_dofs(); ++k) {
      const hand::DofSpec& d = model.dofs()[size_t(k)];
      q[size_t(k)] = d.lower + (d.upper - d.lower) * u(rng);
    }
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = core::exp_so3(Eigen::Vector3d(u(rng), -u(rng), 2 * u(rng)));
    X.translation() = Eigen::Vector3d(u(rng), u(rng), 1.0);
    model.forward_kinematics(X, q.data(), &data);
    Eigen::Matrix3Xd p;
    std::vector<Eigen::Quaterniond> R_WS;
    std::vector<Eigen::Matrix3d> R_WB;
    geometry_fk(model, g, X, q.data(), &R_WB, &p, &R_WS);
    EXPECT_LT((p - data.p_WM).cwiseAbs().maxCoeff(), 1e-12);
    for (int s = 0; s < model.num_sensors(); ++s)
      EXPECT_LT(core::rotation_angle_between(R_WS[size_t(s)], data.R_WS[size_t(s)]), 1e-9);
    for (int b = 0; b < model.num_bones(); ++b)
      EXPECT_LT((R_WB[size_t(b)] - data.X_WB[size_t(b)].linear()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Geometry, HeadingIsTheTwistAboutUp) {
  for (int up = 0; up < 3; ++up) {
    const Eigen::Quaterniond tilt(Eigen::AngleAxisd(0.0, Eigen::Vector3d::UnitX()));
    const Eigen::Quaterniond R(Eigen::AngleAxisd(0.7, Eigen::Vector3d::Unit(up)));
    EXPECT_NEAR(heading_of(R * tilt, up), 0.7, 1e-12);
    const Eigen::Quaterniond R2(Eigen::AngleAxisd(-2.5, Eigen::Vector3d::Unit(up)));
    EXPECT_NEAR(heading_of(R2, up), -2.5, 1e-12);
  }
}

TEST(Geometry, EstimatedHeadingsUndoAKnownHeadingPerSensor) {
  const hand::HandModel model = hand::HandModel::load(testing::config_path("hand/pavllo2018.toml"));
  const HandGeometry g = HandGeometry::from_model(model);
  const std::vector<double> q(size_t(model.num_dofs()), 0.1);
  const Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Quaterniond> R_WS;
  geometry_fk(model, g, X, q.data(), nullptr, nullptr, &R_WS);
  const int S = model.num_sensors();
  std::vector<double> obs(size_t(4 * S));
  for (int s = 0; s < S; ++s) {
    const Eigen::Quaterniond h(Eigen::AngleAxisd(0.3 + 0.01 * s, Eigen::Vector3d::UnitZ()));
    core::quat_to_wxyz(h * R_WS[size_t(s)], &obs[size_t(4 * s)]);
  }
  double shared = 0;
  std::vector<double> head(static_cast<size_t>(S));
  estimate_headings(model, g, 2, X, q.data(), obs.data(), &shared, head.data());
  EXPECT_NEAR(shared, 0.3, 1e-9);  // sensor 0 is on the hand
  for (int s = 0; s < S; ++s) EXPECT_NEAR(shared + head[size_t(s)], 0.3 + 0.01 * s, 1e-9);
}

}  // namespace
}  // namespace fingertrack::fusion
