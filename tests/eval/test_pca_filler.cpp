// The PCA gap filler on data lying in a low-rank subspace (exact), and bad inputs.
#include "fingertrack/eval/pca_filler.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "fingertrack/core/error.h"

namespace fingertrack::eval {
namespace {

constexpr int kM = 9;

// Object-space frames: 3 rigid alignment markers, 6 markers moving in a rank-3 subspace;
// each frame placed in world by a random rigid motion.
struct LowRankData {
  Eigen::VectorXd mu;
  Eigen::MatrixXd U;  // 27 x 3
  std::vector<double> world;  // N x 27
  std::vector<Eigen::VectorXd> object;
};

LowRankData make_data(int N, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  LowRankData d;
  d.mu.resize(3 * kM);
  for (int i = 0; i < 3 * kM; ++i) d.mu[i] = 0.05 * g(rng);
  d.U = Eigen::MatrixXd::Zero(3 * kM, 3);
  for (int i = 9; i < 3 * kM; ++i)
    for (int c = 0; c < 3; ++c) d.U(i, c) = 0.01 * g(rng);
  for (int n = 0; n < N; ++n) {
    Eigen::Vector3d z(g(rng), g(rng), g(rng));
    const Eigen::VectorXd o = d.mu + d.U * z;
    const Eigen::Matrix3d R =
        Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
    const Eigen::Vector3d t(g(rng), g(rng), g(rng));
    for (int m = 0; m < kM; ++m) {
      const Eigen::Vector3d p = R * o.segment<3>(3 * m) + t;
      for (int k = 0; k < 3; ++k) d.world.push_back(p[k]);
    }
    d.object.push_back(o);
  }
  return d;
}

TEST(PcaGapFiller, LowRankSubspaceExact) {
  const LowRankData train = make_data(400, 1);
  PcaOptions o;
  o.alignment_markers = {0, 1, 2};
  PcaFitSummary s;
  PcaGapFiller f = PcaGapFiller::fit(train.world, kM, o, &s);
  EXPECT_EQ(s.rank, 3);
  EXPECT_EQ(s.frames_used, 400);
  // New frames of the same model: other coefficients and world motions.
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  double out[3 * kM];
  for (int n = 0; n < 50; ++n) {
    const Eigen::VectorXd o = train.mu + train.U * Eigen::Vector3d(g(rng), g(rng), g(rng));
    const Eigen::Matrix3d R =
        Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
    const Eigen::Vector3d t(g(rng), g(rng), g(rng));
    double p[3 * kM];
    for (int m = 0; m < kM; ++m) {
      const Eigen::Vector3d w = R * o.segment<3>(3 * m) + t;
      for (int k = 0; k < 3; ++k) p[3 * m + k] = w[k];
    }
    double truth[3 * kM];
    std::copy(p, p + 3 * kM, truth);
    uint8_t vis[kM];
    std::fill(vis, vis + kM, 1);
    vis[4] = vis[7] = 0;  // two finger markers hidden
    for (int m : {4, 7})
      for (int k = 0; k < 3; ++k) p[3 * m + k] = std::nan("");
    f.step(0, p, vis, out);
    for (int i = 0; i < 3 * kM; ++i) ASSERT_NEAR(out[i], truth[i], 1e-6) << "frame " << n;
  }
}

TEST(PcaGapFiller, RankFollowsVarianceAndCap) {
  const LowRankData train = make_data(200, 3);
  PcaOptions o;
  o.alignment_markers = {0, 1, 2};
  o.max_rank = 2;
  PcaFitSummary s;
  PcaGapFiller::fit(train.world, kM, o, &s);
  EXPECT_EQ(s.rank, 2);
  EXPECT_LT(s.variance_kept, 1.0);
}

TEST(PcaGapFiller, BadInput) {
  PcaOptions o;
  EXPECT_THROW(PcaGapFiller::fit(std::vector<double>(27, 0.0), kM, o), core::InputError);  // 1 frame
  EXPECT_THROW(PcaGapFiller::fit(std::vector<double>(28, 0.0), kM, o), core::InputError);
  o.variance_kept = 1.5;
  EXPECT_THROW(PcaGapFiller::fit(make_data(10, 1).world, kM, o), core::InputError);
  PcaOptions bad_index;
  bad_index.alignment_markers = {0, 1, 12};
  EXPECT_THROW(PcaGapFiller::fit(make_data(10, 1).world, kM, bad_index), core::InputError);
}

}  // namespace
}  // namespace fingertrack::eval
