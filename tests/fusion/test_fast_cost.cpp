// Analytic tracking residuals (fast_cost.h, internal) against their autodiff twins.
#include "../../libs/fusion/src/fast_cost.h"

#include <gtest/gtest.h>

#include <random>

#include "cost_test_util.h"
#include "test_support.h"

namespace fingertrack::fusion {
namespace {

using testing_util::evaluate;
using testing_util::tangent;

TEST(FastCost, MarkerAndSensorMatchAutodiff) {
  const hand::HandModel model = hand::HandModel::load(testing::config_path("hand/pavllo2018.toml"));
  const HandGeometry g = HandGeometry::from_model(model);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::Quaterniond q(core::exp_so3(Eigen::Vector3d(3 * u(rng), u(rng), -u(rng))));
    const std::vector<double> t = {u(rng), u(rng), 1.0}, qv = {q.w(), q.x(), q.y(), q.z()};
    std::vector<double> angles;
    for (const hand::DofSpec& d : model.dofs()) angles.push_back(d.lower + (d.upper - d.lower) * u(rng));
    const double observed[3] = {0.2, 0.1, 1.2};
    const uint8_t visible = 1;
    const Eigen::Quaterniond o(core::exp_so3(Eigen::Vector3d(u(rng), u(rng), u(rng))));
    const double obs4[4] = {o.w(), o.x(), o.y(), o.z()};
    for (int m = 0; m < model.num_markers(); ++m) {
      const detail::Chain chain = detail::make_chain(model, g, model.markers()[size_t(m)].bone);
      detail::FastMarkerCost fast(chain, g.p_BM[size_t(m)], observed, &visible, 500.0);
      detail::MarkerCost slow(chain, g.p_BM[size_t(m)], false, detail::PalmAxes{}, false, 0, false, observed,
                              &visible, 500.0);
      std::vector<std::vector<double>> blocks = {t, qv};
      for (const detail::ChainLink& l : chain.links)
        if (l.num_dofs > 0) blocks.emplace_back(angles.begin() + l.first_dof, angles.begin() + l.first_dof + l.num_dofs);
      const auto a = evaluate(fast, blocks), b = evaluate(slow, blocks);
      EXPECT_LT((a.r - b.r).cwiseAbs().maxCoeff(), 1e-9);
      for (size_t k = 0; k < blocks.size(); ++k) {
        const auto ja = k == 1 ? tangent(a.J[k], qv) : a.J[k];
        const auto jb = k == 1 ? tangent(b.J[k], qv) : b.J[k];
        EXPECT_LT((ja - jb).cwiseAbs().maxCoeff(), 1e-8) << "marker " << m << " block " << k;
      }
    }
    for (int s = 0; s < model.num_sensors(); ++s) {
      const detail::Chain chain = detail::make_chain(model, g, model.sensors()[size_t(s)].bone);
      detail::FastSensorCost fast(chain, g.R_BS[size_t(s)], 2, obs4, 10.0);
      detail::SensorCost slow(chain, g.R_BS[size_t(s)], 2, false, 2, obs4, 10.0);
      std::vector<std::vector<double>> blocks = {qv};
      for (const detail::ChainLink& l : chain.links)
        if (l.num_dofs > 0) blocks.emplace_back(angles.begin() + l.first_dof, angles.begin() + l.first_dof + l.num_dofs);
      blocks.push_back({0.3 * u(rng)});
      blocks.push_back({-0.1 * u(rng)});
      const auto a = evaluate(fast, blocks), b = evaluate(slow, blocks);
      EXPECT_LT((a.r - b.r).cwiseAbs().maxCoeff(), 1e-9);
      for (size_t k = 0; k < blocks.size(); ++k) {
        const auto ja = k == 0 ? tangent(a.J[k], qv) : a.J[k];
        const auto jb = k == 0 ? tangent(b.J[k], qv) : b.J[k];
        EXPECT_LT((ja - jb).cwiseAbs().maxCoeff(), 1e-8) << "sensor " << s << " block " << k;
      }
    }
  }
}

TEST(FastCost, InvisibleMarkerIsInert) {
  const hand::HandModel model = hand::HandModel::load(testing::config_path("hand/pavllo2018.toml"));
  const HandGeometry g = HandGeometry::from_model(model);
  const double observed[3] = {1, 2, 3};
  const uint8_t hidden = 0;
  const detail::Chain chain = detail::make_chain(model, g, model.markers()[5].bone);
  detail::FastMarkerCost cost(chain, g.p_BM[5], observed, &hidden, 1000.0);
  std::vector<std::vector<double>> blocks = {{0, 0, 0}, {1, 0, 0, 0}};
  for (const detail::ChainLink& l : chain.links)
    if (l.num_dofs > 0) blocks.emplace_back(size_t(l.num_dofs), 0.1);
  const auto e = evaluate(cost, blocks);
  EXPECT_EQ(e.r.norm(), 0.0);
  for (const auto& J : e.J) EXPECT_EQ(J.norm(), 0.0);
}

}  // namespace
}  // namespace fingertrack::fusion
