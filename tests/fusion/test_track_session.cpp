#include <gtest/gtest.h>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"
#include "fingertrack/fusion/fuse.h"
#include "fingertrack/fusion/tracker.h"
#include "sim_util.h"
#include "synth_util.h"

namespace fingertrack::fusion {
namespace {

TEST(TrackSession, StartsWhereTheAlignmentMarkersAreAndRunsBackToFrameZero) {
  const hand::HandModel model = testing_util::pavllo_model();
  CalibrationResult cal;
  cal.geometry = HandGeometry::from_model(model);
  testing_util::Synthetic s = testing_util::make_synthetic(model, cal.geometry, 180, 60.0);
  const int hidden = 30;
  for (int t = 0; t < hidden; ++t)
    for (int m : model.alignment_markers()) s.input.visible[size_t(t * model.num_markers() + m)] = 0;
  int64_t reported = 0;
  const TrackResult r = track_session(s.input, model, cal, FusionOptions{}, true, [&](int64_t n) { reported += n; });
  EXPECT_EQ(reported, 180);
  EXPECT_EQ(r.start_frame, hidden);
  EXPECT_EQ(r.reason_counts[size_t(InvalidReason::kAlignmentMissing)], hidden);
  EXPECT_EQ(r.valid_frames, 180 - hidden);
  for (int t = 0; t < hidden; ++t) EXPECT_EQ(r.reason[size_t(t)], uint8_t(InvalidReason::kAlignmentMissing));
  // The glove and the fingertip markers still carry the frames before the start.
  const AngleError early = angle_error(std::vector<float>(r.angles.begin(), r.angles.begin() + hidden * model.num_dofs()),
                                       std::vector<float>(s.truth.begin(), s.truth.begin() + hidden * model.num_dofs()),
                                       model.num_dofs(), nullptr);
  EXPECT_LT(early.rmse_deg, 2.0);
  const AngleError all = angle_error(r.angles, s.truth, model.num_dofs(), &r.valid);
  EXPECT_LT(all.rmse_deg, 0.5);
  EXPECT_GT(r.time_s, 0.0);
}

TEST(TrackSession, RefusesASessionWithoutAlignmentMarkers) {
  const hand::HandModel model = testing_util::pavllo_model();
  CalibrationResult cal;
  cal.geometry = HandGeometry::from_model(model);
  testing_util::Synthetic s = testing_util::make_synthetic(model, cal.geometry, 10, 60.0);
  for (int t = 0; t < 10; ++t) s.input.visible[size_t(t * model.num_markers() + model.alignment_markers()[1])] = 0;
  EXPECT_THROW(track_session(s.input, model, cal, FusionOptions{}, true), core::InputError);
}

TEST(TrackSession, ValidFrameRuleCountsVisibleMarkers) {
  const hand::HandModel model = testing_util::pavllo_model();
  CalibrationResult cal;
  cal.geometry = HandGeometry::from_model(model);
  testing_util::Synthetic s = testing_util::make_synthetic(model, cal.geometry, 60, 60.0);
  for (int t = 20; t < 30; ++t)
    for (int m = 3; m < 8; ++m) s.input.visible[size_t(t * model.num_markers() + m)] = 0;
  FusionOptions o;
  o.valid.min_visible_markers = 6;
  const TrackResult r = track_session(s.input, model, cal, o, true);
  EXPECT_EQ(r.reason_counts[size_t(InvalidReason::kFewMarkers)], 10);
  EXPECT_EQ(r.reason[25], uint8_t(InvalidReason::kFewMarkers));
}

}  // namespace
}  // namespace fingertrack::fusion
