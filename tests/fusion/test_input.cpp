#include "fingertrack/fusion/input.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/core/error.h"
#include "sim_util.h"
#include "test_support.h"

namespace fingertrack::fusion {
namespace {

io::Session small_session(const hand::HandModel& model, int frames) {
  io::Session s;
  s.subject = "S1";
  s.session = "S1_01";
  s.fps = 60;
  s.marker_names = model.marker_names();
  s.sensor_names = model.sensor_names();
  s.joint_names = model.joint_names();
  s.resize(frames);
  for (int t = 0; t < frames; ++t)
    for (int m = 0; m < s.num_markers(); ++m) {
      s.markers_visible[size_t(t * s.num_markers() + m)] = 1;
      for (int c = 0; c < 3; ++c) s.markers_p_W[size_t((t * s.num_markers() + m) * 3 + c)] = 0.01f * float(m + c);
    }
  return s;
}

std::string error_of(const io::Session& s, const hand::HandModel& model) {
  return fingertrack::testing::error_of([&] { make_fusion_input(s, model, "S1_01.h5"); });
}

TEST(FusionInput, ReordersNamesOntoTheModel) {
  const hand::HandModel model = testing_util::pavllo_model();
  io::Session s = small_session(model, 3);
  std::reverse(s.marker_names.begin(), s.marker_names.end());
  const FusionInput in = make_fusion_input(s, model, "x");
  EXPECT_EQ(in.num_markers, model.num_markers());
  EXPECT_EQ(in.num_sensors, model.num_sensors());
  // Model marker 0 is the session's last one.
  const int M = model.num_markers();
  EXPECT_NEAR(in.markers(1)[0], 0.01 * (M - 1), 1e-6);
}

TEST(FusionInput, MissingMarkerIsNamed) {
  const hand::HandModel model = testing_util::pavllo_model();
  io::Session s = small_session(model, 3);
  s.marker_names[4] = "SOMETHING_ELSE";
  const std::string msg = error_of(s, model);
  EXPECT_NE(msg.find(model.marker_names()[4]), std::string::npos) << msg;
  EXPECT_NE(msg.find("S1_01.h5"), std::string::npos) << msg;
}

TEST(FusionInput, MissingSensorIsNamedButNoSensorsMeansMarkersOnly) {
  const hand::HandModel model = testing_util::pavllo_model();
  io::Session s = small_session(model, 3);
  s.sensor_names[2] = "Other";
  const std::string msg = error_of(s, model);
  EXPECT_NE(msg.find(model.sensor_names()[2]), std::string::npos) << msg;
  io::Session m = small_session(model, 3);
  m.sensor_names.clear();
  m.resize(3);
  for (size_t i = 0; i < m.markers_visible.size(); ++i) m.markers_visible[i] = 1;
  for (size_t i = 0; i < m.markers_p_W.size(); ++i) m.markers_p_W[i] = 0.1f;
  const FusionInput in = make_fusion_input(m, model, "x");
  EXPECT_FALSE(in.has_glove());
}

TEST(FusionInput, NonFiniteValuesAreRejectedWithTheFrame) {
  const hand::HandModel model = testing_util::pavllo_model();
  io::Session s = small_session(model, 3);
  s.markers_p_W[size_t((2 * s.num_markers() + 1) * 3)] = INFINITY;
  std::string msg = error_of(s, model);
  EXPECT_NE(msg.find("frame 2"), std::string::npos) << msg;
  io::Session q = small_session(model, 3);
  q.imu_q_WS[4 * 5] = NAN;
  msg = error_of(q, model);
  EXPECT_NE(msg.find("frame 0"), std::string::npos) << msg;
  EXPECT_NE(msg.find(model.sensor_names()[5]), std::string::npos) << msg;
}

TEST(FusionInput, CalibrationPoseBecomesAFrameRangeAndMustCoverFrames) {
  const hand::HandModel model = testing_util::pavllo_model();
  io::Session s = small_session(model, 120);  // 0 .. 1.983 s at 60 Hz
  EXPECT_FALSE(make_fusion_input(s, model, "x").has_pose());
  s.calibration_pose_begin_s = 0.5;
  s.calibration_pose_end_s = 1.0;
  const FusionInput in = make_fusion_input(s, model, "x");
  EXPECT_EQ(in.pose_begin, 30);
  EXPECT_EQ(in.pose_end, 60);
  s.calibration_pose_begin_s = 5.0;
  s.calibration_pose_end_s = 6.0;
  EXPECT_NE(error_of(s, model).find("calibration pose (5 to 6 s) covers no frame"), std::string::npos)
      << error_of(s, model);
  EXPECT_FALSE(make_fusion_input(s, model, "x", /*with_pose=*/false).has_pose());  // ignored
}

}  // namespace
}  // namespace fingertrack::fusion
