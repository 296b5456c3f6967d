#include "fingertrack/fusion/tracker.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/core/units.h"
#include "sim_util.h"
#include "synth_util.h"

namespace fingertrack::fusion {
namespace {

TrackState start_state(const hand::HandModel& model, const testing_util::Synthetic& s) {
  TrackState st;
  st.X_WH = s.X_WH[0];
  st.angles.assign(s.truth.begin(), s.truth.begin() + model.num_dofs());
  st.headings.assign(size_t(model.num_sensors()), 0.0);
  return st;
}

double max_angle_error(const std::vector<double>& a, const float* truth) {
  double m = 0;
  for (size_t k = 0; k < a.size(); ++k) m = std::max(m, std::abs(a[k] - double(truth[k])));
  return m;
}

TEST(FrameSolver, FollowsExactDataClosely) {
  const hand::HandModel model = testing_util::pavllo_model();
  const HandGeometry g = HandGeometry::from_model(model);
  const testing_util::Synthetic s = testing_util::make_synthetic(model, g, 240, 60.0);
  FrameSolver tracker(model, g, FusionOptions{}, true, 60.0);
  TrackState st = start_state(model, s);
  for (double& a : st.angles) a += 0.05;  // start off the truth
  tracker.reset(st);
  const int J = model.num_dofs();
  double worst = 0;
  for (int64_t t = 0; t < s.input.num_frames; ++t) {
    const FrameReport r = tracker.solve(s.input.markers(t), s.input.visibility(t), s.input.glove(t));
    EXPECT_TRUE(r.usable);
    EXPECT_EQ(r.visible, model.num_markers());
    if (t < 5) continue;
    EXPECT_LT(r.marker_rms_m, 2e-4) << "frame " << t;
    EXPECT_LT(r.glove_rms_rad, 0.01) << "frame " << t;
    worst = std::max(worst, max_angle_error(tracker.state().angles, &s.truth[size_t(t * J)]));
  }
  EXPECT_LT(worst * core::kDegPerRad, 1.0);
}

TEST(FrameSolver, EstimatesAGloveHeadingBias) {
  const hand::HandModel model = testing_util::pavllo_model();
  const HandGeometry g = HandGeometry::from_model(model);
  const testing_util::Synthetic s = testing_util::make_synthetic(model, g, 120, 60.0, 0.2);
  FrameSolver tracker(model, g, FusionOptions{}, true, 60.0);
  tracker.reset(start_state(model, s));  // headings start at 0, the truth is ~0.2 rad
  for (int64_t t = 0; t < s.input.num_frames; ++t)
    tracker.solve(s.input.markers(t), s.input.visibility(t), s.input.glove(t));
  const TrackState st = tracker.state();
  for (int k = 0; k < model.num_sensors(); ++k)
    EXPECT_NEAR(st.shared_heading + st.headings[size_t(k)], 0.2 * (1.0 + 0.1 * k), 0.01) << "sensor " << k;
  EXPECT_LT(max_angle_error(st.angles, &s.truth[size_t((s.input.num_frames - 1) * model.num_dofs())]), 0.02);
}

TEST(FrameSolver, RobustLossKeepsAMislabelledMarkerFromDraggingThePose) {
  const hand::HandModel model = testing_util::pavllo_model();
  const HandGeometry g = HandGeometry::from_model(model);
  testing_util::Synthetic s = testing_util::make_synthetic(model, g, 60, 60.0);
  const int64_t bad = 40;
  s.input.p_W[size_t((bad * model.num_markers() + 5) * 3)] += 0.05;  // 5 cm off
  FrameSolver tracker(model, g, FusionOptions{}, true, 60.0);
  tracker.reset(start_state(model, s));
  FrameReport r;
  for (int64_t t = 0; t <= bad; ++t) r = tracker.solve(s.input.markers(t), s.input.visibility(t), s.input.glove(t));
  EXPECT_GT(r.marker_rms_m, 0.01);  // the outlier stays an outlier
  EXPECT_LT(max_angle_error(tracker.state().angles, &s.truth[size_t(bad * model.num_dofs())]) * core::kDegPerRad, 3.0);
}

TEST(FrameSolver, MarkersOnlyIkFitsTheMarkers) {
  const hand::HandModel model = testing_util::pavllo_model();
  const HandGeometry g = HandGeometry::from_model(model);
  const testing_util::Synthetic s = testing_util::make_synthetic(model, g, 120, 60.0);
  FrameSolver tracker(model, g, FusionOptions{}, false, 60.0);
  tracker.reset(start_state(model, s));
  for (int64_t t = 0; t < s.input.num_frames; ++t) {
    const FrameReport r = tracker.solve(s.input.markers(t), s.input.visibility(t), nullptr);
    EXPECT_EQ(r.glove_rms_rad, 0.0);
    if (t > 5) {
      EXPECT_LT(r.marker_rms_m, 1e-3) << "frame " << t;
    }
  }
}

}  // namespace
}  // namespace fingertrack::fusion
