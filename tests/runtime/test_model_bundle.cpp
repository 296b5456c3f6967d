#include "fingertrack/runtime/model_bundle.h"

#include <gtest/gtest.h>

#include "fingertrack/core/error.h"
#include "runtime_test_util.h"

namespace fingertrack {
namespace {

using testing::random_bundle;

// Forward pass written out the slow obvious way.
Eigen::VectorXf naive_forward(const Mlp& net, const Normalization& n, Eigen::VectorXf x) {
  if (n.input_mean.size()) x -= n.input_mean;
  if (n.input_std.size()) x = x.cwiseQuotient(n.input_std);
  for (const DenseLayer& l : net.layers) {
    Eigen::VectorXf y(l.W.rows());
    for (int r = 0; r < l.W.rows(); ++r) {
      double s = l.b[r];
      for (int c = 0; c < l.W.cols(); ++c) s += double(l.W(r, c)) * x[c];
      y[r] = l.activation == Activation::kRelu ? std::max(0.0, s) : s;
    }
    x = y;
  }
  if (n.output_std.size()) x = x.cwiseProduct(n.output_std);
  if (n.output_mean.size()) x += n.output_mean;
  return x;
}

TEST(ModelBundle, EigenForwardMatchesNaive) {
  const ModelBundle b = random_bundle(7);
  Eigen::VectorXf x = Eigen::VectorXf::Random(b.marker_net.inputs()) * 0.1f;
  const Eigen::VectorXf y = mlp_forward(b.marker_net, b.marker_norm, x);
  const Eigen::VectorXf e = naive_forward(b.marker_net, b.marker_norm, x);
  ASSERT_EQ(y.size(), 15);
  EXPECT_LT((y - e).cwiseAbs().maxCoeff(), 1e-5f);
  const Eigen::VectorXf yj = mlp_forward(b.joint_net, b.joint_norm, y);
  EXPECT_LT((yj - naive_forward(b.joint_net, b.joint_norm, y)).cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(ModelBundle, DescribeAndWidth) {
  const ModelBundle b = random_bundle();
  EXPECT_EQ(b.marker_net.describe(), "15-16-12-15");
  EXPECT_EQ(b.marker_net.max_width(), 16);
  EXPECT_EQ(b.joint_net.inputs(), 15);
  EXPECT_EQ(b.joint_net.outputs(), 4);
  EXPECT_EQ(Mlp{}.describe(), "(empty)");
}

TEST(ModelBundle, ValidAndMaskedBundlesPass) {
  EXPECT_NO_THROW(random_bundle().validate("x"));
  const ModelBundle m = random_bundle(3, true);
  EXPECT_EQ(m.marker_net_inputs(), 20);
  EXPECT_NO_THROW(m.validate("x"));
}

void expect_invalid(const ModelBundle& b, const std::string& needle) {
  try {
    b.validate("model.pt");
    ADD_FAILURE() << "accepted a bundle that should fail with '" << needle << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("model.pt"), std::string::npos) << e.what();
  }
}

TEST(ModelBundle, ValidationNamesTheBrokenField) {
  ModelBundle b = random_bundle();
  b.format_version = 2;
  expect_invalid(b, "format version 2");
  b = random_bundle();
  b.hand = "both";
  expect_invalid(b, "hand is 'both'");
  b = random_bundle();
  b.marker_names[4] = "A0";
  expect_invalid(b, "lists 'A0' twice");
  b = random_bundle();
  b.template_H.conservativeResize(3, 4);
  expect_invalid(b, "template_H has 4 markers");
  b = random_bundle();
  b.alignment_markers = {0, 1, 7};
  expect_invalid(b, "alignment marker index 7");
  b = random_bundle();
  b.alignment_markers = {0, 1};
  expect_invalid(b, "need at least 3");
  b = random_bundle();
  b.joint_names.push_back("extra.x");
  expect_invalid(b, "joint_net: gives 4 outputs, expected 5");
  b = random_bundle();
  b.marker_options.marker_input_mask = true;
  expect_invalid(b, "marker_net: takes 15 inputs, expected 20");
  b = random_bundle();
  b.marker_net.layers[1].b.resize(3);
  expect_invalid(b, "layer 1 bias has 3 values");
  b = random_bundle();
  b.joint_net.layers[0].W(0, 0) = std::numeric_limits<float>::quiet_NaN();
  expect_invalid(b, "non-finite weights");
  b = random_bundle();
  b.joint_norm.output_std[2] = 0.0f;
  expect_invalid(b, "output_std must be > 0");
  b = random_bundle();
  b.marker_norm.input_mean.resize(3);
  expect_invalid(b, "input_mean has 3 values");
  b = random_bundle();
  b.angle_unit = "deg";
  expect_invalid(b, "angle unit is 'deg'");
}

}  // namespace
}  // namespace fingertrack
