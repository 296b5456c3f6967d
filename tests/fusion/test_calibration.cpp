#include "fingertrack/fusion/calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "sim_util.h"

namespace fingertrack::fusion {
namespace {

double rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / double(v.size()));
}

TEST(Calibration, RecoversBoneScalesAndMountingRotations) {
  const HandModel model = testing_util::pavllo_model();
  // S1: a small hand (length 0.90, width 0.92, thumb 1.03, pinky 0.97).
  sim::SimulatedSession ss = testing_util::simulate(60.0, "S1", 31);
  const FusionInput in = make_fusion_input(ss.session, model, "sim");
  FusionOptions o;
  const CalibrationResult c = calibrate(in, model, o);
  ASSERT_TRUE(c.ran) << c.message;
  EXPECT_NEAR(c.palm_length_scale, ss.shape.length_scale, 0.02);
  EXPECT_NEAR(c.palm_width_scale, ss.shape.width_scale, 0.03);
  for (int g = 0; g < c.layout.num_groups(); ++g) {
    const std::string& f = c.layout.group_names[size_t(g)];
    const auto it = ss.shape.finger_scale.find(f);
    const double truth = ss.shape.length_scale * (it == ss.shape.finger_scale.end() ? 1.0 : it->second);
    EXPECT_NEAR(c.group_scales[size_t(g)], truth, 0.03) << f;
  }
  std::vector<double> before, after;
  for (int s = 0; s < model.num_sensors(); ++s) {
    const Eigen::Quaterniond truth = ss.mount_error[size_t(s)];
    const Eigen::Quaterniond est(exp_so3(c.mount_rotvec[size_t(s)]));
    before.push_back(rotation_angle_between(truth, Eigen::Quaterniond::Identity()) * kDegPerRad);
    after.push_back(rotation_angle_between(truth, est) * kDegPerRad);
  }
  std::printf("mounting error RMS: %.2f deg before, %.2f deg after calibration\n", rms(before), rms(after));
  // About the DIP axis a distal sensor's mounting and its tip marker's offset are one
  // unknown (the priors split it), so the recovery is partial there. (Measured: 6.43 deg
  // before, 2.21 after; an angle prior in this problem once made it 11.4.)
  EXPECT_LT(rms(after), 0.45 * rms(before));
  std::vector<double> sorted = after;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_LT(sorted[sorted.size() / 2], 2.0);
  EXPECT_LT(c.marker_rms_m, 0.0015);
  EXPECT_LT(c.marker_rms_m, 0.5 * c.initial_marker_rms_m);
  EXPECT_EQ(c.frames.size(), size_t(o.calibration.num_frames));
}

TEST(Calibration, MarkersOnlySessionCalibratesLengths) {
  const HandModel model = testing_util::pavllo_model();
  sim::SimulatedSession ss = testing_util::simulate(40.0, "S2", 32);
  Session s = ss.session;
  s.sensor_names.clear();
  s.imu_q_WS.clear();
  const FusionInput in = make_fusion_input(s, model, "sim");
  const CalibrationResult c = calibrate(in, model, FusionOptions{});
  ASSERT_TRUE(c.ran) << c.message;
  // Nine markers do not pin 26 angles per frame: without the glove the lengths trade
  // against the poses, so only the fit is checked, plus a loose bound on the palm.
  EXPECT_NEAR(c.palm_length_scale, ss.shape.length_scale, 0.08);  // measured 1.152 vs 1.10
  EXPECT_LT(c.marker_rms_m, 0.5 * c.initial_marker_rms_m);
  for (const Eigen::Vector3d& m : c.mount_rotvec) EXPECT_EQ(m.norm(), 0.0);
}

TEST(Calibration, DisabledOrImpossibleKeepsTheModel) {
  const HandModel model = testing_util::pavllo_model();
  sim::SimulatedSession ss = testing_util::simulate(3.0, "S2", 33);
  FusionInput in = make_fusion_input(ss.session, model, "sim");
  FusionOptions o;
  o.calibration.enabled = false;
  CalibrationResult c = calibrate(in, model, o);
  EXPECT_FALSE(c.ran);
  EXPECT_NE(c.message.find("disabled"), std::string::npos);
  for (int64_t t = 0; t < in.num_frames; ++t) in.visible[size_t(t * in.num_markers)] = 0;  // alignment marker gone
  c = calibrate(in, model, FusionOptions{});
  EXPECT_FALSE(c.ran);
  EXPECT_NE(c.message.find("skipped"), std::string::npos) << c.message;
  EXPECT_EQ(c.geometry.offset_P[3], HandGeometry::from_model(model).offset_P[3]);
}

}  // namespace
}  // namespace fingertrack::fusion
