// HandModel::with_shape follows the geometry rule documented at HandShape.
#include <gtest/gtest.h>

#include "fingertrack/core/error.h"
#include "fingertrack/hand/hand_model.h"
#include "test_support.h"

namespace fingertrack::hand {
namespace {

using fingertrack::testing::config_path;

HandModel reference_model() { return HandModel::load(config_path("hand/pavllo2018.toml")); }

Eigen::Vector3d joint_H(const HandModel& m, const std::string& bone) {
  HandData d = m.make_data();
  const std::vector<double> zeros(m.num_dofs(), 0.0);
  m.forward_kinematics(Eigen::Isometry3d::Identity(), zeros.data(), &d);
  return d.X_WB[m.bone_index(bone)].translation();
}

TEST(HandShape, LengthScaleStretchesFingersAndPalmLength) {
  const HandModel base = reference_model();
  HandShape s;
  s.length_scale = 1.1;
  const HandModel m = base.with_shape(s);
  // Phalanges: whole offsets scaled.
  for (const char* f : {"index", "middle", "ring", "pinky", "thumb"}) {
    for (const char* seg : {"2", "3", "_tip"}) {
      const std::string b = std::string(f) + seg;
      const std::string p = base.bones()[base.bones()[base.bone_index(b)].parent].name;
      EXPECT_NEAR((joint_H(m, b) - joint_H(m, p)).norm(),
                  1.1 * (joint_H(base, b) - joint_H(base, p)).norm(), 1e-12) << b;
    }
  }
  // Palm: only the component along the fingers (-y) scales.
  const Eigen::Vector3d a = joint_H(base, "index1"), b = joint_H(m, "index1");
  EXPECT_NEAR(b.y(), 1.1 * a.y(), 1e-12);
  EXPECT_NEAR(b.x(), a.x(), 1e-12);
  EXPECT_NEAR(b.z(), a.z(), 1e-12);
  // Markers on the root: same rule; a fingertip marker moves with its tip.
  const Eigen::Matrix3Xd r0 = base.rest_markers_H(), r1 = m.rest_markers_H();
  const int lehal = base.marker_index("LEHAL"), whar = base.marker_index("WHARHAR");
  EXPECT_LT((r1.col(lehal) - r0.col(lehal)).norm(), 1e-12);  // (x only: thickness)
  EXPECT_NEAR(r1(1, whar), 1.1 * r0(1, whar), 1e-12);
  const int lmif = base.marker_index("LMIF");
  const Eigen::Vector3d tip0 = joint_H(base, "index_tip"), tip1 = joint_H(m, "index_tip");
  EXPECT_LT(((r1.col(lmif) - tip1) - (r0.col(lmif) - tip0)).norm(), 1e-12);
  EXPECT_GT((r1.col(lmif) - r0.col(lmif)).norm(), 0.005);
  EXPECT_DOUBLE_EQ(m.shape().length_scale, 1.1);
  EXPECT_EQ(m.config_text(), base.config_text());
  EXPECT_EQ(m.joint_names(), base.joint_names());
}

TEST(HandShape, WidthScaleSpreadsThePalmOnly) {
  const HandModel base = reference_model();
  HandShape s;
  s.width_scale = 0.9;
  const HandModel m = base.with_shape(s);
  for (const char* b : {"index1", "pinky1", "thumb1"}) {
    const Eigen::Vector3d a = joint_H(base, b), c = joint_H(m, b);
    EXPECT_NEAR(c.z(), 0.9 * a.z(), 1e-12) << b;
    EXPECT_NEAR(c.y(), a.y(), 1e-12) << b;
  }
  EXPECT_NEAR((joint_H(m, "index3") - joint_H(m, "index2")).norm(),
              (joint_H(base, "index3") - joint_H(base, "index2")).norm(), 1e-12);
  EXPECT_NEAR(m.bones()[m.bone_index("index2")].radius,
              0.9 * base.bones()[base.bone_index("index2")].radius, 1e-12);
}

TEST(HandShape, FingerScaleTouchesOneFinger) {
  const HandModel base = reference_model();
  HandShape s;
  s.length_scale = 1.05;
  s.finger_scale["index"] = 1.2;
  const HandModel m = base.with_shape(s);
  EXPECT_NEAR((joint_H(m, "index_tip") - joint_H(m, "index1")).norm(),
              1.05 * 1.2 * (joint_H(base, "index_tip") - joint_H(base, "index1")).norm(), 1e-12);
  EXPECT_NEAR((joint_H(m, "middle_tip") - joint_H(m, "middle1")).norm(),
              1.05 * (joint_H(base, "middle_tip") - joint_H(base, "middle1")).norm(), 1e-12);
}

TEST(HandShape, ShapesCompose) {
  const HandModel base = reference_model();
  HandShape a, b, ab;
  a.length_scale = 1.1;
  a.width_scale = 0.95;
  a.finger_scale["thumb"] = 1.1;
  b.length_scale = 0.9;
  b.width_scale = 1.1;
  b.finger_scale["thumb"] = 0.8;
  b.finger_scale["ring"] = 1.1;
  ab.length_scale = 1.1 * 0.9;
  ab.width_scale = 0.95 * 1.1;
  ab.finger_scale["thumb"] = 1.1 * 0.8;
  ab.finger_scale["ring"] = 1.1;
  const HandModel twice = base.with_shape(a).with_shape(b), once = base.with_shape(ab);
  EXPECT_LT((twice.rest_markers_H() - once.rest_markers_H()).norm(), 1e-12);
  EXPECT_NEAR(twice.shape().finger_scale.at("thumb"), 0.88, 1e-12);
  EXPECT_NEAR(twice.shape().width_scale, ab.width_scale, 1e-12);
}

TEST(HandShape, BadShapesAreInputErrors) {
  const HandModel base = reference_model();
  HandShape s;
  s.length_scale = 0.0;
  EXPECT_THROW(base.with_shape(s), core::InputError);
  s = HandShape{};
  s.finger_scale["toe"] = 1.0;
  try {
    base.with_shape(s);
    ADD_FAILURE() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("toe"), std::string::npos) << e.what();
  }
  s = HandShape{};
  s.width_scale = std::nan("");
  EXPECT_THROW(s.validate("test"), core::InputError);
  EXPECT_NO_THROW(HandShape{}.validate("test"));
}

}  // namespace
}  // namespace fingertrack::hand
