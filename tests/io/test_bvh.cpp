// BVH reader: Axis Neuron style skeletons, channel orders, units, and every error with
// its file:line.
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/bvh.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

// Perception Neuron naming; root with positions, a hand joint with Y X Z rotations, a
// finger joint with Z X Y, a joint with positions after rotations, and End Sites.
const char* kBvh =
    "HIERARCHY\n"                                                  // 1
    "ROOT Hips\n"                                                  // 2
    "{\n"                                                          // 3
    "\tOFFSET 0.000 100.000 0.000\n"                               // 4
    "\tCHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"  // 5
    "\tJOINT LeftHand\n"                                           // 6
    "\t{\n"                                                        // 7
    "\t\tOFFSET 10.0 0.0 -2.5\n"                                   // 8
    "\t\tCHANNELS 3 Yrotation Xrotation Zrotation\n"               // 9
    "\t\tJOINT LeftHandIndex1\n"                                   // 10
    "\t\t{\n"                                                      // 11
    "\t\t\tOFFSET 8.0 0.5 0.0\n"                                   // 12
    "\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"             // 13
    "\t\t\tEnd Site\n"                                             // 14
    "\t\t\t{\n"                                                    // 15
    "\t\t\t\tOFFSET 3.0 0.0 0.0\n"                                 // 16
    "\t\t\t}\n"                                                    // 17
    "\t\t}\n"                                                      // 18
    "\t\tJOINT LeftHandThumb1\n"                                   // 19
    "\t\t{\n"                                                      // 20
    "\t\t\tOFFSET 2.0 -1.0 3.0\n"                                  // 21
    "\t\t\tCHANNELS 6 Xrotation Yrotation Zrotation Xposition Yposition Zposition\n"  // 22
    "\t\t}\n"                                                      // 23
    "\t}\n"                                                        // 24
    "}\n"                                                          // 25
    "MOTION\n"                                                     // 26
    "Frames: 2\n"                                                  // 27
    "Frame Time: 0.016667\n"                                       // 28
    "1 2 3 0 0 0 0 0 0 0 0 0 0 0 0 2 -1 3\n"                       // 29
    "10 102 -5 30 -20 10 5 15 -25 40 -10 20 10 20 30 2.5 -1 3.5\n";  // 30

Eigen::Matrix3d rot(int axis, double deg) {
  return Eigen::AngleAxisd(deg * core::kRadPerDeg, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

std::string error_of(const std::string& text) {
  return fingertrack::testing::error_of([&] { bvh_from_string(text, "test.bvh"); });
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

TEST(BvhReader, ReadsHierarchyOffsetsAndEndSites) {
  const GloveRecording g = bvh_from_string(kBvh, "test.bvh");
  validate_glove_recording(g, "test");
  ASSERT_EQ(g.joint_names(), (std::vector<std::string>{"Hips", "LeftHand", "LeftHandIndex1", "LeftHandThumb1"}));
  EXPECT_EQ(g.joints[0].parent, -1);
  EXPECT_EQ(g.joints[1].parent, 0);
  EXPECT_EQ(g.joints[2].parent, 1);
  EXPECT_EQ(g.joints[3].parent, 1);
  EXPECT_TRUE(g.joints[1].offset_P.isApprox(Eigen::Vector3d(0.10, 0.0, -0.025)));  // cm -> m
  ASSERT_EQ(g.joints[2].end_sites_P.size(), 1u);
  EXPECT_TRUE(g.joints[2].end_sites_P[0].isApprox(Eigen::Vector3d(0.03, 0, 0)));
  EXPECT_EQ(g.joints[0].channels.size(), 6u);
  EXPECT_TRUE(g.joints[3].has_position_channels());
  EXPECT_FALSE(g.joints[2].has_position_channels());
  ASSERT_EQ(g.num_frames(), 2);
  EXPECT_NEAR(g.frame_time_s, 0.016667, 1e-12);
  EXPECT_NEAR(g.time[1], 0.016667, 1e-12);
  EXPECT_NEAR(g.rate_hz(), 60.0, 0.01);
}

TEST(BvhReader, RotationIsTheProductOfChannelsInListedOrder) {
  const GloveRecording g = bvh_from_string(kBvh, "test.bvh");
  // Frame 0 is the rest pose.
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(g.rotation(0, j).w(), 1.0, 1e-12);
  // Frame 1, Hips: Y 30, X -20, Z 10 -> R = Ry Rx Rz.
  const Eigen::Matrix3d hips = rot(1, 30) * rot(0, -20) * rot(2, 10);
  EXPECT_TRUE(g.rotation(1, 0).toRotationMatrix().isApprox(hips, 1e-12));
  // LeftHand: Y 5, X 15, Z -25.
  EXPECT_TRUE(g.rotation(1, 1).toRotationMatrix().isApprox(rot(1, 5) * rot(0, 15) * rot(2, -25), 1e-12));
  // LeftHandIndex1: Z 40, X -10, Y 20.
  EXPECT_TRUE(g.rotation(1, 2).toRotationMatrix().isApprox(rot(2, 40) * rot(0, -10) * rot(1, 20), 1e-12));
  // Thumb: X 10, Y 20, Z 30 then positions.
  EXPECT_TRUE(g.rotation(1, 3).toRotationMatrix().isApprox(rot(0, 10) * rot(1, 20) * rot(2, 30), 1e-12));
  EXPECT_GE(g.rotation(1, 0).w(), 0.0);
}

TEST(BvhReader, PositionChannelsReplaceTheOffset) {
  const GloveRecording g = bvh_from_string(kBvh, "test.bvh");
  EXPECT_TRUE(g.translation(0, 0).isApprox(Eigen::Vector3d(0.01, 0.02, 0.03)));
  EXPECT_TRUE(g.translation(1, 0).isApprox(Eigen::Vector3d(0.10, 1.02, -0.05)));
  EXPECT_TRUE(g.translation(1, 1).isApprox(g.joints[1].offset_P));  // no position channels
  EXPECT_TRUE(g.translation(1, 3).isApprox(Eigen::Vector3d(0.025, -0.01, 0.035)));
}

TEST(BvhReader, UnitsOption) {
  BvhReadOptions o;
  o.metres_per_unit = 1.0;
  const GloveRecording g = bvh_from_string(kBvh, "test.bvh", o);
  EXPECT_NEAR(g.joints[0].offset_P.y(), 100.0, 1e-12);
  o.metres_per_unit = -1;
  EXPECT_THROW(bvh_from_string(kBvh, "test.bvh", o), core::InputError);
}

TEST(BvhReader, FewerRotationChannelsAndLooseFormatting) {
  const std::string text =
      "HIERARCHY\r\nROOT root {\r\n  OFFSET 0 0 0\r\n  CHANNELS 2 Zrotation Xrotation\r\n"
      "  JOINT Left Hand Index 1\r\n  {\r\n    OFFSET 1 2 3\r\n    CHANNELS 1 yrotation\r\n"
      "    End Site\r\n    {\r\n      OFFSET 0 1 0\r\n    }\r\n  }\r\n}\r\n"
      "MOTION\r\nFrames : 1\r\nFrame Time : 0.01\r\n\r\n  90 +45\t-30  \r\n\r\n";
  const GloveRecording g = bvh_from_string(text, "loose.bvh");
  ASSERT_EQ(g.num_joints(), 2);
  EXPECT_EQ(g.joints[1].name, "Left Hand Index 1");
  EXPECT_TRUE(g.rotation(0, 0).toRotationMatrix().isApprox(rot(2, 90) * rot(0, 45), 1e-12));
  EXPECT_TRUE(g.rotation(0, 1).toRotationMatrix().isApprox(rot(1, -30), 1e-12));
}

TEST(BvhReader, ReadsFromFile) {
  testing::TempDir dir;
  core::write_text_file_atomic(dir.file("a.bvh"), kBvh);
  EXPECT_EQ(read_bvh(dir.file("a.bvh")).num_frames(), 2);
  EXPECT_THROW(read_bvh(dir.file("none.bvh")), core::InputError);
}

TEST(BvhReaderErrors, WrongNumberOfValuesNamesLineAndCount) {
  const std::string bad = replace(kBvh, "2.5 -1 3.5\n", "2.5 -1\n");
  const std::string e = error_of(bad);
  EXPECT_NE(e.find("test.bvh:30"), std::string::npos) << e;
  EXPECT_NE(e.find("has 17 values; expected 18"), std::string::npos) << e;
  EXPECT_NE(error_of(replace(kBvh, "2.5 -1 3.5\n", "2.5 -1 3.5 7\n")).find("expected 18"),
            std::string::npos);
}

TEST(BvhReaderErrors, NanInfAndGarbageValues) {
  for (const char* v : {"nan", "inf", "-inf", "1e999", "abc", "1.2.3"}) {
    const std::string e = error_of(replace(kBvh, "40 -10 20", std::string("40 ") + v + " 20"));
    EXPECT_NE(e.find("test.bvh:30"), std::string::npos) << v << ": " << e;
    EXPECT_NE(e.find("value 11"), std::string::npos) << v << ": " << e;
  }
}

TEST(BvhReaderErrors, TruncatedFiles) {
  const std::string text = kBvh;
  // Fewer frames than declared.
  std::string e = error_of(text.substr(0, text.rfind("10 102")));
  EXPECT_NE(e.find("after 1 of the 2 frames"), std::string::npos) << e;
  // Cut inside the hierarchy.
  e = error_of(text.substr(0, text.find("\t\tJOINT LeftHandThumb1")));
  EXPECT_NE(e.find("file ends inside joint 'LeftHand'"), std::string::npos) << e;
  EXPECT_NE(e.find("opened at line 6"), std::string::npos) << e;
  e = error_of(text.substr(0, text.find("Frame Time")));
  EXPECT_NE(e.find("test.bvh:"), std::string::npos) << e;
  // Every prefix is either valid or an InputError.
  for (size_t n = 0; n <= text.size(); ++n) {
    try {
      bvh_from_string(text.substr(0, n), "cut.bvh");
    } catch (const core::InputError&) {
    }
  }
}

TEST(BvhReaderErrors, BadHierarchyWithLine) {
  struct Case {
    std::string from, to, expect;
  };
  const std::vector<Case> cases = {
      {"HIERARCHY", "HIERARCHIE", "test.bvh:1: expected HIERARCHY"},
      {"\t\tCHANNELS 3 Yrotation Xrotation Zrotation", "\t\tCHANNELS 3 Yrotation Xrotation Wrotation",
       "test.bvh:9: unknown channel 'Wrotation'"},
      {"\t\tCHANNELS 3 Yrotation Xrotation Zrotation", "\t\tCHANNELS 3 Yrotation Xrotation Yrotation",
       "test.bvh:9: channel Yrotation listed twice"},
      {"\t\tCHANNELS 3 Yrotation", "\t\tCHANNELS 9 Yrotation", "test.bvh:9: channel count"},
      {"\t\tOFFSET 10.0 0.0 -2.5", "\t\tOFFSET 10.0 zero -2.5", "test.bvh:8: 'zero' is not a number"},
      {"\t\tOFFSET 10.0 0.0 -2.5", "\t\tOFSET 10.0 0.0 -2.5", "test.bvh:8: unexpected 'OFSET'"},
      {"\t\tJOINT LeftHandThumb1", "\t\tJOINT LeftHandIndex1", "test.bvh:19: joint name 'LeftHandIndex1' appears twice"},
      {"\tJOINT LeftHand\n\t{", "\tJOINT LeftHand\n\t(", "test.bvh:7: expected '{'"},
      {"\t\t\t\tOFFSET 3.0 0.0 0.0\n", "", "test.bvh:16: block opened at line 14 has no OFFSET"},
      {"MOTION\nFrames: 2", "MOTION\nFrames: -2", "frame count"},
      {"Frame Time: 0.016667", "Frame Time: 0", "test.bvh:28: frame time"},
      {"Frames: 2\n", "Frames: 1\n", "test.bvh:30: data after the 1 frames"},
      {"\tJOINT LeftHand\n", "\tJOINT\n", "test.bvh:6: JOINT without a name"},
      {"\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n", "", "test.bvh:17: joint 'LeftHandIndex1' has no CHANNELS"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(replace(kBvh, c.from, c.to));
    EXPECT_NE(e.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << e;
  }
  EXPECT_NE(error_of("").find("expected HIERARCHY"), std::string::npos);
  EXPECT_NE(error_of("HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 0.1\n").find("hierarchy is empty"),
            std::string::npos);
}

TEST(BvhReaderErrors, DeepNestingDoesNotExhaustTheStack) {
  std::string text = "HIERARCHY\n";
  const int depth = 20000;
  for (int i = 0; i < depth; ++i)
    text += (i ? "JOINT j" : "ROOT j") + std::to_string(i) + "\n{\nOFFSET 0 0 1\nCHANNELS 1 Xrotation\n";
  for (int i = 0; i < depth; ++i) text += "}\n";
  text += "MOTION\nFrames: 1\nFrame Time: 0.1\n";
  for (int i = 0; i < depth; ++i) text += "1 ";
  text += "\n";
  const GloveRecording g = bvh_from_string(text, "deep.bvh");
  EXPECT_EQ(g.num_joints(), depth);
  EXPECT_EQ(g.joints.back().parent, depth - 2);
}

}  // namespace
}  // namespace fingertrack::io
