// Sessions as evaluation streams: complete frames, visibility, the joint truth source.
#include "fingertrack/eval/sequence.h"

#include <gtest/gtest.h>

#include "eval_test_data.h"
#include "fingertrack/core/error.h"

namespace fingertrack::eval {
namespace {

TEST(Sequence, CompleteFramesAndTruth) {
  io::Session s = testdata::make_session("S1_01", "S1", 10, 60.0,
                                     [](int64_t t, int m) { return t == 3 && m == 5; });
  const EvalSequence q = sequence_from_session(s, AngleSource::kAuto, "mem");
  EXPECT_EQ(q.num_frames, 10);
  EXPECT_EQ(q.num_complete(), 9);
  EXPECT_EQ(q.complete[3], 0);
  EXPECT_EQ(q.visible[3 * 9 + 5], 0);
  EXPECT_TRUE(std::isnan(q.frame_p_W(3)[15]));
  EXPECT_EQ(q.angle_source, "truth");
  EXPECT_EQ(q.num_joints(), 26);
  EXPECT_NEAR(q.angles[26 + 1], s.truth_angles[26 + 1], 1e-7);
  // Fingers from the hand model's bones.
  ASSERT_EQ(q.joint_fingers.size(), 26u);
  for (int j = 0; j < 26; ++j)
    EXPECT_EQ(q.joint_fingers[j], q.joint_names[j].substr(0, q.joint_fingers[j].size())) << j;
}

TEST(Sequence, FusedAnglesNeedValidFrames) {
  io::Session s = testdata::make_session("S1_01", "S1", 4);
  s.fused_angles = s.truth_angles;
  s.fused_X_WH = s.truth_X_WH;
  s.fused_valid = {1, 0, 1, 1};
  const EvalSequence q = sequence_from_session(s, AngleSource::kFused, "mem");
  EXPECT_EQ(q.angle_source, "fused");
  EXPECT_EQ(q.angles_valid, (std::vector<uint8_t>{1, 0, 1, 1}));
  s.fused_angles.clear();
  EXPECT_THROW(sequence_from_session(s, AngleSource::kFused, "mem"), core::InputError);
}

TEST(Sequence, VisibleNaNIsAnError) {
  io::Session s = testdata::make_session("S1_01", "S1", 4);
  s.markers_p_W[7] = std::nanf("");
  try {
    sequence_from_session(s, AngleSource::kAuto, "file.h5");
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("file.h5: frame 0 marker"), std::string::npos) << e.what();
  }
}

TEST(Sequence, AngleSourceNames) {
  EXPECT_EQ(parse_angle_source("truth", "x"), AngleSource::kTruth);
  EXPECT_THROW(parse_angle_source("guess", "x"), core::InputError);
}

}  // namespace
}  // namespace fingertrack::eval
