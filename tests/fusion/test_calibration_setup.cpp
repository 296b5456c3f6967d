#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/fusion/calibration.h"
#include "sim_util.h"

namespace fingertrack::fusion {
namespace {

TEST(ScaleLayout, GroupsPerFingerAndPerSegment) {
  const hand::HandModel model = testing_util::pavllo_model();
  const ScaleLayout none = ScaleLayout::make(model, ScaleMode::kNone);
  EXPECT_EQ(none.num_groups(), 0);
  EXPECT_FALSE(none.palm);
  const ScaleLayout finger = ScaleLayout::make(model, ScaleMode::kPerFinger);
  EXPECT_TRUE(finger.palm);
  EXPECT_EQ(finger.num_groups(), 5);
  const int index2 = model.bone_index("index2"), index_tip = model.bone_index("index_tip");
  EXPECT_EQ(finger.bone_group[size_t(index2)], finger.bone_group[size_t(index_tip)]);
  EXPECT_EQ(finger.group_names[size_t(finger.bone_group[size_t(index2)])], "index");
  EXPECT_EQ(finger.bone_group[size_t(model.bone_index("index1"))], -1);  // palm
  const ScaleLayout seg = ScaleLayout::make(model, ScaleMode::kPerSegment);
  EXPECT_EQ(seg.num_groups(), 15);  // 3 offsets below each of the 5 palm joints
  EXPECT_NE(seg.bone_group[size_t(index2)], seg.bone_group[size_t(index_tip)]);
}

TEST(ScaleLayout, GeometryFollowsTheHandShapeRule) {
  const hand::HandModel model = testing_util::pavllo_model();
  hand::HandShape shape;
  shape.length_scale = 0.93;
  shape.width_scale = 1.06;
  shape.finger_scale = {{"thumb", 1.04}, {"ring", 0.97}};
  const hand::HandModel shaped = model.with_shape(shape);
  const ScaleLayout layout = ScaleLayout::make(model, ScaleMode::kPerFinger);
  std::vector<double> scales;
  for (const std::string& f : layout.group_names) {
    const auto it = shape.finger_scale.find(f);
    scales.push_back(shape.length_scale * (it == shape.finger_scale.end() ? 1.0 : it->second));
  }
  const HandGeometry g = make_geometry(model, layout, shape.length_scale, shape.width_scale, scales, {}, {});
  for (int b = 0; b < model.num_bones(); ++b)
    EXPECT_LT((g.offset_P[size_t(b)] - shaped.bones()[size_t(b)].offset_P).norm(), 1e-12) << model.bones()[size_t(b)].name;
  for (int m = 0; m < model.num_markers(); ++m)
    EXPECT_LT((g.p_BM[size_t(m)] - shaped.markers()[size_t(m)].p_BM).norm(), 1e-12) << model.markers()[size_t(m)].name;
}

TEST(CalibrationFrames, AreFullyObservedAndSpreadOut) {
  const hand::HandModel model = testing_util::pavllo_model();
  sim::SimulatedSession ss = testing_util::simulate(40.0, "S2", 21);
  const FusionInput in = make_fusion_input(ss.session, model, "sim");
  CalibrationOptions o;
  o.num_frames = 30;
  o.min_frame_spacing_s = 0.5;
  int level = 0;
  std::string note;
  const std::vector<int64_t> f = select_calibration_frames(in, model, o, &level, &note);
  ASSERT_EQ(f.size(), 30u) << note;
  EXPECT_EQ(level, model.num_markers());
  for (size_t i = 0; i < f.size(); ++i) {
    for (int m = 0; m < model.num_markers(); ++m) EXPECT_TRUE(in.visibility(f[i])[m]);
    if (i > 0) {
      EXPECT_GE(in.time[size_t(f[i])] - in.time[size_t(f[i - 1])], 0.5 - 1e-9);
    }
  }
}

TEST(CalibrationFrames, NoneWithoutAlignmentMarkers) {
  const hand::HandModel model = testing_util::pavllo_model();
  sim::SimulatedSession ss = testing_util::simulate(5.0, "S2", 22);
  FusionInput in = make_fusion_input(ss.session, model, "sim");
  for (int64_t t = 0; t < in.num_frames; ++t) in.visible[size_t(t * in.num_markers + model.alignment_markers()[0])] = 0;
  std::string note;
  EXPECT_TRUE(select_calibration_frames(in, model, CalibrationOptions{}, nullptr, &note).empty());
  EXPECT_NE(note.find("alignment"), std::string::npos) << note;
}

}  // namespace
}  // namespace fingertrack::fusion
