#include "fingertrack/fusion/glove_angles.h"

#include <gtest/gtest.h>

#include <random>

#include "fingertrack/core/rotation.h"
#include "fingertrack/fusion/geometry.h"
#include "sim_util.h"

namespace fingertrack::fusion {
namespace {

TEST(GloveAngles, DecomposesOneTwoAndThreeAxes) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  const int axes_sets[][3] = {{0, 1, 2}, {2, 0, 1}, {1, 0, 2}, {0, 1, 0}};
  for (const auto& ax : axes_sets) {
    for (int n = 1; n <= 3; ++n) {
      if (n == 3 && ax[2] == ax[0]) continue;
      double q[3] = {u(rng), u(rng), u(rng)};
      Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
      for (int i = 0; i < n; ++i) R = R * core::axis_rotation(ax[i], q[i]);
      double out[3] = {0, 0, 0};
      GloveAngleSolver::decompose(R, ax, n, out);
      for (int i = 0; i < n; ++i) EXPECT_NEAR(out[i], q[i], 1e-9) << "axes " << ax[0] << ax[1] << ax[2] << " n " << n;
    }
  }
  // Repeated axes fall back to least squares: x then x sums.
  const int xx[2] = {0, 0};
  double out[2];
  GloveAngleSolver::decompose(core::axis_rotation(0, 0.9), xx, 2, out);
  EXPECT_NEAR(out[0] + out[1], 0.9, 1e-9);
}

TEST(GloveAngles, PerfectGloveGivesTheAngles) {
  const hand::HandModel model = testing_util::pavllo_model();
  const HandGeometry g = HandGeometry::from_model(model);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> q;
  for (const hand::DofSpec& d : model.dofs()) q.push_back(d.lower + (d.upper - d.lower) * (0.1 + 0.5 * u(rng)));
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = core::exp_so3(Eigen::Vector3d(0.3, 1.0, -0.4));
  std::vector<Eigen::Quaterniond> R_WS;
  geometry_fk(model, g, X, q.data(), nullptr, nullptr, &R_WS);
  std::vector<double> obs;
  for (const auto& r : R_WS) obs.insert(obs.end(), {r.w(), r.x(), r.y(), r.z()});
  GloveAngleSolver solver(model, g.R_BS);
  std::vector<double> est(q.size());
  solver.solve(obs.data(), est.data());
  for (size_t k = 0; k < q.size(); ++k) EXPECT_NEAR(est[k], q[k], 1e-9) << model.dofs()[k].name;
}

TEST(GloveAngles, ACommonHeadingDoesNotChangeTheAngles) {
  const hand::HandModel model = testing_util::pavllo_model();
  const HandGeometry g = HandGeometry::from_model(model);
  std::vector<double> q(size_t(model.num_dofs()), 0.2);
  std::vector<Eigen::Quaterniond> R_WS;
  geometry_fk(model, g, Eigen::Isometry3d::Identity(), q.data(), nullptr, nullptr, &R_WS);
  const Eigen::Quaterniond h(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  std::vector<double> obs;
  for (const auto& r : R_WS) {
    const Eigen::Quaterniond o = h * r;
    obs.insert(obs.end(), {o.w(), o.x(), o.y(), o.z()});
  }
  GloveAngleSolver solver(model, g.R_BS);
  std::vector<double> est(q.size());
  solver.solve(obs.data(), est.data());
  for (size_t k = 0; k < q.size(); ++k) EXPECT_NEAR(est[k], q[k], 1e-9);
}

}  // namespace
}  // namespace fingertrack::fusion
