// Each baseline on a constructed motion where its answer is known.
#include "fingertrack/eval/baselines.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "../runtime/random_nets.h"
#include "fingertrack/runtime/tracker.h"

namespace fingertrack::eval {
namespace {

constexpr int kM = 9;

// A non-coplanar marker set (metres).
Eigen::Matrix3Xd shape() {
  Eigen::Matrix3Xd P(3, kM);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int m = 0; m < kM; ++m) P.col(m) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return P;
}

void flatten(const Eigen::Matrix3Xd& P, double* out) {
  for (int m = 0; m < P.cols(); ++m)
    for (int k = 0; k < 3; ++k) out[3 * m + k] = P(k, m);
}

TEST(LastKnownPosition, StaticMarkerExact) {
  LastKnownPosition f(kM);
  const Eigen::Matrix3Xd P = shape();
  double p[3 * kM], out[3 * kM];
  flatten(P, p);
  uint8_t vis[kM];
  std::fill(vis, vis + kM, 1);
  f.step(0.0, p, vis, out);
  vis[4] = 0;
  for (int i = 0; i < 3; ++i) p[12 + i] = std::nan("");
  for (int t = 1; t < 50; ++t) {
    f.step(t / 60.0, p, vis, out);
    for (int k = 0; k < 3; ++k) ASSERT_DOUBLE_EQ(out[12 + k], P(k, 4));
    ASSERT_DOUBLE_EQ(out[0], P(0, 0));
  }
}

TEST(LastKnownPosition, NeverSeenIsNaN) {
  LastKnownPosition f(2);
  const double p[6] = {0, 0, 0, std::nan(""), std::nan(""), std::nan("")};
  const uint8_t vis[2] = {1, 0};
  double out[6];
  f.step(0, p, vis, out);
  EXPECT_TRUE(std::isnan(out[3]));
  EXPECT_EQ(out[0], 0.0);
}

TEST(MovingAverageVelocity, ConstantVelocityExact) {
  const int M = 2;
  MovingAverageVelocity f(M, 20);
  const Eigen::Vector3d v0(0.3, -0.1, 0.05), v1(-0.2, 0.4, 0.0);  // m/s
  const double fps = 60;
  double out[6];
  for (int t = 0; t < 200; ++t) {
    const double time = t / fps;
    const Eigen::Vector3d p0 = Eigen::Vector3d(0.1, 0.2, 0.3) + v0 * time;
    const Eigen::Vector3d p1 = Eigen::Vector3d(-0.1, 0.0, 0.1) + v1 * time;
    double p[6] = {p0.x(), p0.y(), p0.z(), p1.x(), p1.y(), p1.z()};
    // Marker 1 hidden for frames 30..89 (1 s), marker 0 for 120..130.
    uint8_t vis[2] = {uint8_t(t >= 120 && t <= 130 ? 0 : 1), uint8_t(t >= 30 && t < 90 ? 0 : 1)};
    for (int m = 0; m < 2; ++m)
      if (!vis[m])
        for (int k = 0; k < 3; ++k) p[3 * m + k] = std::nan("");
    f.step(time, p, vis, out);
    for (int k = 0; k < 3; ++k) {
      ASSERT_NEAR(out[k], p0[k], 1e-12) << "frame " << t;
      ASSERT_NEAR(out[3 + k], p1[k], 1e-12) << "frame " << t;
    }
  }
}

TEST(MovingAverageVelocity, AveragesTheLastWindowVelocities) {
  // 1-D motion along x with velocities 1, 1, 1, then 4 (m/frame at fps 1), window 2.
  MovingAverageVelocity f(1, 2);
  const double xs[] = {0, 1, 2, 3, 7};
  double out[3];
  const uint8_t vis1 = 1, vis0 = 0;
  for (int t = 0; t < 5; ++t) {
    const double p[3] = {xs[t], 0, 0};
    f.step(t, p, &vis1, out);
  }
  const double hidden[3] = {std::nan(""), std::nan(""), std::nan("")};
  f.step(5, hidden, &vis0, out);
  EXPECT_NEAR(out[0], 7 + (1 + 4) / 2.0, 1e-12);  // mean of the last two velocities
}

TEST(AffineCombination, WeightsSumToOneAndReproduce) {
  const Eigen::Matrix3Xd P = shape();
  const Eigen::Matrix3Xd X = P.leftCols(5);
  const Eigen::Vector3d y = P.col(7);
  const Eigen::VectorXd w = AffineCombination::affine_weights(X, y);
  EXPECT_NEAR(w.sum(), 1.0, 1e-12);
  EXPECT_LT((X * w - y).norm(), 1e-12);
  // Three sources: still sums to one; reproduces the in-plane part.
  const Eigen::VectorXd w3 = AffineCombination::affine_weights(P.leftCols(3), y);
  EXPECT_NEAR(w3.sum(), 1.0, 1e-12);
  const Eigen::Vector3d n =
      (P.col(1) - P.col(0)).cross(P.col(2) - P.col(0)).normalized();
  const Eigen::Vector3d r = P.leftCols(3) * w3 - y;
  EXPECT_LT((r - r.dot(n) * n).norm(), 1e-12) << "residual must be along the plane normal";
}

TEST(AffineCombination, RigidMotionExact) {
  AffineCombination f(kM);
  const Eigen::Matrix3Xd P = shape();
  double p[3 * kM], out[3 * kM];
  uint8_t vis[kM];
  for (int t = 0; t < 120; ++t) {
    const double a = 0.02 * t;
    const Eigen::Matrix3d R =
        (Eigen::AngleAxisd(a, Eigen::Vector3d(1, 2, 3).normalized()) *
         Eigen::AngleAxisd(0.5 * a, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    const Eigen::Vector3d tr(0.01 * t, std::sin(a), -0.3 + 0.002 * t);
    const Eigen::Matrix3Xd Q = (R * P).colwise() + tr;
    flatten(Q, p);
    std::fill(vis, vis + kM, 1);
    if (t >= 10) vis[3] = 0;          // hidden from frame 10 on
    if (t >= 40 && t < 80) vis[6] = 0;  // a second one later: the set changes twice
    for (int m = 0; m < kM; ++m)
      if (!vis[m])
        for (int k = 0; k < 3; ++k) p[3 * m + k] = std::nan("");
    f.step(t / 60.0, p, vis, out);
    for (int m = 0; m < kM; ++m)
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(out[3 * m + k], Q(k, m), 1e-10) << t << " " << m;
  }
}

TEST(AffineCombination, ChainsOnThePreviousOutput) {
  // One complete frame, then two random markers hidden on every frame: the previous frame's
  // output (observed + predicted) is the reference, and under rigid motion it stays exact.
  AffineCombination f(kM);
  const Eigen::Matrix3Xd P = shape();
  double p[3 * kM], out[3 * kM];
  uint8_t vis[kM];
  std::mt19937 rng(11);
  int predicted = 0;
  for (int t = 0; t < 100; ++t) {
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(0.03 * t, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix();
    const Eigen::Matrix3Xd Q = (R * P).colwise() + Eigen::Vector3d(0.01 * t, 0, 0);
    flatten(Q, p);
    std::fill(vis, vis + kM, 1);
    const int a = int(rng() % kM), b = (a + 1 + int(rng() % (kM - 1))) % kM;
    if (t > 0) {
      vis[a] = vis[b] = 0;
      for (int m : {a, b})
        for (int k = 0; k < 3; ++k) p[3 * m + k] = std::nan("");
    }
    f.step(t / 60.0, p, vis, out);
    if (t == 0) continue;
    for (int m : {a, b}) {
      ++predicted;
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(out[3 * m + k], Q(k, m), 1e-9) << t;
    }
  }
  EXPECT_EQ(predicted, 198);
}

TEST(AffineCombination, NoCompleteFrameYetIsNaN) {
  AffineCombination f(4);
  double p[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, std::nan(""), std::nan(""), std::nan("")};
  const uint8_t vis[4] = {1, 1, 1, 0};
  double out[12];
  f.step(0, p, vis, out);
  EXPECT_TRUE(std::isnan(out[9]));
  EXPECT_EQ(out[3], 1.0);
}

// The tracker's classical blend at alpha 0 fills the hidden markers with this baseline's
// estimate, on a non-rigid motion with a visible set that changes often; at alpha 1 with its
// network's estimate, as without a blend (the blend never feeds the network's side).
TEST(AffineCombination, IsTheTrackersClassicalBlendAtAlphaZero) {
  const Eigen::Matrix3Xd P = shape();
  runtime::ModelBundle b;
  for (int m = 0; m < kM; ++m) b.marker_names.push_back("M" + std::to_string(m));
  b.alignment_markers = {0, 1, 2};
  b.template_H = P.cast<float>();
  b.marker_net = testing::random_mlp({3 * kM, 16, 3 * kM}, 3, 0.05f);
  runtime::ModelBundle b0 = b, b1 = b;
  b0.classical_blend.alpha.setZero(kM, b.classical_blend.bins());
  b1.classical_blend.alpha.setOnes(kM, b.classical_blend.bins());
  runtime::TrackerOptions o, no_smoothing;
  no_smoothing.smooth_reentry = false;  // re-entry smoothing is added on top of either estimate
  runtime::Tracker tracker(b0, no_smoothing), at_one(b1, o), unblended(b, o);
  AffineCombination f(kM);
  double p[3 * kM], out[3 * kM];
  float pf[3 * kM];
  uint8_t vis[kM];
  std::mt19937 rng(5);
  int compared = 0;
  double worst = 0.0, worst_one = 0.0;
  for (int t = 0; t < 200; ++t) {
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(0.02 * t, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    Eigen::Matrix3Xd Q = (R * P).colwise() + Eigen::Vector3d(0.01 * t, 0.3, 1.0);
    for (int m = 3; m < kM; ++m)  // fingers that bend: not an affine motion
      Q.col(m) += 0.02 * Eigen::Vector3d(std::sin(0.05 * t + m), std::cos(0.07 * t * m), 0.3 * std::sin(0.1 * t));
    std::fill(vis, vis + kM, 1);
    if (t > 0 && t % 25 < 15) vis[3 + int(rng() % 6)] = 0;   // the visible set changes often
    if (t > 50 && t < 120) vis[8] = 0;                      // and one long occlusion
    flatten(Q, p);
    for (int m = 0; m < kM; ++m)
      for (int k = 0; k < 3; ++k) {
        if (!vis[m]) p[3 * m + k] = std::nan("");
        pf[3 * m + k] = float(p[3 * m + k]);
        p[3 * m + k] = vis[m] ? double(pf[3 * m + k]) : p[3 * m + k];  // the tracker's floats
      }
    f.step(t / 100.0, p, vis, out);
    const runtime::TrackerFrame& fr = tracker.update(t / 100.0, pf, vis, kM);
    const runtime::TrackerFrame& f1 = at_one.update(t / 100.0, pf, vis, kM);
    const runtime::TrackerFrame& fu = unblended.update(t / 100.0, pf, vis, kM);
    ASSERT_EQ(fr.status, runtime::TrackStatus::kTracked);
    for (int m = 0; m < kM; ++m) {
      if (vis[m] || !std::isfinite(out[3 * m])) continue;
      ++compared;
      for (int k = 0; k < 3; ++k) {
        worst = std::max(worst, std::abs(fr.p_W[3 * m + k] - out[3 * m + k]));
        worst_one = std::max(worst_one, double(std::abs(f1.p_W[3 * m + k] - fu.p_W[3 * m + k])));
      }
    }
  }
  EXPECT_GT(compared, 100);
  EXPECT_LT(worst, 2e-5) << "metres";
  EXPECT_LT(worst_one, 1e-6) << "metres";
}

}  // namespace
}  // namespace fingertrack::eval
