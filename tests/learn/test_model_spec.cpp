#include "fingertrack/learn/model_spec.h"

#include <gtest/gtest.h>

#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

TEST(ModelSpec, ReferenceSizes) {
  const TrainOptions o;
  const NetSpec marker = make_net_spec(ModelRole::kMarker, o, 9, 26);
  const NetSpec joint = make_net_spec(ModelRole::kJoint, o, 9, 26);
  EXPECT_EQ(marker.describe(), "27-200-150-200-27");
  EXPECT_EQ(joint.describe(), "27-200-200-200-26");
  EXPECT_EQ(marker.num_parameters(), 27 * 200 + 200 + 200 * 150 + 150 + 150 * 200 + 200 + 200 * 27 + 27);
  EXPECT_EQ(joint.dropout, (std::vector<double>{0.1, 0.1, 0.0}));
  EXPECT_EQ(marker.activation, runtime::Activation::kRelu);
}

TEST(ModelSpec, MaskInputsAndOtherLayouts) {
  TrainOptions o;
  o.marker.inputs.marker_input_mask = true;
  o.marker.activation = runtime::Activation::kLinear;
  EXPECT_EQ(make_net_spec(ModelRole::kMarker, o, 9, 26).describe(), "36-200-150-200-27");
  EXPECT_EQ(make_net_spec(ModelRole::kMarker, o, 9, 26).activation, runtime::Activation::kLinear);
  // The joint predictor never takes the mask; a 13-marker glove with 20 angles.
  EXPECT_EQ(make_net_spec(ModelRole::kJoint, o, 13, 20).describe(), "39-200-200-200-20");
}

TEST(ModelSpec, ModelNames) {
  EXPECT_EQ(parse_model_role("marker", "x"), ModelRole::kMarker);
  EXPECT_EQ(parse_model_role("joint", "x"), ModelRole::kJoint);
  EXPECT_STREQ(to_string(ModelRole::kJoint), "joint");
  EXPECT_NE(testing::error_of([] { parse_model_role("hand", "--model"); }).find("--model"),
            std::string::npos);
}

}  // namespace
}  // namespace fingertrack::learn
