// Session consistency rules and Session::resize.
#include <gmock/gmock.h>

#include <cmath>
#include <functional>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/io/session.h"
#include "session_fixture.h"

namespace fingertrack::io {
namespace {

using ::testing::HasSubstr;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Applies `damage` to a good fixture and expects validate_session to name `parts`.
void expect_invalid(const std::function<void(Session&)>& damage, const std::vector<std::string>& parts) {
  testing::FixtureOptions o;
  o.frames = 200;
  Session s = testing::make_fixture_session(o);
  ASSERT_NO_THROW(validate_session(s, "mem.h5"));
  damage(s);
  try {
    validate_session(s, "mem.h5");
    ADD_FAILURE() << "accepted; expected an error with " << parts.front();
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.where(), "mem.h5");
    for (const auto& p : parts) EXPECT_THAT(e.what(), HasSubstr(p));
  }
}

TEST(ValidateSession, FixtureIsValid) {
  EXPECT_NO_THROW(validate_session(testing::make_fixture_session(), "x"));
}

TEST(ValidateSession, Attributes) {
  expect_invalid([](Session& s) { s.format_version = 3; }, {"format_version is 3", "versions 1 to 2"});
  expect_invalid([](Session& s) { s.format_version = 0; }, {"format_version is 0"});
  expect_invalid([](Session& s) { s.subject.clear(); }, {"subject is empty"});
  expect_invalid([](Session& s) { s.session.clear(); }, {"session is empty"});
  expect_invalid([](Session& s) { s.hand = "Left"; }, {"hand is 'Left'"});
  expect_invalid([](Session& s) { s.fps = 0; }, {"fps is 0"});
  expect_invalid([](Session& s) { s.fps = std::nan(""); }, {"fps is nan"});
  expect_invalid([](Session& s) { s.fps = 1e300; }, {"fps is 1e+300", "(0, 10000]"});
  expect_invalid([](Session& s) { s.calibration_pose_begin_s = 1.0; }, {"calibration_pose_begin_s", "1 / nan"});
  expect_invalid([](Session& s) { s.calibration_pose_begin_s = 2.0; s.calibration_pose_end_s = 1.0; },
                 {"calibration_pose", "begin < end"});
}

TEST(ValidateSession, Names) {
  expect_invalid([](Session& s) { s.marker_names[1] = s.marker_names[0]; },
                 {"marker_names", "'LEHAR' appears more than once"});
  expect_invalid([](Session& s) { s.joint_names[2] = ""; }, {"joint_names", "name 2 is empty"});
  expect_invalid([](Session& s) { s.sensor_names.push_back("extra"); }, {"/imu/q_WS", "T x S x 4"});
  expect_invalid([](Session& s) { s.marker_names.pop_back(); }, {"/markers/p_W", "T x M x 3"});
}

TEST(ValidateSession, Sizes) {
  expect_invalid([](Session& s) { s.time.pop_back(); }, {"/time", "199 values"});
  expect_invalid([](Session& s) { s.markers_visible.pop_back(); }, {"/markers/visible"});
  expect_invalid([](Session& s) { s.truth_X_WH.clear(); }, {"/truth/X_WH", "0 values"});
  expect_invalid([](Session& s) { s.fused_residual.clear(); }, {"/fused/residual"});
  expect_invalid([](Session& s) { s.pred_filled.resize(5); }, {"/pred/filled", "T x M"});
  expect_invalid([](Session& s) { s.num_frames = 201; }, {"/time", "expected T = 201"});
}

TEST(ValidateSession, TimeIsFiniteAndNonDecreasing) {
  expect_invalid([](Session& s) { s.time[7] = s.time[6] - 1e-6; }, {"/time: frame 7", "must not decrease"});
  expect_invalid([](Session& s) { s.time[3] = std::nan(""); }, {"/time: frame 3 is not finite"});
  Session s = testing::make_fixture_session();
  s.time[9] = s.time[8];  // equal stamps are allowed
  EXPECT_NO_THROW(validate_session(s, "x"));
}

TEST(ValidateSession, VisibilityMaskAndNaNMirrorEachOther) {
  // Marker 0 is hidden in frame 0, marker 1 visible (see fixture_hidden).
  expect_invalid([](Session& s) { s.markers_visible[0] = 1; },
                 {"frame 0 marker LEHAR is visible but its position is not finite"});
  expect_invalid([](Session& s) { s.markers_p_W[3 + 2] = kNaN; },
                 {"frame 0 marker LMIF is visible but its position is not finite"});
  expect_invalid([](Session& s) {
                   s.pred_filled.clear();  // no prediction group: no filled positions allowed
                   s.pred_angles.clear();
                   s.pred_X_WH.clear();
                   s.markers_p_W[1] = 0.0f;
                 },
                 {"frame 0 marker LEHAR is not visible but its position is not NaN"});
  expect_invalid([](Session& s) { s.markers_visible[4] = 3; }, {"/markers/visible: frame 1 column 1 holds 3"});
}

TEST(ValidateSession, PredictionSessionsMayHoldFilledHiddenMarkers) {
  // track --h5 keeps the input visibility and stores the runtime's filled position for a
  // hidden marker, flagged in /pred/filled; without that flag the position must be NaN.
  testing::FixtureOptions o;
  o.frames = 200;
  Session s = testing::make_fixture_session(o);
  ASSERT_EQ(s.markers_visible[0], 0);
  s.markers_p_W[0] = s.markers_p_W[1] = s.markers_p_W[2] = 0.1f;
  s.pred_filled[0] = 1;
  EXPECT_NO_THROW(validate_session(s, "mem.h5"));
  s.markers_p_W[1] = kNaN;  // half filled
  EXPECT_THROW(validate_session(s, "mem.h5"), core::InputError);
  s.markers_p_W[1] = 0.1f;
  s.pred_filled[0] = 0;
  EXPECT_THROW(validate_session(s, "mem.h5"), core::InputError);
}

TEST(ValidateSession, Quaternions) {
  expect_invalid([](Session& s) { s.imu_q_WS[(2 * 2 + 0) * 4] = 2.0f; }, {"/imu/q_WS: frame 2 sensor LeftHand (w"});
  expect_invalid([](Session& s) { s.imu_q_WS[1] = kNaN; }, {"/imu/q_WS: frame 0"});
  expect_invalid([](Session& s) { s.truth_X_WH[7 + 3] = 0.5f; }, {"/truth/X_WH: frame 1 quaternion"});
  expect_invalid([](Session& s) { s.truth_X_WH[0] = kNaN; }, {"/truth/X_WH: frame 0 position"});
  Session s = testing::make_fixture_session();
  s.imu_q_WS[0] *= 1.0005f;  // within the 1e-3 norm tolerance
  EXPECT_NO_THROW(validate_session(s, "x"));
}

TEST(ValidateSession, FusedAndPredAllowNaNWhereUnusable) {
  // Frames 100..109 of the fixture are invalid and hold NaN: accepted (FixtureIsValid).
  expect_invalid([](Session& s) { s.fused_valid[100] = 1; }, {"/fused/angles: frame 100 angle index1.x"});
  expect_invalid([](Session& s) { s.fused_angles[4 * 20 + 3] = kNaN; }, {"/fused/angles: frame 20 angle index2.y"});
  expect_invalid([](Session& s) { s.fused_residual[2 * 30 + 1] = -1.0f; }, {"/fused/residual: frame 30 column 1"});
  expect_invalid([](Session& s) { s.fused_valid[3] = 2; }, {"/fused/valid: frame 3 holds 2"});
  expect_invalid([](Session& s) { s.truth_angles[9] = kNaN; }, {"/truth/angles: frame 2 angle index1.y"});
  expect_invalid([](Session& s) { s.pred_filled[2] = 7; }, {"/pred/filled"});
  Session s = testing::make_fixture_session();
  s.fused_X_WH[105 * 7 + 3] = kNaN;
  s.pred_X_WH[9] = kNaN;
  EXPECT_NO_THROW(validate_session(s, "x"));
}

TEST(ValidateSession, GroupNeedsJoints) {
  expect_invalid(
      [](Session& s) {
        s.joint_names.clear();
        s.truth_angles.clear();
        s.fused_angles.clear();
        s.pred_angles.clear();
      },
      {"group /truth is present but attribute joint_names is empty"});
  // /pred does not: a marker-only model fills markers and predicts no angles.
  testing::FixtureOptions o;
  o.truth = o.fused = false;
  o.frames = 200;
  Session s = testing::make_fixture_session(o);
  s.joint_names.clear();
  s.pred_angles.clear();
  EXPECT_NO_THROW(validate_session(s, "x"));
  s.pred_angles.assign(3, 0.0f);  // angles without joint names
  EXPECT_THROW(validate_session(s, "x"), core::InputError);
}

TEST(SessionResize, AllocatesAValidEmptyRecording) {
  Session s;
  s.subject = "S";
  s.session = "S_1";
  s.fps = 50.0;
  s.marker_names = {"a", "b"};
  s.sensor_names = {"g"};
  s.joint_names = {"j.x"};
  s.truth_angles = {1.0f};  // stale optional data is cleared
  s.resize(4);
  EXPECT_EQ(s.num_frames, 4);
  ASSERT_EQ(s.time.size(), 4u);
  EXPECT_DOUBLE_EQ(s.time[3], 3.0 / 50.0);
  ASSERT_EQ(s.markers_p_W.size(), 24u);
  for (float v : s.markers_p_W) EXPECT_TRUE(std::isnan(v));
  EXPECT_EQ(s.markers_visible, std::vector<uint8_t>(8, 0));
  EXPECT_EQ(s.imu_q_WS, (std::vector<float>{1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0}));
  EXPECT_FALSE(s.has_truth());
  EXPECT_NO_THROW(validate_session(s, "x"));
  s.resize(0);
  EXPECT_TRUE(s.time.empty() && s.markers_p_W.empty());
  EXPECT_NO_THROW(validate_session(s, "x"));
}

}  // namespace
}  // namespace fingertrack::io
