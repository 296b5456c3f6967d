// Hand model config reader: the shipped configs load as documented, and every kind of bad
// input is an InputError naming the file and the key.
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"
#include "fingertrack/hand/hand_model.h"
#include "test_support.h"

namespace fingertrack::hand {
namespace {

using fingertrack::testing::config_path;

const char* kMini = R"(# a small valid model
[model]
name = "mini"
hand = "left"

[shape]
length_axis = [0.0, -1.0, 0.0]
width_axis = [0.0, 0.0, 1.0]

[[bone]]
name = "hand"

[[bone]]
name = "f1"
parent = "hand"
finger = "index"
position_H = [0.0, -0.08, 0.02]
rest_euler_deg = [90, 0, 0]
dofs = ["x", "y"]
limits_deg = [[-20, 20], [-10, 90]]
radius = 0.008

[[bone]]
name = "f2"
parent = "f1"
offset = [0.0, 0.0, 0.04]
dofs = ["y"]
limits = [[0.0, 1.5]]

[[bone]]
name = "f_tip"
parent = "f2"
offset = [0.0, 0.0, 0.03]

[[marker]]
name = "A"
bone = "hand"
position_H = [-0.01, -0.05, 0.02]
alignment = true

[[marker]]
name = "B"
bone = "hand"
position_H = [-0.01, -0.05, -0.02]
alignment = true

[[marker]]
name = "C"
bone = "hand"
position = [-0.03, 0.0, 0.0]
alignment = true

[[marker]]
name = "T"
bone = "f_tip"
position = [0.0, 0.0, 0.0]

[[sensor]]
name = "S"
bone = "f1"
mount_euler_deg = [0, 0, 5]
)";

std::string replaced(const std::string& from, const std::string& to) {
  std::string s = kMini;
  const size_t pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << "test bug: '" << from << "' not in the base config";
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

// Parses `text`, expects an InputError naming the source and every fragment in `parts`.
void expect_error(const std::string& text, const std::vector<std::string>& parts) {
  try {
    HandModel::parse(text, "bad.toml");
    ADD_FAILURE() << "expected an InputError mentioning " << parts.at(0);
  } catch (const core::InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("bad.toml", 0), 0u) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "not one line: " << msg;
    for (const std::string& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << msg;
  }
}

TEST(HandConfig, MiniModelParses) {
  const HandModel m = HandModel::parse(kMini, "mini.toml");
  EXPECT_EQ(m.name(), "mini");
  EXPECT_EQ(m.hand_side(), "left");
  EXPECT_EQ(m.config_text(), kMini);
  ASSERT_EQ(m.num_bones(), 4);
  EXPECT_EQ(m.joint_names(), (std::vector<std::string>{"f1.x", "f1.y", "f2.y"}));
  EXPECT_EQ(m.bones()[2].finger, "index");  // inherited from f1
  EXPECT_EQ(m.bones()[3].num_dofs, 0);
  EXPECT_DOUBLE_EQ(m.bones()[1].radius, 0.008);
  EXPECT_NEAR(m.dofs()[1].upper, 90 * core::kRadPerDeg, 1e-12);
  EXPECT_NEAR(m.dofs()[0].lower, -20 * core::kRadPerDeg, 1e-12);
  EXPECT_DOUBLE_EQ(m.dofs()[2].upper, 1.5);  // radians key: no conversion
  EXPECT_EQ(m.alignment_markers(), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(m.sensor_names(), std::vector<std::string>{"S"});
  EXPECT_EQ(m.sensor_bones(), std::vector<int>{1});
  EXPECT_NEAR(m.sensors()[0].R_BS.angularDistance(Eigen::Quaterniond::Identity()),
              5 * core::kRadPerDeg, 1e-9);
  // position_H is the rest position in H, converted into the bone frame.
  const Eigen::Matrix3Xd rest = m.rest_markers_H();
  EXPECT_LT((rest.col(0) - Eigen::Vector3d(-0.01, -0.05, 0.02)).norm(), 1e-12);
  EXPECT_LT((rest.col(2) - Eigen::Vector3d(-0.03, 0, 0)).norm(), 1e-12);
  // f1 has rest Rx(90): its z axis is H's -y, so the tip is 7 cm further along -y.
  EXPECT_LT((rest.col(3) - Eigen::Vector3d(0, -0.15, 0.02)).norm(), 1e-12);
  EXPECT_EQ(m.bone_index("f2"), 2);
  EXPECT_EQ(m.bone_index("nope"), -1);
  EXPECT_EQ(m.marker_index("T"), 3);
  EXPECT_EQ(m.dof_index("f2.y"), 2);
  EXPECT_EQ(m.sensor_index("S"), 0);
}

TEST(HandConfig, UnknownKeysAreRejected) {
  expect_error(replaced("radius = 0.008", "radus = 0.008"), {"'f1'", "unknown key 'radus'"});
  expect_error(replaced("hand = \"left\"", "hand = \"left\"\nscale = 2"),
               {"[model]", "unknown key 'scale'"});
  expect_error(std::string(kMini) + "\n[extra]\nx = 1\n", {"unknown key 'extra'"});
  expect_error(replaced("alignment = true", "alignment = true\nweight = 2"),
               {"'A'", "unknown key 'weight'"});
  expect_error(replaced("mount_euler_deg", "mount_rot"), {"'S'", "unknown key 'mount_rot'"});
  expect_error(replaced("width_axis", "depth_axis"), {"[shape]", "unknown key 'depth_axis'"});
}

TEST(HandConfig, MissingFieldsAreRejected) {
  expect_error(replaced("hand = \"left\"\n", ""), {"[model]", "missing required key 'hand'"});
  expect_error(replaced("parent = \"f1\"\n", ""), {"'f2'", "missing required key 'parent'"});
  expect_error(replaced("offset = [0.0, 0.0, 0.04]\n", ""), {"'f2'", "'offset'"});
  expect_error(replaced("limits = [[0.0, 1.5]]\n", ""), {"'f2'", "'limits_deg'"});
  expect_error(replaced("bone = \"f_tip\"\n", ""), {"'T'", "missing required key 'bone'"});
  expect_error(replaced("position = [0.0, 0.0, 0.0]\n", ""), {"'T'", "'position'"});
  expect_error(replaced("name = \"mini\"\n", ""), {"[model]", "'name'"});
  expect_error(replaced("[model]", "[modl]"), {"unknown key 'modl'"});
}

TEST(HandConfig, DanglingReferencesAreRejected) {
  expect_error(replaced("parent = \"f1\"", "parent = \"f9\""),
               {"'f2'", "'parent'", "no bone named 'f9'"});
  expect_error(replaced("bone = \"f_tip\"", "bone = \"f_top\""),
               {"'T'", "'bone'", "no bone named 'f_top'"});
  expect_error(replaced("bone = \"f1\"\nmount", "bone = \"elbow\"\nmount"),
               {"'S'", "'bone'", "no bone named 'elbow'"});
}

TEST(HandConfig, ParentAfterChildIsRejected) {
  // f_tip names f2 as parent, but is moved before it.
  std::string s = kMini;
  const std::string tip = "[[bone]]\nname = \"f_tip\"\nparent = \"f2\"\noffset = [0.0, 0.0, 0.03]\n";
  const size_t at = s.find(tip);
  ASSERT_NE(at, std::string::npos);
  s.erase(at, tip.size());
  s.insert(s.find("[[bone]]\nname = \"f2\""), tip + "\n");
  expect_error(s, {"'f_tip'", "'parent'", "defined after", "parents must come first"});
}

TEST(HandConfig, BadAxesAndLimitsAreRejected) {
  expect_error(replaced("dofs = [\"x\", \"y\"]", "dofs = [\"x\", \"w\"]"),
               {"'f1'", "'dofs'", "'w' is not one of x, y, z"});
  expect_error(replaced("dofs = [\"x\", \"y\"]", "dofs = [\"y\", \"y\"]"),
               {"'f1'", "'dofs'", "listed twice"});
  expect_error(replaced("[[-20, 20], [-10, 90]]", "[[-20, 20], [90, -10]]"),
               {"'f1'", "'limits_deg'", "f1.y", "min > max"});
  expect_error(replaced("[[-20, 20], [-10, 90]]", "[[-20, 20], [10, 90]]"),
               {"'f1'", "'limits_deg'", "excludes 0"});
  expect_error(replaced("[[-20, 20], [-10, 90]]", "[[-20, 20]]"),
               {"'f1'", "'limits_deg'", "one [min, max] per dof"});
  expect_error(replaced("[[-20, 20], [-10, 90]]", "[[-20, 20], [-10]]"),
               {"'f1'", "'limits_deg'", "[min, max]"});
  expect_error(replaced("limits = [[0.0, 1.5]]", "limits = [[0.0, 1.5]]\nlimits_deg = [[0, 80]]"),
               {"'f2'", "'limits' and 'limits_deg' are exclusive"});
  expect_error(replaced("offset = [0.0, 0.0, 0.03]", "offset = [0.0, 0.0, 0.03]\nlimits_deg = [[0, 1]]"),
               {"'f_tip'", "'limits_deg'", "no dofs"});
}

TEST(HandConfig, DuplicateNamesAreRejected) {
  expect_error(replaced("name = \"f2\"", "name = \"f1\""), {"duplicate bone name 'f1'"});
  expect_error(replaced("name = \"B\"", "name = \"A\""), {"duplicate marker name 'A'"});
  expect_error(std::string(kMini) + "\n[[sensor]]\nname = \"S\"\nbone = \"hand\"\n",
               {"duplicate sensor name 'S'"});
}

TEST(HandConfig, OtherRulesAreEnforced) {
  expect_error(replaced("hand = \"left\"", "hand = \"both\""), {"[model]", "'hand'", "'left' or 'right'"});
  expect_error(replaced("finger = \"index\"", "finger = \"toe\""), {"'f1'", "'finger'"});
  expect_error(replaced("[0.0, 0.0, 0.04]", "[0.0, 0.04]"), {"'f2'", "'offset'", "3 numbers"});
  expect_error(replaced("[0.0, 0.0, 0.04]", "[0.0, \"a\", 0.04]"), {"'f2'", "'offset'", "number"});
  expect_error(replaced("offset = [0.0, 0.0, 0.04]", "offset = [0.0, 0.0, 0.04]\nposition_H = [0.0, 0.0, 0.0]"),
               {"'f2'", "'offset' and 'position_H' are exclusive"});
  expect_error(replaced("name = \"hand\"", "name = \"hand\"\nradius = 0.01"),
               {"'hand'", "'radius'", "root"});
  expect_error(replaced("radius = 0.008", "radius = -0.008"), {"'f1'", "'radius'", ">= 0"});
  expect_error(replaced("name = \"f2\"", "name = \"f.2\""), {"'name'", "dots"});
  expect_error(replaced("rest_euler_deg = [90, 0, 0]", "rest_euler_deg = [90, 0, 0]\nrest_euler_order = \"XYQ\""),
               {"'f1'", "rest_euler_order", "Euler order"});
  expect_error(replaced("width_axis = [0.0, 0.0, 1.0]", "width_axis = [0.0, 1.0, 0.0]"),
               {"[shape]", "perpendicular"});
  // Two alignment markers cannot define a rigid frame; alignment markers must be rigid.
  expect_error(replaced("position = [-0.03, 0.0, 0.0]\nalignment = true", "position = [-0.03, 0.0, 0.0]"),
               {"'alignment'", "at least 3"});
  expect_error(replaced("position = [0.0, 0.0, 0.0]", "position = [0.0, 0.0, 0.0]\nalignment = true"),
               {"'T'", "'alignment'", "root bone"});
}

TEST(HandConfig, SyntaxErrorNamesFileAndLine) {
  expect_error(replaced("name = \"f2\"", "name = \"f2"), {"bad.toml:", "TOML syntax error"});
}

TEST(HandConfig, LoadNamesTheFile) {
  fingertrack::testing::TempDir dir;
  const std::string path = dir.file("typo.toml");
  std::ofstream(path) << replaced("radius = 0.008", "raduis = 0.008");
  try {
    HandModel::load(path);
    ADD_FAILURE() << "expected an InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("raduis"), std::string::npos) << e.what();
  }
  EXPECT_THROW(HandModel::load(dir.file("absent.toml")), core::InputError);
  const std::string good = dir.file("good.toml");
  std::ofstream(good) << kMini;
  EXPECT_EQ(HandModel::load(good).config_text(), kMini);
}

TEST(HandConfig, ReferenceModelHasTheReferenceAngleOrder) {
  const HandModel m = HandModel::load(config_path("hand/pavllo2018.toml"));
  const std::vector<std::string> expected = {
      "index1.x",  "index1.y",  "index1.z",  "index2.y", "index3.y", "middle1.x", "middle1.y",
      "middle1.z", "middle2.y", "middle3.y", "pinky1.x", "pinky1.y", "pinky1.z",  "pinky2.y",
      "pinky3.y",  "ring1.x",   "ring1.y",   "ring1.z",  "ring2.y",  "ring3.y",   "thumb1.x",
      "thumb1.y",  "thumb1.z",  "thumb2.x",  "thumb2.y", "thumb3.x"};
  EXPECT_EQ(m.joint_names(), expected);
  EXPECT_EQ(m.num_dofs(), 26);
  // The left glove's hand.csv, read in right-handed coordinates, is a right hand.
  EXPECT_EQ(m.hand_side(), "right");
  EXPECT_EQ(m.marker_names(), (std::vector<std::string>{"LEHAR", "LEHAL", "WHARHAR", "LRIF",
                                                        "LBAF", "LMIF", "LINF", "LPAL", "LTHF"}));
  EXPECT_EQ(m.alignment_markers(), (std::vector<int>{0, 1, 2}));
  // 15 joints with dofs; the rest are the root and five end sites.
  int joints = 0;
  for (const BoneSpec& b : m.bones()) joints += b.num_dofs > 0;
  EXPECT_EQ(joints, 15);
  EXPECT_EQ(m.num_bones(), 21);
  // Glove: the back of the hand and every phalanx, Axis Neuron names.
  ASSERT_EQ(m.num_sensors(), 16);
  EXPECT_EQ(m.sensor_names()[0], "LeftHand");
  for (const char* s : {"LeftHandThumb1", "LeftHandThumb3", "LeftHandIndex2", "LeftHandPinky3"})
    EXPECT_GE(m.sensor_index(s), 0) << s;
  for (const SensorSpec& s : m.sensors()) EXPECT_GT(m.bones()[s.bone].num_dofs + (s.bone == 0), 0);
  // Limits contain the rest pose and are realistic (within +-120 deg).
  for (const DofSpec& d : m.dofs()) {
    EXPECT_LE(d.lower, 0.0) << d.name;
    EXPECT_GE(d.upper, 0.0) << d.name;
    EXPECT_LT(d.upper - d.lower, 150 * core::kRadPerDeg) << d.name;
  }
  EXPECT_NEAR(m.upper_limits()[m.dof_index("index2.y")], 110 * core::kRadPerDeg, 1e-12);
  EXPECT_NEAR(m.lower_limits()[m.dof_index("index1.y")], -20 * core::kRadPerDeg, 1e-12);
}

TEST(HandConfig, QualisysGloveModelLoads) {
  const HandModel m = HandModel::load(config_path("hand/qualisys-glove13.toml"));
  EXPECT_EQ(m.marker_names(),
            (std::vector<std::string>{"hand_top", "hand_left", "hand_right", "thumb_tip",
                                      "thumb_middle", "index_tip", "index_middle", "middle_tip",
                                      "middle_middle", "ring_tip", "ring_middle", "little_tip",
                                      "little_middle"}));
  EXPECT_EQ(m.alignment_markers(), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(m.hand_side(), "right");
  EXPECT_EQ(m.joint_names(), HandModel::load(config_path("hand/pavllo2018.toml")).joint_names());
  EXPECT_EQ(m.num_sensors(), 0);
}

}  // namespace
}  // namespace fingertrack::hand
