// hand_model_to_toml: a model written back reads to the same model (both shipped configs),
// with replaced numbers too.
#include <gtest/gtest.h>

#include "fingertrack/core/error.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/hand/model_toml.h"
#include "test_support.h"

namespace fingertrack::hand {
namespace {

using testing::config_path;

void expect_same(const HandModel& a, const HandModel& b) {
  EXPECT_EQ(a.name(), b.name());
  EXPECT_EQ(a.hand_side(), b.hand_side());
  EXPECT_EQ(a.joint_names(), b.joint_names());
  EXPECT_EQ(a.marker_names(), b.marker_names());
  EXPECT_EQ(a.sensor_names(), b.sensor_names());
  EXPECT_TRUE(a.length_axis_H().isApprox(b.length_axis_H(), 1e-12));
  EXPECT_TRUE(a.width_axis_H().isApprox(b.width_axis_H(), 1e-12));
  ASSERT_EQ(a.num_bones(), b.num_bones());
  for (int i = 0; i < a.num_bones(); ++i) {
    const BoneSpec &x = a.bones()[size_t(i)], &y = b.bones()[size_t(i)];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.finger, y.finger);
    EXPECT_LT((x.offset_P - y.offset_P).norm(), 1e-12) << x.name;
    EXPECT_LT(x.R_PB_rest.angularDistance(y.R_PB_rest), 1e-10) << x.name;
    EXPECT_NEAR(x.radius, y.radius, 1e-14);
  }
  EXPECT_LT((a.lower_limits() - b.lower_limits()).norm(), 1e-10);
  EXPECT_LT((a.upper_limits() - b.upper_limits()).norm(), 1e-10);
  for (int i = 0; i < a.num_markers(); ++i) {
    EXPECT_LT((a.markers()[size_t(i)].p_BM - b.markers()[size_t(i)].p_BM).norm(), 1e-12);
    EXPECT_EQ(a.markers()[size_t(i)].alignment, b.markers()[size_t(i)].alignment);
    EXPECT_EQ(a.markers()[size_t(i)].bone, b.markers()[size_t(i)].bone);
  }
  for (int i = 0; i < a.num_sensors(); ++i)
    EXPECT_LT(a.sensors()[size_t(i)].R_BS.angularDistance(b.sensors()[size_t(i)].R_BS), 1e-10);
  EXPECT_LT((a.rest_markers_H() - b.rest_markers_H()).norm(), 1e-10);
}

TEST(HandModelToml, ShippedModelsRoundTrip) {
  for (const char* cfg : {"hand/pavllo2018.toml", "hand/qualisys-glove13.toml"}) {
    const HandModel m = HandModel::load(config_path(cfg));
    const std::string text = hand_model_to_toml(m);
    expect_same(m, HandModel::parse(text, cfg));
    // Writing the read-back model gives the same text: the format is a fixed point.
    EXPECT_EQ(hand_model_to_toml(HandModel::parse(text, cfg)), text) << cfg;
  }
}

TEST(HandModelToml, ReplacedNumbersCommentAndName) {
  const HandModel m = HandModel::load(config_path("hand/pavllo2018.toml"));
  HandModelTomlOptions o;
  o.name = "S7";
  o.description = "fitted \"quoted\"";
  o.comment = "line one\nline two";
  for (const BoneSpec& b : m.bones()) o.offset_P.push_back(1.1 * b.offset_P);
  for (const MarkerSpec& k : m.markers()) o.p_BM.push_back(k.p_BM + Eigen::Vector3d(0.001, -0.002, 0.0005));
  for (int s = 0; s < m.num_sensors(); ++s)
    o.R_BS.push_back(m.sensors()[size_t(s)].R_BS * Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * s, Eigen::Vector3d::UnitX())));
  const std::string text = hand_model_to_toml(m, o);
  EXPECT_EQ(text.rfind("# line one\n# line two\n", 0), 0u) << text.substr(0, 80);
  const HandModel r = HandModel::parse(text, "fitted");
  EXPECT_EQ(r.name(), "S7");
  for (int b = 0; b < m.num_bones(); ++b)
    EXPECT_LT((r.bones()[size_t(b)].offset_P - o.offset_P[size_t(b)]).norm(), 1e-12);
  for (int i = 0; i < m.num_markers(); ++i)
    EXPECT_LT((r.markers()[size_t(i)].p_BM - o.p_BM[size_t(i)]).norm(), 1e-12);
  for (int s = 0; s < m.num_sensors(); ++s)
    EXPECT_LT(r.sensors()[size_t(s)].R_BS.angularDistance(o.R_BS[size_t(s)]), 1e-10);
  o.p_BM.pop_back();
  EXPECT_THROW(hand_model_to_toml(m, o), core::InputError);
}

}  // namespace
}  // namespace fingertrack::hand
