// The retargeting's chain solve (libs/sim/src/chain_solver.h): segment directions of a
// finger posed by the hand's forward kinematics come back to the angles that posed it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <Eigen/Dense>
#include <random>

#include "../../libs/sim/src/chain_solver.h"
#include "fingertrack/hand/hand_model.h"
#include "test_support.h"

namespace fingertrack::sim {
namespace {

using detail::Chain;

// Every finger of the model as retarget() builds it, all joints mapped.
std::vector<Chain> all_fingers(const hand::HandModel& m, const hand::HandData& rest) {
  std::vector<Chain> out;
  for (int first = 1; first < m.num_bones(); ++first) {
    if (m.bones()[size_t(first)].parent != 0) continue;
    Chain c;
    c.bones.push_back(first);
    for (int b = first + 1; b < m.num_bones(); ++b)
      if (m.bones()[size_t(b)].parent == c.bones.back()) c.bones.push_back(b);
    for (size_t i = 0; i < c.bones.size(); ++i) {
      const hand::BoneSpec& bs = m.bones()[size_t(c.bones[i])];
      for (int k = 0; k < bs.num_dofs; ++k) c.dofs.push_back(bs.first_dof + k);
      c.src.push_back(int(i));
      if (i > 0) c.segments.push_back({int(i) - 1, int(i)});
    }
    c.X_H_base = rest.X_WB[0];
    out.push_back(std::move(c));
  }
  return out;
}

Eigen::VectorXd chain_angles(const Chain& c, const std::vector<double>& q) {
  Eigen::VectorXd out(Eigen::Index(c.dofs.size()));
  for (size_t i = 0; i < c.dofs.size(); ++i) out[Eigen::Index(i)] = q[size_t(c.dofs[i])];
  return out;
}

// The chain's unit segment directions, stacked.
Eigen::VectorXd directions(const hand::HandModel& m, const Chain& c, const Eigen::VectorXd& q) {
  std::vector<Eigen::Vector3d> p;
  detail::chain_positions(m, c, q.data(), &p);
  Eigen::VectorXd out(Eigen::Index(3 * c.segments.size()));
  for (size_t s = 0; s < c.segments.size(); ++s)
    out.segment<3>(Eigen::Index(3 * s)) = (p[size_t(c.segments[s].second)] - p[size_t(c.segments[s].first)]).normalized();
  return out;
}

// Central differences: truncation ~1e-12 at h = 1e-6.
Eigen::MatrixXd direction_jacobian(const hand::HandModel& m, const Chain& c, const Eigen::VectorXd& q) {
  constexpr double h = 1e-6;
  Eigen::MatrixXd J(Eigen::Index(3 * c.segments.size()), q.size());
  for (Eigen::Index k = 0; k < q.size(); ++k) {
    Eigen::VectorXd a = q, b = q;
    a[k] += h;
    b[k] -= h;
    J.col(k) = (directions(m, c, a) - directions(m, c, b)) / (2 * h);
  }
  return J;
}

TEST(ChainSolver, ReachesTheAnglesOfAChainPosedByForwardKinematics) {
  for (const char* cfg : {"hand/pavllo2018.toml", "hand/qualisys-glove13.toml"}) {
    const hand::HandModel m = hand::HandModel::load(fingertrack::testing::config_path(cfg));
    hand::HandData rest = m.make_data(), posed = m.make_data();
    const std::vector<double> zero(size_t(m.num_dofs()), 0.0);
    m.forward_kinematics(Eigen::Isometry3d::Identity(), zero.data(), &rest);
    const std::vector<Chain> fingers = all_fingers(m, rest);
    ASSERT_EQ(fingers.size(), 5u) << cfg;
    std::mt19937 rng(5);
    double worst = 0.0, worst_bias = 0.0;
    for (int trial = 0; trial < 40; ++trial) {
      // Bent (20..80 % of each range) so that the geometry decides every DoF.
      std::vector<double> q(size_t(m.num_dofs()));
      for (int j = 0; j < m.num_dofs(); ++j) {
        const hand::DofSpec& d = m.dofs()[size_t(j)];
        q[size_t(j)] = d.lower + std::uniform_real_distribution<double>(0.2, 0.8)(rng) * (d.upper - d.lower);
      }
      m.forward_kinematics(Eigen::Isometry3d::Identity(), q.data(), &posed);
      for (const Chain& c : fingers) {
        std::vector<Eigen::Vector3d> target;
        for (const auto& [a, b] : c.segments)
          target.push_back(
              (posed.X_WB[size_t(c.bones[size_t(b)])].translation() - posed.X_WB[size_t(c.bones[size_t(a)])].translation())
                  .normalized());
        // A warm start 0.1 rad off every angle (a fast motion between frames).
        std::vector<double> x;
        for (size_t i = 0; i < c.dofs.size(); ++i) x.push_back(q[size_t(c.dofs[i])] + (i % 2 ? 0.1 : -0.1));
        detail::solve_chain(m, c, target, x.data());
        // The regularization toward 0 is the only difference from the posing angles: to
        // first order -(J'J + l^2 I)^-1 l^2 q, J the Jacobian of the unit directions (up to
        // 1.3e-4 rad here; the solve lands within 2e-8 of it, second-order terms).
        const Eigen::VectorXd q_c = chain_angles(c, q);
        const Eigen::MatrixXd J = direction_jacobian(m, c, q_c);
        const double l2 = detail::kChainRegularization * detail::kChainRegularization;
        const Eigen::MatrixXd A = J.transpose() * J + l2 * Eigen::MatrixXd::Identity(J.cols(), J.cols());
        const Eigen::VectorXd expected = q_c - A.ldlt().solve(l2 * q_c);
        for (size_t i = 0; i < c.dofs.size(); ++i) {
          const double e = std::abs(x[i] - expected[Eigen::Index(i)]);
          worst = std::max(worst, e);
          worst_bias = std::max(worst_bias, std::abs(expected[Eigen::Index(i)] - q_c[Eigen::Index(i)]));
          EXPECT_LT(e, 1e-6) << cfg << " trial " << trial << " " << m.dofs()[size_t(c.dofs[i])].name;
        }
        std::vector<Eigen::Vector3d> p;
        detail::chain_positions(m, c, x.data(), &p);
        for (size_t s = 0; s < c.segments.size(); ++s) {
          const auto [a, b] = c.segments[s];
          EXPECT_LT(((p[size_t(b)] - p[size_t(a)]).normalized() - target[s]).norm(), 1e-5) << cfg;
        }
      }
    }
    std::printf("%s: solved - expected angles up to %.3g rad; regularization bias up to %.3g rad\n", cfg, worst,
                worst_bias);
  }
}

}  // namespace
}  // namespace fingertrack::sim
