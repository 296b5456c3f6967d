// view/scene.h: what a page shows, computed from sessions.
#include "fingertrack/view/scene.h"

#include <gmock/gmock.h>

#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "view_fixture.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using testing::demo_prediction;
using testing::demo_session;
using testing::reference_hand;
using view::ViewClip;

const float* joint(const ViewClip& c, const std::string& source, int64_t k, const std::string& bone) {
  const int s = c.source_index(source), b = c.bone_index(bone);
  EXPECT_GE(s, 0) << source;
  EXPECT_GE(b, 0) << bone;
  return &c.sources[size_t(s)].joints_p_W[(size_t(k) * c.num_bones() + size_t(b)) * 3];
}

const view::ErrorSeries* series(const ViewClip& c, const std::string& name) {
  for (const auto& e : c.series)
    if (e.name == name) return &e;
  ADD_FAILURE() << "no series " << name;
  return nullptr;
}

std::string all_notes(const ViewClip& c) {
  std::string s;
  for (const auto& n : c.notes) s += n + "\n";
  return s;
}

TEST(ViewScene, SkeletonsAreTheHandModelsKinematics) {
  const io::Session s = demo_session();
  const ViewClip c = view::clip_from_session(s, nullptr, "demo");
  ASSERT_EQ(c.num_frames(), s.num_frames);
  EXPECT_EQ(c.stride, 1);
  ASSERT_EQ(c.sources.size(), 3u);
  EXPECT_EQ(c.sources[0].name, "truth");
  EXPECT_EQ(c.sources[1].name, "fused");
  EXPECT_EQ(c.sources[2].name, "glove-only");
  const hand::HandModel& hand = reference_hand();
  ASSERT_EQ(c.num_bones(), hand.num_bones());
  hand::HandData d = hand.make_data();
  std::vector<double> q(size_t(hand.num_dofs()));
  for (int64_t t : {0, 37, 199}) {
    for (int k = 0; k < hand.num_dofs(); ++k) q[size_t(k)] = s.truth_angles[size_t(t) * s.num_joints() + k];
    hand.forward_kinematics(core::pose_from_array7(&s.truth_X_WH[size_t(t) * 7]), q.data(), &d);
    for (int b = 0; b < hand.num_bones(); ++b)
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(joint(c, "truth", t, hand.bones()[size_t(b)].name)[k], d.X_WB[size_t(b)].translation()[k], 1e-6);
    // The glove was simulated through the model's own mountings: its skeleton is the truth's
    // for every bone whose angles a sensor measures.
    for (const char* b : {"index_tip", "middle_tip", "thumb_tip"})
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(joint(c, "glove-only", t, b)[k], joint(c, "truth", t, b)[k], 1e-4) << b;
  }
  // Fusion frames that are not valid have no skeleton and no wrist pose.
  EXPECT_TRUE(std::isnan(joint(c, "fused", 11, "index_tip")[0]));
  EXPECT_TRUE(std::isnan(c.sources[1].X_WH[11 * 7]));
  EXPECT_FALSE(std::isnan(joint(c, "fused", 13, "index_tip")[0]));
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(c.sources[0].X_WH[37 * 7 + k], s.truth_X_WH[37 * 7 + k], 1e-6);
}

TEST(ViewScene, MarkerFlagsAndFilledMarkers) {
  const io::Session s = demo_session();
  const int lmif = int(std::find(s.marker_names.begin(), s.marker_names.end(), "LMIF") - s.marker_names.begin());
  const int linf = int(std::find(s.marker_names.begin(), s.marker_names.end(), "LINF") - s.marker_names.begin());
  const int M = s.num_markers();
  {
    const ViewClip c = view::clip_from_session(s, nullptr, "demo");
    EXPECT_TRUE(c.filled_p_W.empty());
    EXPECT_EQ(c.marker_flags[size_t(60) * M + lmif], 0);
    EXPECT_TRUE(std::isnan(c.p_W[(size_t(60) * M + lmif) * 3]));
    EXPECT_EQ(c.marker_flags[size_t(120) * M + linf], view::kSeen);
  }
  const io::Session p = demo_prediction(s);
  const ViewClip c = view::clip_from_session(s, &p, "demo");
  ASSERT_EQ(c.filled_p_W.size(), c.p_W.size());
  // Hidden from the tracker though recorded: the recording and the estimate 1 cm beside it.
  const size_t i = size_t(120) * M + linf;
  EXPECT_EQ(c.marker_flags[i], view::kHiddenTruth | view::kFilled);
  EXPECT_NEAR(c.filled_p_W[i * 3] - c.p_W[i * 3], testing::kFillOffset, 1e-6);
  // Not recorded: the estimate only.
  EXPECT_EQ(c.marker_flags[size_t(60) * M + lmif], view::kFilled);
  EXPECT_TRUE(std::isnan(c.p_W[(size_t(60) * M + lmif) * 3]));
  EXPECT_EQ(c.marker_flags[size_t(10) * M + linf], view::kSeen);
  const view::ErrorSeries* e = series(c, "filled markers vs recorded (RMS over hidden)");
  ASSERT_NE(e, nullptr);
  EXPECT_NEAR(e->values[120], testing::kFillOffset * core::kCmPerM, 1e-4);
  EXPECT_TRUE(std::isnan(e->values[60]));  // LMIF was not recorded: nothing to compare with

  // A track output alone: its filled markers are estimates, not recordings.
  const ViewClip only = view::clip_from_session(p, nullptr, "pred.h5");
  EXPECT_EQ(only.marker_flags[i], view::kFilled);
  EXPECT_TRUE(std::isnan(only.p_W[i * 3]));
  EXPECT_EQ(only.source_index("predicted"), 0);
}

TEST(ViewScene, ErrorSeriesAgainstTheTruth) {
  const io::Session s = demo_session();
  const io::Session p = demo_prediction(s);
  const ViewClip c = view::clip_from_session(s, &p, "demo");
  EXPECT_EQ(c.source_index("predicted"), 3);
  const view::ErrorSeries* pred = series(c, "predicted vs truth: joint angles (RMS)");
  const view::ErrorSeries* fused = series(c, "fused vs truth: joint angles (RMS)");
  ASSERT_TRUE(pred && fused);
  EXPECT_NEAR(pred->values[77], testing::kPredOffset * core::kDegPerRad, 1e-3);
  EXPECT_NEAR(fused->values[77], testing::kFusedOffset * core::kDegPerRad, 1e-3);
  EXPECT_TRUE(std::isnan(fused->values[11]));
  EXPECT_EQ(pred->unit, "deg");
  // The page opens on the prediction's joint error.
  EXPECT_EQ(c.series[size_t(c.default_series)].name, pred->name);
  const view::ErrorSeries* pos = series(c, "predicted vs truth: joint positions (mean)");
  ASSERT_NE(pos, nullptr);
  EXPECT_GT(pos->values[77], 0.1);
  EXPECT_LT(pos->values[77], 5.0);
  const view::ErrorSeries* residual = series(c, "fusion marker residual (RMS)");
  ASSERT_NE(residual, nullptr);
  EXPECT_NEAR(residual->values[77], 0.1, 1e-5);
}

TEST(ViewScene, DecimationKeepsEveryNthFrameAndTheLargestError) {
  const io::Session s = demo_session();
  io::Session p = demo_prediction(s);
  const int J = s.num_joints();
  p.pred_angles[size_t(121) * J + 4] += 1.0f;  // a spike on a frame decimation drops
  view::ClipOptions o;
  o.max_frames = 100;
  const ViewClip c = view::clip_from_session(s, &p, "demo", o);
  EXPECT_EQ(c.stride, 3);
  ASSERT_EQ(c.num_frames(), 80);
  EXPECT_DOUBLE_EQ(c.time[40], s.time[120]);
  EXPECT_NEAR(joint(c, "truth", 40, "index_tip")[0],
              view::clip_from_session(s, nullptr, "demo").sources[0].joints_p_W[(size_t(120) * c.num_bones() +
                                                                                  size_t(c.bone_index("index_tip"))) * 3],
              1e-7);
  const double d = testing::kPredOffset;
  const double spike = std::sqrt(((J - 1) * d * d + (d + 1.0) * (d + 1.0)) / J) * core::kDegPerRad;
  EXPECT_NEAR(series(c, "predicted vs truth: joint angles (RMS)")->values[40], spike, 1e-3);
  EXPECT_NEAR(series(c, "predicted vs truth: joint angles (RMS)")->values[39], d * core::kDegPerRad, 1e-3);
  EXPECT_THAT(all_notes(c), HasSubstr("1 frame in 3 of 240"));
}

TEST(ViewScene, TimeRange) {
  const io::Session s = demo_session();
  view::ClipOptions o;
  o.start_s = 1.0;
  o.end_s = 2.0;
  const ViewClip c = view::clip_from_session(s, nullptr, "demo", o);
  EXPECT_EQ(c.num_frames(), 60);
  EXPECT_NEAR(c.time.front(), 1.0, 1e-9);
  o.start_s = 100.0;
  o.end_s = 200.0;
  EXPECT_THAT(testing::error_of([&] { view::clip_from_session(s, nullptr, "demo", o); }), HasSubstr("no frame"));
  o.start_s = 2.0;
  o.end_s = 1.0;
  EXPECT_THAT(testing::error_of([&] { view::clip_from_session(s, nullptr, "demo", o); }), HasSubstr("start_s"));
}

TEST(ViewScene, WhatIsMissingIsSaid) {
  // Markers only: no skeleton source, a note; the clip still has its markers.
  const io::Session bare = demo_session(120, false, false, false);
  const ViewClip c = view::clip_from_session(bare, nullptr, "bare");
  EXPECT_TRUE(c.sources.empty());
  EXPECT_TRUE(c.series.empty());
  EXPECT_THAT(all_notes(c), HasSubstr("no angles in the file"));
  EXPECT_EQ(c.marker_flags[0], view::kSeen);

  // A marker-only model's output: the wrist frame, no skeleton.
  const io::Session s = demo_session(120);
  const io::Session p = demo_prediction(s, true);
  const ViewClip m = view::clip_from_session(s, &p, "demo");
  const int pi = m.source_index("predicted");
  ASSERT_GE(pi, 0);
  EXPECT_TRUE(m.sources[size_t(pi)].joints_p_W.empty());
  EXPECT_FALSE(std::isnan(m.sources[size_t(pi)].X_WH[7 * 5]));
  EXPECT_THAT(all_notes(m), HasSubstr("marker-only"));
  EXPECT_EQ(m.series[size_t(m.default_series)].source, "markers");

  // No hand model stored: wrist frames only.
  io::Session nomodel = s;
  nomodel.hand_model.clear();
  const ViewClip n = view::clip_from_session(nomodel, nullptr, "nomodel");
  EXPECT_TRUE(n.bone_names.empty());
  EXPECT_THAT(all_notes(n), HasSubstr("stores no hand model"));
  ASSERT_FALSE(n.sources.empty());
  EXPECT_TRUE(n.sources[0].joints_p_W.empty());
}

TEST(ViewScene, APredictionMustBeOfTheSameRecording) {
  const io::Session s = demo_session(120);
  io::Session p = demo_prediction(s);
  io::Session shorter = io::slice_session_time(p, 0.0, 1.0);
  EXPECT_THAT(testing::error_of([&] { view::clip_from_session(s, &shorter, "demo"); }),
              HasSubstr("not a track output of this recording"));
  for (auto& t : p.time) t += 0.5;
  EXPECT_THAT(testing::error_of([&] { view::clip_from_session(s, &p, "demo"); }), HasSubstr("differs from the session's"));
}

}  // namespace
}  // namespace fingertrack
