// The classical blend (ModelBundle::classical_blend): the affine filler's deformation measure,
// the model file round trip, the refusals, and the tracker's formula per cell.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/runtime/classical_estimate.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/tracker.h"
#include "runtime_test_util.h"

namespace fingertrack::runtime {
namespace {

using testing::TempDir;

// 7 markers on a rigid body; markers 5 and 6 may also bend away (non-affine deformation).
std::vector<double> frame(int t, double bend) {
  static const double P[7][3] = {{0, 0, 0},       {0.05, 0, 0},      {0, 0.06, 0},  {0, 0, 0.04},
                                 {0.04, 0.05, 0}, {0.02, 0.03, 0.05}, {0.06, 0.02, 0.03}};
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.03 * t, Eigen::Vector3d(0.2, 1, 0.4).normalized()).toRotationMatrix();
  std::vector<double> p(21);
  for (int m = 0; m < 7; ++m) {
    Eigen::Vector3d q(P[m][0], P[m][1], P[m][2]);
    if (m >= 5) q.z() += bend * (m - 4);
    const Eigen::Vector3d w = R * q + Eigen::Vector3d(0.01 * t, 0.2, 1.0);
    for (int k = 0; k < 3; ++k) p[size_t(3 * m + k)] = w[k];
  }
  return p;
}

TEST(AffineFiller, DeformationIsZeroForRigidMotionAndGrowsWithBending) {
  for (double bend : {0.0, 0.002, 0.01}) {
    AffineFiller f(7);
    std::vector<double> out(21);
    uint8_t vis[7] = {1, 1, 1, 1, 1, 1, 1};
    f.step(frame(0, 0.0).data(), vis, out.data());
    EXPECT_TRUE(std::isnan(f.deformation_m())) << "nothing hidden";
    vis[0] = 0;  // hidden: 6 visible markers, 2 of which bend
    f.step(frame(1, bend).data(), vis, out.data());
    if (bend == 0.0) {
      EXPECT_LT(f.deformation_m(), 1e-9);
      EXPECT_NEAR(out[0], frame(1, 0.0)[0], 1e-9) << "rigid motion: the affine estimate is exact";
    } else {
      EXPECT_GT(f.deformation_m(), 0.1 * bend);
      EXPECT_LT(f.deformation_m(), 3.0 * bend);
    }
  }
  // The fit's factorization is kept from refit to refit: frames of one visible set reuse it,
  // a new set refits it (a stale one would leave a residual on rigid motion).
  {
    AffineFiller g(7);
    std::vector<double> out(21);
    uint8_t all[7] = {1, 1, 1, 1, 1, 1, 1}, a[7] = {0, 1, 1, 1, 1, 1, 1},
            b[7] = {1, 1, 0, 1, 1, 1, 0};
    g.step(frame(0, 0.0).data(), all, out.data());
    for (int t = 1; t < 8; ++t) {
      g.step(frame(t, 0.0).data(), t < 4 ? a : b, out.data());
      EXPECT_LT(g.deformation_m(), 1e-9) << "frame " << t;
    }
    g.step(frame(8, 0.01).data(), b, out.data());  // marker 5 bends, seen by the fit of b
    EXPECT_GT(g.deformation_m(), 0.001);
  }
  // With 4 visible markers any affine map fits them: no evidence, counted as deformed.
  AffineFiller f(7);
  std::vector<double> out(21);
  uint8_t all[7] = {1, 1, 1, 1, 1, 1, 1}, four[7] = {1, 1, 1, 1, 0, 0, 0};
  f.step(frame(0, 0.0).data(), all, out.data());
  f.step(frame(1, 0.01).data(), four, out.data());
  EXPECT_TRUE(std::isinf(f.deformation_m()));
}

ModelBundle blended_bundle(float alpha) {
  ModelBundle b = testing::random_bundle(3);
  b.classical_blend.alpha.setConstant(b.num_markers(), b.classical_blend.bins(), alpha);
  return b;
}

TEST(ClassicalBlend, CellsFollowTheEdges) {
  const ClassicalBlend cb;
  EXPECT_EQ(cb.bins(), 5 * 4 * 4);
  EXPECT_EQ(cb.cell(0.0f, 0.0f, 0.0f), 0);
  EXPECT_EQ(cb.cell(0.02f, 0.0004f, 0.002f), 0);
  EXPECT_EQ(cb.cell(0.05f, 0.0f, 0.0f), 1 * 16);
  EXPECT_EQ(cb.cell(5.0f, 0.0f, 0.0f), 4 * 16);
  EXPECT_EQ(cb.cell(0.0f, 0.001f, 0.0f), 4);
  EXPECT_EQ(cb.cell(0.0f, 0.0f, 0.02f), 2);
  EXPECT_EQ(cb.cell(5.0f, 1.0f, 1.0f), cb.bins() - 1);
}

TEST(ClassicalBlend, ModelFileRoundTripAndRefusals) {
  TempDir dir;
  ModelBundle b = blended_bundle(0.25f);
  b.classical_blend.alpha(1, 7) = 0.75f;
  const std::string path = dir.file("blend.pt");
  save_model_file(path, b);
  const ModelBundle l = load_model_file(path);
  EXPECT_EQ(l.classical_blend.alpha, b.classical_blend.alpha);
  EXPECT_EQ(l.classical_blend.edges_s, b.classical_blend.edges_s);
  EXPECT_EQ(l.classical_blend.deformation_edges_m, b.classical_blend.deformation_edges_m);
  EXPECT_EQ(l.classical_blend.disagreement_edges_m, b.classical_blend.disagreement_edges_m);
  EXPECT_NE(l.describe().find("classical blend 5 markers x 80 cells"), std::string::npos) << l.describe();
  // Without a blend nothing is written and nothing comes back.
  const std::string plain = dir.file("plain.pt");
  save_model_file(plain, testing::random_bundle(3));
  EXPECT_FALSE(load_model_file(plain).classical_blend.enabled());

  ModelBundle bad = blended_bundle(0.5f);
  bad.classical_blend.alpha(0, 0) = 1.5f;
  EXPECT_NE(testing::error_of([&] { bad.validate("m.pt"); }).find("alpha must lie in [0, 1]"),
            std::string::npos);
  bad = blended_bundle(0.5f);
  bad.classical_blend.alpha.conservativeResize(5, 10);
  EXPECT_NE(testing::error_of([&] { bad.validate("m.pt"); }).find("expected 5 x 80"), std::string::npos);
  bad = blended_bundle(0.5f);
  bad.classical_blend.disagreement_edges_m = {0.01f, 0.005f};
  EXPECT_NE(testing::error_of([&] { bad.validate("m.pt"); }).find("disagreement_edges_m[1]"),
            std::string::npos);
}

// Hidden markers are classical + alpha (network - classical) with the cell the tracker reports.
TEST(ClassicalBlend, TrackerBlendsPerCellAndNeverFeedsTheNetworkSide) {
  ModelBundle half = blended_bundle(0.5f), none = testing::random_bundle(3);
  TrackerOptions o;
  Tracker th(half, o), tn(none, o);
  const Eigen::Matrix3Xf T = none.template_H;
  std::vector<float> p(15);
  int blended = 0;
  for (int t = 0; t < 80; ++t) {
    const Eigen::Matrix3f R =
        Eigen::AngleAxisf(0.02f * t, Eigen::Vector3f(0.3f, 1.0f, 0.1f).normalized()).toRotationMatrix();
    for (int m = 0; m < 5; ++m) {
      Eigen::Vector3f q = T.col(m);
      if (m >= 3) q.y() += 0.01f * std::sin(0.2f * t);
      const Eigen::Vector3f w = R * q + Eigen::Vector3f(0.005f * t, 0.0f, 1.0f);
      for (int k = 0; k < 3; ++k) p[size_t(3 * m + k)] = w[k];
    }
    uint8_t vis[5] = {1, 1, 1, 1, 1};
    if (t >= 20 && t < 60) vis[4] = 0;
    const TrackerFrame& fh = th.update(t / 60.0, p.data(), vis, 5);
    const TrackerFrame& fn = tn.update(t / 60.0, p.data(), vis, 5);
    ASSERT_EQ(fh.status, TrackStatus::kTracked);
    const Tracker::BlendInputs& in = th.blend_inputs();
    EXPECT_TRUE(tn.blend_inputs().cell.empty()) << "no blend: no inputs kept";
    for (int m = 0; m < 5; ++m) {
      if (vis[m]) {
        EXPECT_EQ(in.cell[size_t(m)], -1);
        continue;
      }
      ASSERT_GE(in.cell[size_t(m)], 0);
      ++blended;
      for (int k = 0; k < 3; ++k) {
        const size_t i = size_t(3 * m + k);
        // The network's side is the unblended tracker's, frame after frame.
        EXPECT_NEAR(in.network_W[i], fn.p_W[i], 1e-5);
        EXPECT_NEAR(fh.p_W[i], in.classical_W[i] + 0.5f * (in.network_W[i] - in.classical_W[i]), 1e-5);
      }
    }
  }
  EXPECT_EQ(blended, 40);
  // The option switches it off.
  o.use_classical_blend = false;
  Tracker off(half, o);
  EXPECT_TRUE(off.blend_inputs().cell.empty());
}

}  // namespace
}  // namespace fingertrack::runtime
