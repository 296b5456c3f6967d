#include <gtest/gtest.h>

#include "fingertrack/sim/hand_axes.h"
#include "fingertrack/sim/wrist.h"
#include "test_support.h"

namespace fingertrack::sim {
namespace {

TEST(HandAxes, ReferenceModelBackOfHandIsMinusX) {
  const hand::HandModel m = hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
  const HandAxes a = hand_axes(m, axis_from_name("y"));
  // hand.csv: fingers along -y, back of the hand -x, thumb toward +z.
  EXPECT_NEAR(a.dorsal_H.dot(-Eigen::Vector3d::UnitX()), 1.0, 1e-9);
  EXPECT_NEAR(a.length_H.dot(-Eigen::Vector3d::UnitY()), 1.0, 1e-9);
  EXPECT_EQ(a.thumb_side, 1.0);
  const Eigen::Matrix3d R = a.R_HA();
  EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
}

TEST(HandAxes, FingerLevelsCountJointsFromThePalm) {
  const hand::HandModel m = hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
  const std::vector<int> level = finger_levels(m);
  EXPECT_EQ(level[size_t(m.bone_index("hand"))], 0);
  EXPECT_EQ(level[size_t(m.bone_index("index1"))], 1);
  EXPECT_EQ(level[size_t(m.bone_index("index3"))], 3);
  EXPECT_EQ(level[size_t(m.bone_index("thumb2"))], 2);
}

TEST(HandAxes, OrientationAnglesMeanPalmDownSideUp) {
  const hand::HandModel m = hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
  const HandAxes a = hand_axes(m, 1);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  // Palm down: the back of the hand faces up, fingers forward (+x).
  Eigen::Matrix3d R = hand_orientation(a, 0, 0, 0);
  EXPECT_NEAR((R * a.dorsal_H).dot(up), 1.0, 1e-9);
  EXPECT_NEAR((R * a.length_H).dot(Eigen::Vector3d::UnitX()), 1.0, 1e-9);
  // 90: thumb up.
  R = hand_orientation(a, 0, 0, 90);
  EXPECT_NEAR((R * a.width_H).dot(up) * a.thumb_side, 1.0, 1e-9);
  // 180: palm up.
  R = hand_orientation(a, 0, 0, 180);
  EXPECT_NEAR((R * a.dorsal_H).dot(up), -1.0, 1e-9);
  // Pitch up lifts the fingers.
  R = hand_orientation(a, 0, 30, 0);
  EXPECT_GT((R * a.length_H).dot(up), 0.4);
}

}  // namespace
}  // namespace fingertrack::sim
