// Autodiff residuals of the calibration (chain_cost.h, internal): values against the
// plain kinematics, Jacobians against numeric differentiation.
#include "../../libs/fusion/src/chain_cost.h"

#include <gtest/gtest.h>

#include <random>

#include "cost_test_util.h"
#include "fingertrack/fusion/calibration.h"
#include "test_support.h"

namespace fingertrack::fusion {
namespace {

using testing_util::evaluate;
using testing_util::numeric;
using testing_util::tangent;

struct Pose {
  std::vector<double> t, q, angles;
};

Pose random_pose(const hand::HandModel& model, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Pose p;
  p.t = {0.1, -0.2, 1.1};
  const Eigen::Quaterniond q(core::exp_so3(Eigen::Vector3d(u(rng), u(rng) - 0.5, 2 * u(rng))));
  p.q = {q.w(), q.x(), q.y(), q.z()};
  for (const hand::DofSpec& d : model.dofs()) p.angles.push_back(d.lower + (d.upper - d.lower) * (0.2 + 0.6 * u(rng)));
  return p;
}

class ChainCostTest : public ::testing::Test {
 protected:
  hand::HandModel model = hand::HandModel::load(testing::config_path("hand/pavllo2018.toml"));
};

TEST_F(ChainCostTest, MarkerResidualAndJacobianWithCalibrationUnknowns) {
  const HandGeometry base = HandGeometry::from_model(model);
  const ScaleLayout layout = ScaleLayout::make(model, ScaleMode::kPerSegment);
  const detail::PalmAxes axes{model.length_axis_H(), model.width_axis_H()};
  const Pose pose = random_pose(model, 3);
  const double palm[2] = {1.05, 0.95};
  for (int m = 0; m < model.num_markers(); ++m) {
    const int bone = model.markers()[size_t(m)].bone;
    detail::Chain chain = detail::make_chain(model, base, bone);
    std::vector<int> groups;
    for (detail::ChainLink& l : chain.links) {
      const int g = layout.bone_group[size_t(l.bone)];
      if (l.palm || g < 0) continue;
      l.scale_block = int(groups.size());
      groups.push_back(g);
    }
    const bool on_root = model.bones()[size_t(bone)].parent < 0;
    const double observed[3] = {0.1, -0.15, 1.0};
    detail::MarkerCost cost(chain, base.p_BM[size_t(m)], on_root, axes, true, int(groups.size()), true,
                            observed, nullptr, 1000.0);
    std::vector<std::vector<double>> blocks = {pose.t, pose.q};
    for (const detail::ChainLink& l : chain.links)
      if (l.num_dofs > 0)
        blocks.emplace_back(pose.angles.begin() + l.first_dof, pose.angles.begin() + l.first_dof + l.num_dofs);
    blocks.push_back({palm[0], palm[1]});
    std::vector<double> scales(size_t(layout.num_groups()), 1.0);
    for (size_t i = 0; i < groups.size(); ++i) {
      scales[size_t(groups[i])] = 0.9 + 0.02 * double(i);
      blocks.push_back({scales[size_t(groups[i])]});
    }
    const std::vector<double> delta = {0.002, -0.001, 0.003};
    blocks.push_back(delta);
    // Value: the plain kinematics of the same geometry.
    std::vector<Eigen::Vector3d> offsets(size_t(model.num_markers()), Eigen::Vector3d::Zero());
    offsets[size_t(m)] = Eigen::Vector3d(delta[0], delta[1], delta[2]);
    const HandGeometry g = make_geometry(model, layout, palm[0], palm[1], scales, offsets, {});
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::Quaterniond(pose.q[0], pose.q[1], pose.q[2], pose.q[3]).toRotationMatrix();
    X.translation() = Eigen::Vector3d(pose.t[0], pose.t[1], pose.t[2]);
    Eigen::Matrix3Xd p;
    geometry_fk(model, g, X, pose.angles.data(), nullptr, &p, nullptr);
    const auto e = evaluate(cost, blocks);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(e.r[i], (p(i, m) - observed[i]) * 1000.0, 1e-9) << "marker " << m;
    const auto Jn = numeric(cost, blocks);
    for (size_t b = 0; b < blocks.size(); ++b) {
      const testing_util::RowMatrix a = b == 1 ? tangent(e.J[b], blocks[b]) : e.J[b];
      const testing_util::RowMatrix n = b == 1 ? tangent(Jn[b], blocks[b]) : Jn[b];
      EXPECT_LT((a - n).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + n.cwiseAbs().maxCoeff()))
          << "marker " << m << " block " << b;
    }
  }
}

TEST_F(ChainCostTest, SensorResidualIsTheOrientationErrorAndItsJacobianIsRight) {
  const HandGeometry base = HandGeometry::from_model(model);
  const Pose pose = random_pose(model, 5);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(pose.q[0], pose.q[1], pose.q[2], pose.q[3]).toRotationMatrix();
  std::vector<Eigen::Quaterniond> R_WS;
  geometry_fk(model, base, X, pose.angles.data(), nullptr, nullptr, &R_WS);
  for (int s = 0; s < model.num_sensors(); ++s) {
    const detail::Chain chain = detail::make_chain(model, base, model.sensors()[size_t(s)].bone);
    // Observed: heading 0.2 + mounting correction c + a small error e.
    const Eigen::Vector3d c(0.03, -0.02, 0.04), err(0.01, 0.02, -0.015);
    const Eigen::Quaterniond obs = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ())) *
                                   R_WS[size_t(s)] * Eigen::Quaterniond(core::exp_so3(c)) *
                                   Eigen::Quaterniond(core::exp_so3(err));
    const double obs4[4] = {obs.w(), obs.x(), obs.y(), obs.z()};
    detail::SensorCost cost(chain, base.R_BS[size_t(s)], 2, true, 2, obs4, 1.0);
    std::vector<std::vector<double>> blocks = {pose.q};
    for (const detail::ChainLink& l : chain.links)
      if (l.num_dofs > 0)
        blocks.emplace_back(pose.angles.begin() + l.first_dof, pose.angles.begin() + l.first_dof + l.num_dofs);
    blocks.push_back({0.15});
    blocks.push_back({0.05});
    blocks.push_back({c.x(), c.y(), c.z()});
    const auto e = evaluate(cost, blocks);
    // |r| = sin(angle of the error) for sigma = 1.
    EXPECT_NEAR(e.r.norm(), std::sin(err.norm()), 1e-9) << "sensor " << s;
    const auto Jn = numeric(cost, blocks);
    for (size_t b = 0; b < blocks.size(); ++b) {
      const testing_util::RowMatrix a = b == 0 ? tangent(e.J[b], blocks[b]) : e.J[b];
      const testing_util::RowMatrix n = b == 0 ? tangent(Jn[b], blocks[b]) : Jn[b];
      EXPECT_LT((a - n).cwiseAbs().maxCoeff(), 1e-6) << "sensor " << s << " block " << b;
    }
  }
}

}  // namespace
}  // namespace fingertrack::fusion
