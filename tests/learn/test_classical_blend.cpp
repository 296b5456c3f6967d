// Fitting the classical blend on a val split (learn/classical_blend.h): a network that is
// worse than the affine combination gets alpha near 0 where the val data says so, the fitted
// blend is never worse than the affine combination on its samples, the file round trip, and
// the refusals.
#include "fingertrack/learn/classical_blend.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "../runtime/runtime_test_util.h"
#include "fingertrack/core/error.h"

namespace fingertrack::learn {
namespace {

// A rigid hand moving for `frames` at 60 Hz: the affine combination is exact, a random
// network is not.
SequenceSplit rigid_split(const Eigen::Matrix3Xf& T, int frames) {
  SequenceSplit s;
  s.name = "val";
  s.num_markers = int(T.cols());
  s.frames = frames;
  const int M = s.num_markers;
  for (int t = 0; t < frames; ++t) {
    const Eigen::Matrix3f R = Eigen::AngleAxisf(0.01f * t, Eigen::Vector3f(0.2f, 1.0f, 0.3f).normalized())
                                  .toRotationMatrix();
    for (int m = 0; m < M; ++m) {
      const Eigen::Vector3f w = R * T.col(m) + Eigen::Vector3f(0.002f * t, 0.1f, 1.0f);
      for (int k = 0; k < 3; ++k) s.p_W.push_back(w[k]);
      s.seen.push_back(1);
    }
    s.time.push_back(t / 60.0);
  }
  s.run_begin = {0};
  s.run_end = {frames};
  s.run_session = {0};
  return s;
}

TEST(ClassicalBlendFit, AWorseNetworkGivesWayToTheAffineCombination) {
  const runtime::ModelBundle b = testing::random_bundle(4);
  const SequenceSplit val = rigid_split(b.template_H, 1200);
  BlendCalibrationOptions o;
  o.scenarios = {"per-frame-k1", "temporal-0-1s"};
  o.min_samples = 20;
  BlendCalibrationSummary s;
  const runtime::ClassicalBlend blend = calibrate_classical_blend(b, val, o, runtime::TrackerOptions{}, &s);
  ASSERT_TRUE(blend.enabled());
  EXPECT_EQ(blend.alpha.rows(), 5);
  EXPECT_EQ(blend.alpha.cols(), blend.bins());
  EXPECT_TRUE((blend.alpha.array() >= 0.0f).all() && (blend.alpha.array() <= 1.0f).all());
  ASSERT_EQ(s.rows.size(), 3u);
  EXPECT_EQ(s.rows.back().scenario, "all");
  EXPECT_GT(s.samples, 500);
  EXPECT_GT(s.cells_used, 0);
  for (const BlendCalibrationSummary::Row& r : s.rows) {
    SCOPED_TRACE(r.scenario);
    EXPECT_GT(r.network_m, 3.0 * r.classical_m + 1e-4) << "the random network is the worse one";
    EXPECT_LE(r.blend_m, r.classical_m * 1.01 + 1e-6);
  }
  EXPECT_NE(s.report().find("per-frame-k1"), std::string::npos) << s.report();
}

// A scenario that hid no known sample (the recording's own gaps fell on rejected markers)
// has no RMSE: said, not printed as 0 cm.
TEST(ClassicalBlendFit, ReportSaysWhenAScenarioHadNoSamples) {
  BlendCalibrationSummary s;
  s.rows = {{"recorded", 0, 0.0, 0.0, 0.0}, {"all", 12, 0.01, 0.02, 0.009}};
  s.cells = 80;
  s.cells_used = 3;
  const std::string r = s.report();
  EXPECT_NE(r.find(": recorded no samples; all 12 samples: network 1.000 cm, affine 2.000, blend 0.900"), std::string::npos)
      << r;
  EXPECT_EQ(r.find("0.000"), std::string::npos) << r;
}

TEST(ClassicalBlendFit, FileRoundTripAndRefusals) {
  testing::TempDir dir;
  runtime::ClassicalBlend b;
  b.alpha = Eigen::MatrixXf::Constant(5, b.bins(), 0.5f);
  b.alpha(2, 3) = 0.0f;
  const std::string path = dir.file("classical_blend.toml");
  write_classical_blend(path, b);
  const runtime::ClassicalBlend r = read_classical_blend(path, 5);
  EXPECT_EQ(r.alpha, b.alpha);
  EXPECT_EQ(r.edges_s, b.edges_s);
  EXPECT_NE(testing::error_of([&] { read_classical_blend(path, 6); }).find("6 rows"), std::string::npos);

  // A val split too short for any hidden sample with an affine estimate.
  const runtime::ModelBundle m = testing::random_bundle(4);
  const SequenceSplit tiny = rigid_split(m.template_H, 2);
  BlendCalibrationOptions o;
  o.scenarios = {"per-frame-k1"};
  EXPECT_NE(testing::error_of([&] { calibrate_classical_blend(m, tiny, o, runtime::TrackerOptions{}); })
                .find("too short to fit the blend"),
            std::string::npos);
  o.scenarios = {"per-frame-k9"};
  EXPECT_NE(testing::error_of([&] { o.validate("config"); }).find("marker.blend.scenarios"),
            std::string::npos);
}

}  // namespace
}  // namespace fingertrack::learn
