#pragma once
// Small bundles built in code for the runtime tests.
#include <random>
#include <string>
#include <vector>

#include "fingertrack/core/files.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/reference_model.h"
#include "random_nets.h"
#include "test_support.h"

namespace fingertrack::testing {

inline std::string reference_dir() {
  const std::string d = shared_data("pavllo2018");
  return d;
}
inline std::string reference_hand_model_path() { return config_path("hand/pavllo2018.toml"); }

// A 5-marker bundle with random networks; markers 0..2 align. Template: a small hand-like
// cloud (metres).
inline runtime::ModelBundle random_bundle(uint32_t seed = 1, bool mask = false) {
  runtime::ModelBundle b;
  b.marker_names = {"A0", "A1", "A2", "T0", "T1"};
  b.alignment_markers = {0, 1, 2};
  b.template_H.resize(3, 5);
  b.template_H << 0.00f, -0.03f, -0.01f, 0.00f, 0.01f,   //
      -0.08f, 0.00f, -0.09f, -0.18f, -0.15f,            //
      -0.03f, 0.00f, 0.03f, 0.01f, 0.09f;
  b.joint_names = {"j0.x", "j0.y", "j1.y", "j2.x"};
  b.marker_options.marker_input_mask = mask;
  const int M = 5;
  b.marker_net = random_mlp({mask ? 4 * M : 3 * M, 16, 12, 3 * M}, seed);
  b.joint_net = random_mlp({3 * M, 20, 4}, seed + 100);
  b.marker_norm.input_mean = Eigen::VectorXf::Constant(b.marker_net_inputs(), 0.01f);
  b.marker_norm.input_std = Eigen::VectorXf::Constant(b.marker_net_inputs(), 0.05f);
  b.joint_norm.output_std = Eigen::VectorXf::LinSpaced(4, 0.5f, 2.0f);
  b.joint_norm.output_mean = Eigen::VectorXf::LinSpaced(4, -0.1f, 0.2f);
  b.train_config = "[train]\nepochs = 3\n";
  b.dataset = "synthetic test";
  b.created_by = "test_runtime";
  return b;
}

// The reference template with a marker network that always predicts the template (linear,
// W = 0, b = template) and a joint network that outputs zeros: makes the temporal logic's
// arithmetic predictable.
inline runtime::ModelBundle template_predictor_bundle() {
  const runtime::ReferenceTemplate t = runtime::read_reference_template(reference_dir() + "/hand.csv");
  runtime::ModelBundle b;
  b.marker_names = t.marker_names;
  b.template_H = t.p_H;
  b.alignment_markers = t.alignment_markers;
  b.joint_names = runtime::reference_joint_names();
  const int M = b.num_markers();
  runtime::DenseLayer l;
  l.W = Eigen::MatrixXf::Zero(3 * M, 3 * M);
  l.b = Eigen::Map<const Eigen::VectorXf>(b.template_H.data(), 3 * M);
  l.activation = runtime::Activation::kLinear;
  std::get<runtime::Mlp>(b.marker_net).layers.push_back(l);
  runtime::DenseLayer j;
  j.W = Eigen::MatrixXf::Zero(b.num_joints(), 3 * M);
  j.b = Eigen::VectorXf::Zero(b.num_joints());
  j.activation = runtime::Activation::kLinear;
  b.joint_net.layers.push_back(j);
  return b;
}

// random_bundle() with a small GRU marker net (inputs 5M: coordinates, mask, seconds).
inline runtime::ModelBundle random_gru_bundle(uint32_t seed = 1, const std::vector<int>& hidden = {12}) {
  return with_random_gru(random_bundle(seed), hidden, seed + 50, 0.05f);
}

// random_bundle() with a small TCN marker net (inputs 5M).
inline runtime::ModelBundle random_tcn_bundle(uint32_t seed = 1, const std::vector<int>& channels = {12, 10},
                                     int kernel = 2) {
  return with_random_tcn(random_bundle(seed), channels, seed + 50, 0.05f, kernel);
}

}  // namespace fingertrack::testing
