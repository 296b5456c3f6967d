// The reference .bin models: layout, conversion into a bundle, plausibility of the joint
// model's output on the rest-pose template, Eigen vs TorchScript after export.
#include "fingertrack/runtime/reference_model.h"

#include <gtest/gtest.h>

#include <fstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/runtime/object_space.h"
#include "fingertrack/runtime/script_model.h"
#include "runtime_test_util.h"

namespace fingertrack::runtime {
namespace {

using testing::reference_dir;
using testing::TempDir;

TEST(ReferenceModel, ReadsTheBinaryLayout) {
  const Mlp mk = read_reference_mlp(reference_dir() + "/marker_model.bin");
  EXPECT_EQ(mk.describe(), "27-200-150-200-27");
  ASSERT_EQ(mk.layers.size(), 4u);
  EXPECT_EQ(mk.layers[0].activation, Activation::kRelu);
  EXPECT_EQ(mk.layers[2].activation, Activation::kRelu);
  EXPECT_EQ(mk.layers[3].activation, Activation::kLinear);
  const Mlp jt = read_reference_mlp(reference_dir() + "/joint_model.bin");
  EXPECT_EQ(jt.describe(), "27-200-200-200-26");
  EXPECT_EQ(jt.layers[3].activation, Activation::kLinear);
}

TEST(ReferenceModel, ReadsTheTemplate) {
  const ReferenceTemplate t = read_reference_template(reference_dir() + "/hand.csv");
  ASSERT_EQ(t.marker_names.size(), 9u);
  EXPECT_EQ(t.marker_names[0], "LEHAR");
  EXPECT_EQ(t.marker_names[8], "LTHF");
  EXPECT_EQ(t.alignment_markers, (std::vector<int>{0, 1, 2}));
  EXPECT_FLOAT_EQ(t.p_H(0, 1), -0.03000002f);
  EXPECT_FLOAT_EQ(t.p_H(2, 8), 0.09483665f);
}

TEST(ReferenceModel, RefusesBrokenFiles) {
  TempDir dir;
  const std::string bin = core::read_text_file(reference_dir() + "/joint_model.bin");
  core::write_text_file_atomic(dir.file("short.bin"), bin.substr(0, bin.size() - 10));
  try {
    read_reference_mlp(dir.file("short.bin"));
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("layer 3 bias"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("short.bin"), std::string::npos) << e.what();
  }
  std::string bad_act = bin;
  bad_act[8] = 7;  // layer 0 activation
  core::write_text_file_atomic(dir.file("act.bin"), bad_act);
  EXPECT_THROW(read_reference_mlp(dir.file("act.bin")), core::InputError);
  core::write_text_file_atomic(dir.file("long.bin"), bin + "xx");
  EXPECT_THROW(read_reference_mlp(dir.file("long.bin")), core::InputError);
  core::write_text_file_atomic(dir.file("hand.csv"), "marker,marker.pos.x,marker.pos.y\nA,1,2\n");
  EXPECT_THROW(read_reference_template(dir.file("hand.csv")), core::InputError);
  core::write_text_file_atomic(dir.file("hand2.csv"),
                         "marker,marker.pos.x,marker.pos.y,marker.pos.z,alignment\n"
                         "A,1,2,x,1\n");
  try {
    read_reference_template(dir.file("hand2.csv"));
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("hand2.csv:2"), std::string::npos) << e.what();
  }
}

// The rest pose (markers exactly on the template) is an ordinary open hand: the reference
// joint model must answer with small angles, not garbage.
TEST(ReferenceModel, JointModelGivesPlausibleAnglesAtRest) {
  const ModelBundle b = load_reference_model(reference_dir());
  ASSERT_EQ(b.num_joints(), 26);
  EXPECT_EQ(b.joint_names[0], "index1.x");
  EXPECT_EQ(b.joint_names[25], "thumb3.x");
  const Eigen::VectorXf x = Eigen::Map<const Eigen::VectorXf>(b.template_H.data(), 27);
  const Eigen::VectorXf q = mlp_forward(b.joint_net, b.joint_norm, x);
  ASSERT_TRUE(q.allFinite());
  EXPECT_LT(q.cwiseAbs().maxCoeff(), 60.0 * core::kRadPerDeg) << q.transpose() * core::kDegPerRad;
  EXPECT_LT(q.cwiseAbs().mean(), 20.0 * core::kRadPerDeg) << q.transpose() * core::kDegPerRad;
  // The marker model, given all markers, returns them (autoencoder) to within a few cm.
  const Eigen::VectorXf y = mlp_forward(std::get<Mlp>(b.marker_net), b.marker_norm, x);
  EXPECT_LT((y - x).cwiseAbs().maxCoeff(), 0.03f) << (y - x).transpose();
  // Occluding the index fingertip (LMIF): the prediction stays near the template.
  Eigen::VectorXf xo = x;
  xo.segment<3>(3 * 5).setZero();
  const Eigen::VectorXf yo = mlp_forward(std::get<Mlp>(b.marker_net), b.marker_norm, xo);
  EXPECT_LT((yo.segment<3>(15) - x.segment<3>(15)).norm(), 0.05f);
}

TEST(ReferenceModel, ExportedTorchScriptMatchesEigen) {
  TempDir dir;
  const ModelBundle b = load_reference_model(reference_dir());
  save_model_file(dir.file("ref.pt"), b);
  const ScriptModel sm(dir.file("ref.pt"));
  RowMatrixXf x(4, 27);
  for (int r = 0; r < 4; ++r) {
    x.row(r) = Eigen::Map<const Eigen::VectorXf>(b.template_H.data(), 27).transpose();
    x.row(r).array() += 0.004f * float(r) * Eigen::ArrayXf::LinSpaced(27, -1, 1).transpose();
  }
  x.block(1, 15, 1, 3).setZero();
  const RowMatrixXf m = sm.predict_markers(x), j = sm.predict_joints(x);
  for (int r = 0; r < 4; ++r) {
    const Eigen::VectorXf xr = x.row(r).transpose();
    const Eigen::VectorXf em = mlp_forward(std::get<Mlp>(b.marker_net), b.marker_norm, xr);
    const Eigen::VectorXf ej = mlp_forward(b.joint_net, b.joint_norm, xr);
    EXPECT_LT((m.row(r).transpose() - em).cwiseAbs().maxCoeff(), 1e-5f);
    EXPECT_LT((j.row(r).transpose() - ej).cwiseAbs().maxCoeff(), 1e-5f);
  }
}

// Unity (left-handed) -> right-handed: the bundle's angles about y and z are the raw
// network's negated, those about x unchanged.
TEST(ReferenceModel, JointOutputsAreConvertedToRightHandedAngles) {
  const ModelBundle b = load_reference_model(reference_dir());
  const Mlp raw = read_reference_mlp(reference_dir() + "/joint_model.bin");
  const Eigen::VectorXf x = Eigen::Map<const Eigen::VectorXf>(b.template_H.data(), 27);
  const Eigen::VectorXf ours = mlp_forward(b.joint_net, b.joint_norm, x);
  const Eigen::VectorXf theirs = mlp_forward(raw, Normalization{}, x) * float(core::kPi);
  ASSERT_EQ(ours.size(), 26);
  int flipped = 0;
  for (int k = 0; k < 26; ++k) {
    const char axis = b.joint_names[size_t(k)].back();
    const float sign = axis == 'x' ? 1.0f : -1.0f;
    flipped += sign < 0;
    EXPECT_NEAR(ours[k], sign * theirs[k], 1e-5f) << b.joint_names[size_t(k)];
  }
  EXPECT_EQ(flipped, 19);  // 4 fingers x (1.y, 1.z, 2.y, 3.y) + thumb1.y, thumb1.z, thumb2.y
}

TEST(ReferenceModel, HandModelConfigMustMatch) {
  const std::string path = testing::reference_hand_model_path();
  const std::string text = core::read_text_file(path);
  const ModelBundle b = load_reference_model(reference_dir(), text, path);
  EXPECT_EQ(b.hand_model, text);
  const hand::HandModel h = hand::HandModel::parse(text, path);
  // The template and the hand model's rest markers agree (DESIGN: within 2 mm).
  const Eigen::Matrix3Xd rest = h.rest_markers_H();
  EXPECT_LT((rest - b.template_H.cast<double>()).colwise().norm().maxCoeff(), 0.002);
  // A hand model with other joints is refused, naming the config.
  const std::string other = core::read_text_file(testing::config_path("hand/qualisys-glove13.toml"));
  try {
    load_reference_model(reference_dir(), other, "glove13.toml");
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("glove13.toml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fingertrack::runtime
