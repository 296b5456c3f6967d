// MarkerRecording / GloveRecording helpers and their validation.
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/io/recording.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

MarkerRecording two_markers() {
  MarkerRecording r;
  r.names = {"a", "b"};
  r.rate_hz = 50;
  r.resize(3);
  r.set(0, 0, Eigen::Vector3f(1, 2, 3));
  return r;
}

std::string marker_error(const MarkerRecording& r) {
  return fingertrack::testing::error_of([&] { validate_marker_recording(r, "rec"); });
}

TEST(MarkerRecording, ResizeSetAndMissing) {
  MarkerRecording r = two_markers();
  EXPECT_EQ(r.num_frames(), 3);
  EXPECT_DOUBLE_EQ(r.time[2], 0.04);
  EXPECT_TRUE(r.is_visible(0, 0));
  EXPECT_FALSE(r.is_visible(0, 1));
  EXPECT_TRUE(std::isnan(r.position(1, 0).x()));
  EXPECT_EQ(r.position(0, 0), Eigen::Vector3f(1, 2, 3));
  r.set_missing(0, 0);
  EXPECT_FALSE(r.is_visible(0, 0));
  EXPECT_TRUE(std::isnan(r.position(0, 0).z()));
  EXPECT_EQ(r.marker_index("b"), 1);
  EXPECT_EQ(r.marker_index("c"), -1);
  EXPECT_NO_THROW(validate_marker_recording(r, "rec"));
}

TEST(MarkerRecording, ValidationNamesTheBrokenRule) {
  MarkerRecording r = two_markers();
  r.rate_hz = 0;
  EXPECT_NE(marker_error(r).find("rate_hz is 0"), std::string::npos);
  r = two_markers();
  r.names[1] = "a";
  EXPECT_NE(marker_error(r).find("'a' appears twice"), std::string::npos);
  r = two_markers();
  r.p.pop_back();
  EXPECT_NE(marker_error(r).find("p has 17 values"), std::string::npos);
  r = two_markers();
  r.p[0] = std::numeric_limits<float>::quiet_NaN();  // visible but NaN
  EXPECT_NE(marker_error(r).find("is visible but its position is not finite"), std::string::npos);
  r = two_markers();
  r.p[3] = 0.0f;  // invisible but a number: NaN alone must not be relied on, nor its absence
  EXPECT_NE(marker_error(r).find("is not visible but its position is not NaN"), std::string::npos);
  r = two_markers();
  r.time[2] = r.time[1];
  EXPECT_NE(marker_error(r).find("does not increase"), std::string::npos);
  r = two_markers();
  r.visible[1] = 2;
  EXPECT_NE(marker_error(r).find("expected 0 or 1"), std::string::npos);
}

TEST(GloveRecording, ResizeAndValidation) {
  GloveRecording g;
  g.frame_time_s = 0.01;
  GloveJoint a;
  a.name = "Hips";
  a.offset_P = {0, 1, 0};
  a.channels = {BvhChannel::kZrotation};
  GloveJoint b;
  b.name = "LeftHand";
  b.parent = 0;
  b.channels = {BvhChannel::kXrotation, BvhChannel::kYposition};
  g.joints = {a, b};
  g.resize(4);
  EXPECT_NO_THROW(validate_glove_recording(g, "g"));
  EXPECT_EQ(g.translation(3, 0), Eigen::Vector3d(0, 1, 0));
  EXPECT_DOUBLE_EQ(g.rotation(2, 1).w(), 1.0);
  EXPECT_DOUBLE_EQ(g.time[3], 0.03);
  EXPECT_EQ(g.joint_index("LeftHand"), 1);
  EXPECT_TRUE(g.joints[1].has_position_channels());
  EXPECT_EQ(g.joints[1].num_rotation_channels(), 1);
  EXPECT_STREQ(to_string(BvhChannel::kYposition), "Yposition");

  GloveRecording bad = g;
  bad.joints[1].parent = 1;
  EXPECT_THROW(validate_glove_recording(bad, "g"), core::InputError);
  bad = g;
  bad.q_PJ[0] = 2.0;
  EXPECT_THROW(validate_glove_recording(bad, "g"), core::InputError);
  bad = g;
  bad.joints[0].channels.push_back(BvhChannel::kZrotation);
  EXPECT_THROW(validate_glove_recording(bad, "g"), core::InputError);
  bad = g;
  bad.frame_time_s = 0;
  EXPECT_THROW(validate_glove_recording(bad, "g"), core::InputError);
}

}  // namespace
}  // namespace fingertrack::io
