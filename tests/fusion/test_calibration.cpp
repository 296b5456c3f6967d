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
  const hand::HandModel model = testing_util::pavllo_model();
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
    const Eigen::Quaterniond est(core::exp_so3(c.mount_rotvec[size_t(s)]));
    before.push_back(core::rotation_angle_between(truth, Eigen::Quaterniond::Identity()) * core::kDegPerRad);
    after.push_back(core::rotation_angle_between(truth, est) * core::kDegPerRad);
  }
  std::printf("mounting error RMS: %.2f deg before, %.2f deg after calibration\n", rms(before), rms(after));
  // About the DIP axis a distal sensor's mounting and its tip marker's offset are one
  // unknown: only the calibration pose at the start of the take splits it. (Measured: 6.43
  // deg before, 1.18 after; 2.21 without the pose; an angle prior over all frames once made it 11.4.)
  EXPECT_LT(rms(after), 0.45 * rms(before));
  std::vector<double> sorted = after;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_LT(sorted[sorted.size() / 2], 2.0);
  EXPECT_LT(c.marker_rms_m, 0.0015);
  EXPECT_LT(c.marker_rms_m, 0.5 * c.initial_marker_rms_m);
  EXPECT_GT(c.pose_frames_used, 0);  // the default scenario starts with the calibration pose
  EXPECT_LE(c.frames.size(), size_t(o.calibration.num_frames + c.pose_frames_used));  // union
  EXPECT_GE(c.frames.size(), size_t(o.calibration.num_frames));
}

TEST(Calibration, CalibrationPoseSplitsDistalMountingFromTipOffset) {
  const hand::HandModel model = testing_util::pavllo_model();
  sim::SimulatedSession ss = testing_util::simulate(60.0, "S4", 34);
  const FusionInput in = make_fusion_input(ss.session, model, "sim");
  ASSERT_TRUE(in.has_pose());
  // Distal sensors (last phalanx of each finger): where the tip offset is the same unknown.
  auto distal_error_deg = [&](const CalibrationResult& c) {
    std::vector<double> e;
    for (int s = 0; s < model.num_sensors(); ++s) {
      const std::string& n = model.sensors()[size_t(s)].name;
      if (n.back() != '3') continue;
      e.push_back(core::rotation_angle_between(ss.mount_error[size_t(s)],
                                         Eigen::Quaterniond(core::exp_so3(c.mount_rotvec[size_t(s)]))) *
                  core::kDegPerRad);
    }
    return rms(e);
  };
  FusionOptions o;
  const CalibrationResult with = calibrate(in, model, o);
  o.calibration.use_pose = false;
  const CalibrationResult without = calibrate(in, model, o);
  ASSERT_TRUE(with.ran && without.ran);
  EXPECT_EQ(without.pose_frames_used, 0);
  EXPECT_EQ(with.pose_frames_used, o.calibration.pose_frames);
  std::printf("distal mounting error RMS: %.2f deg with the calibration pose, %.2f without\n",
              distal_error_deg(with), distal_error_deg(without));
  EXPECT_LT(distal_error_deg(with), 0.75 * distal_error_deg(without));
}

TEST(Calibration, MarkersOnlySessionCalibratesTheHandsShape) {
  const hand::HandModel model = testing_util::pavllo_model();
  sim::SimulatedSession ss = testing_util::simulate(40.0, "S2", 32);
  io::Session s = ss.session;
  s.sensor_names.clear();
  s.imu_q_WS.clear();
  const FusionInput in = make_fusion_input(s, model, "sim");
  const CalibrationResult c = calibrate(in, model, FusionOptions{});
  ASSERT_TRUE(c.ran) << c.message;
  EXPECT_LT(c.marker_rms_m, 0.5 * c.initial_marker_rms_m);
  for (const Eigen::Vector3d& m : c.mount_rotvec) EXPECT_EQ(m.norm(), 0.0);
  // Nine markers do not pin 26 angles per frame: without the glove the palm length trades
  // against the finger lengths (measured 1.24 palm for a true 1.10 on this take). What the
  // markers do pin is where they sit on the flat hand: compare the rest-pose markers in H.
  const hand::HandModel truth_model = model.with_shape(ss.shape);
  HandGeometry truth = HandGeometry::from_model(truth_model);
  truth.p_BM = ss.marker_offsets_B;
  const std::vector<double> rest(size_t(model.num_dofs()), 0.0);
  Eigen::Matrix3Xd p_true, p_model, p_calib;
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  geometry_fk(truth_model, truth, I, rest.data(), nullptr, &p_true, nullptr);
  geometry_fk(model, HandGeometry::from_model(model), I, rest.data(), nullptr, &p_model, nullptr);
  geometry_fk(model, c.geometry, I, rest.data(), nullptr, &p_calib, nullptr);
  const auto rms_mm = [&](const Eigen::Matrix3Xd& p) {
    return std::sqrt((p - p_true).colwise().squaredNorm().mean()) * 1000.0;
  };
  std::printf("rest-pose markers vs truth: %.1f mm with the model geometry, %.1f mm calibrated\n",
              rms_mm(p_model), rms_mm(p_calib));
  EXPECT_LT(rms_mm(p_calib), 0.5 * rms_mm(p_model));
}

TEST(Calibration, MarkersInTheWrongUnitsPutAScaleOnItsBound) {
  const hand::HandModel model = testing_util::pavllo_model();
  sim::SimulatedSession ss = testing_util::simulate(20.0, "S2", 35);
  FusionInput in = make_fusion_input(ss.session, model, "sim");
  EXPECT_EQ(calibrate(in, model, FusionOptions{}).scale_on_bound, 0.0);
  for (double& v : in.p_W) v *= 0.1;  // metres read as decimetres: a hand 10x too small
  const CalibrationResult c = calibrate(in, model, FusionOptions{});
  ASSERT_TRUE(c.ran) << c.message;
  EXPECT_NEAR(c.scale_on_bound, kMinBoneScale, 0.002);
}

TEST(Calibration, DisabledOrImpossibleKeepsTheModel) {
  const hand::HandModel model = testing_util::pavllo_model();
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

namespace fingertrack::fusion {
namespace {

TEST(CalibrationMisfit, NamesTheScalesFarFromTheModel) {
  CalibrationResult c;
  c.layout.group_names = {"index", "ring"};
  c.group_scales = {1.05, 1.228};
  c.palm_length_scale = 1.287;
  c.palm_width_scale = 0.9;
  c.initial_marker_rms_m = 0.01356;
  c.marker_rms_m = 0.00059;
  EXPECT_EQ(calibration_misfit(c), "");  // not run: nothing to say
  c.ran = true;
  EXPECT_EQ(calibration_misfit(c), "palm length x1.29, ring x1.23 (13.6 mm marker RMS with the model, 0.6 mm calibrated)");
  c.palm_width_scale = 0.8;
  EXPECT_EQ(calibration_misfit(c).substr(0, 30), "palm length x1.29, width x0.80");
  EXPECT_EQ(calibration_misfit(c, 0.3), "");
  c.palm_length_scale = c.palm_width_scale = 1.0;
  c.group_scales = {0.9, 1.1};  // the simulator's subjects: within 15 %
  EXPECT_EQ(calibration_misfit(c), "");
  c.group_scales = {0.8, 1.1};
  EXPECT_EQ(calibration_misfit(c).substr(0, 11), "index x0.80");
}

}  // namespace
}  // namespace fingertrack::fusion
