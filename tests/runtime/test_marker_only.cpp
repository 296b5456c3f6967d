// Marker-only models (trained with `train --model marker`): no joint net, no joint names.
// The file round-trips, the TorchScript forward is the marker network, and the tracker fills
// the same markers as a full model with the same marker network while reporting no angles.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "fingertrack/core/error.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/script_model.h"
#include "fingertrack/runtime/tracker.h"
#include "runtime_test_util.h"

namespace fingertrack::runtime {
namespace {

using testing::random_bundle;
using testing::error_of;
using testing::TempDir;

ModelBundle marker_only(ModelBundle b) {
  b.joint_net = Mlp();
  b.joint_norm = Normalization();
  b.joint_names.clear();
  return b;
}

TEST(MarkerOnlyModel, FileRoundTripsWithoutAJointNet) {
  TempDir dir;
  const ModelBundle b = marker_only(random_bundle(3, true));
  EXPECT_FALSE(b.has_joints());
  EXPECT_NO_THROW(b.validate("bundle"));
  const std::string path = dir.file("markers.pt");
  save_model_file(path, b);
  const ModelBundle l = load_model_file(path);
  EXPECT_FALSE(l.has_joints());
  EXPECT_TRUE(l.joint_names.empty());
  EXPECT_TRUE(l.joint_norm.identity());
  EXPECT_EQ(std::get<Mlp>(l.marker_net).describe(), std::get<Mlp>(b.marker_net).describe());
  EXPECT_EQ(l.marker_norm.input_std, b.marker_norm.input_std);
  // forward() is the marker network; there is no predict_joints.
  const ScriptModel sm(path);
  RowMatrixXf x(2, b.marker_net_inputs());
  for (int i = 0; i < x.size(); ++i) x.data()[i] = 0.02f * std::sin(0.3f * float(i));
  EXPECT_LT((sm.forward(x) - sm.predict_markers(x)).cwiseAbs().maxCoeff(), 1e-7f);
  EXPECT_THROW(sm.run("predict_joints", x), core::InputError);
}

TEST(MarkerOnlyModel, InconsistentBundlesAreRefused) {
  ModelBundle b = marker_only(random_bundle(4));
  b.joint_names = {"j0.x"};
  EXPECT_NE(error_of([&] { b.validate("m"); }).find("no joint net"), std::string::npos);
  b = marker_only(random_bundle(4));
  b.joint_norm.output_mean = Eigen::VectorXf::Ones(1);
  EXPECT_NE(error_of([&] { b.validate("m"); }).find("joint_net normalization"), std::string::npos);
}

TEST(MarkerOnlyModel, TrackerFillsTheSameMarkersAndReportsNoAngles) {
  const ModelBundle full = random_bundle(7);
  Tracker a(full), m(marker_only(full));
  EXPECT_EQ(m.num_joints(), 0);
  EXPECT_EQ(m.hand_model(), nullptr);
  EXPECT_TRUE(m.bone_names().empty());
  const int M = full.num_markers();
  std::vector<float> p(3 * M);
  std::vector<uint8_t> vis(M, 1);
  for (int t = 0; t < 30; ++t) {
    for (int i = 0; i < M; ++i)
      for (int k = 0; k < 3; ++k)
        p[3 * i + k] = full.template_H(k, i) + 0.01f * std::sin(0.1f * float(t) + float(i + k));
    vis[4] = t % 10 < 5 ? 0 : 1;  // a marker hidden half of the time: predicted
    const double time = t / 60.0;
    const TrackerFrame& fa = a.update(time, p.data(), vis.data(), M);
    const TrackerFrame& fm = m.update(time, p.data(), vis.data(), M);
    ASSERT_EQ(fm.status, TrackStatus::kTracked);
    EXPECT_EQ(fa.status, fm.status);
    EXPECT_TRUE(fm.angles.empty());
    EXPECT_TRUE(fm.R_PB.empty());
    EXPECT_EQ(fm.predicted, fa.predicted);
    for (int i = 0; i < 3 * M; ++i) EXPECT_EQ(fm.p_W[i], fa.p_W[i]) << "frame " << t;
    EXPECT_TRUE(fm.X_WH.isApprox(fa.X_WH));
  }
}

}  // namespace
}  // namespace fingertrack::runtime
