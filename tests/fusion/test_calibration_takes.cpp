// One calibration over several takes of a subject (dataset build's per-subject calibration).
#include <gtest/gtest.h>

#include "fingertrack/fusion/calibration.h"
#include "sim_util.h"

namespace fingertrack::fusion {
namespace {

TEST(CalibrationTakes, OneResultSharedByTheTakesWithTheirOwnFrames) {
  const hand::HandModel model = testing_util::pavllo_model();
  // Two takes of S1 (its hand: length 0.90, width 0.92, ...), the second without the glove
  // pose at its start mattering: both join one solve.
  sim::SimulatedSession a = testing_util::simulate(20.0, "S1", 41);
  sim::SimulatedSession b = testing_util::simulate(20.0, "S1", 42);
  const FusionInput ia = make_fusion_input(a.session, model, "a");
  const FusionInput ib = make_fusion_input(b.session, model, "b");
  FusionOptions o;
  o.calibration.num_frames = 60;
  const std::vector<CalibrationResult> r = calibrate_takes({&ia, &ib}, model, o);
  ASSERT_EQ(r.size(), 2u);
  ASSERT_TRUE(r[0].ran) << r[0].message;
  EXPECT_EQ(r[0].group_scales, r[1].group_scales);
  EXPECT_EQ(r[0].palm_length_scale, r[1].palm_length_scale);
  EXPECT_NEAR(r[0].palm_length_scale, a.shape.length_scale, 0.03);
  // Chosen frames come from both takes, each in its own frame numbers.
  EXPECT_FALSE(r[0].frames.empty());
  EXPECT_FALSE(r[1].frames.empty());
  for (const CalibrationFrame& f : r[0].frames) EXPECT_LT(f.frame, ia.num_frames);
  for (const CalibrationFrame& f : r[1].frames) {
    EXPECT_GE(f.frame, 0);
    EXPECT_LT(f.frame, ib.num_frames);
  }
  EXPECT_NE(r[0].message.find("pooled over 2 takes"), std::string::npos) << r[0].message;
  // One take is calibrate() itself.
  const std::vector<CalibrationResult> one = calibrate_takes({&ia}, model, o);
  EXPECT_EQ(one[0].group_scales, calibrate(ia, model, o).group_scales);
}

}  // namespace
}  // namespace fingertrack::fusion
