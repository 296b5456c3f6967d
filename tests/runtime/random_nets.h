#pragma once
// Random networks for the runtime tests and their data helper (support/make_c_test_data.cpp):
// no gtest, no torch.
#include <cmath>
#include <random>
#include <vector>

#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::testing {

inline runtime::Mlp random_mlp(const std::vector<int>& sizes, uint32_t seed, float scale = 0.3f) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  runtime::Mlp net;
  for (size_t i = 0; i + 1 < sizes.size(); ++i) {
    runtime::DenseLayer l;
    l.W.resize(sizes[i + 1], sizes[i]);
    l.b.resize(sizes[i + 1]);
    for (int k = 0; k < l.W.size(); ++k) l.W.data()[k] = scale * n(rng) / std::sqrt(float(sizes[i]));
    for (int k = 0; k < l.b.size(); ++k) l.b[k] = 0.1f * n(rng);
    l.activation = i + 2 < sizes.size() ? runtime::Activation::kRelu : runtime::Activation::kLinear;
    net.layers.push_back(std::move(l));
  }
  return net;
}

// A random GRU net: `hidden` sizes of the layers, then a dense head of `head` sizes (the last
// one linear). Recurrent weights small enough to keep the state away from saturation.
// head_sees_inputs: the head's input is [last state ; inputs].
inline runtime::GruNet random_gru(int inputs, const std::vector<int>& hidden, const std::vector<int>& head,
                         uint32_t seed, float scale = 0.8f, bool head_sees_inputs = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  auto fill = [&](auto& a, float s) {
    for (int k = 0; k < a.size(); ++k) a.data()[k] = s * n(rng);
  };
  runtime::GruNet net;
  int prev = inputs;
  for (int H : hidden) {
    runtime::GruLayer l;
    l.W_ih.resize(3 * H, prev);
    l.W_hh.resize(3 * H, H);
    l.b_ih.resize(3 * H);
    l.b_hh.resize(3 * H);
    fill(l.W_ih, scale / std::sqrt(float(prev)));
    fill(l.W_hh, scale / std::sqrt(float(H)));
    fill(l.b_ih, 0.2f);
    fill(l.b_hh, 0.2f);
    net.layers.push_back(std::move(l));
    prev = H;
  }
  std::vector<int> sizes = {prev + (head_sees_inputs ? inputs : 0)};
  sizes.insert(sizes.end(), head.begin(), head.end());
  net.head = random_mlp(sizes, seed + 7);
  net.head_sees_inputs = head_sees_inputs;
  return net;
}

// A random TCN: conv layers of `channels` (layer i: `kernel` taps, dilation 2^i, relu), then
// a dense head of `head` sizes (the last one linear).
inline runtime::TcnNet random_tcn(int inputs, const std::vector<int>& channels, const std::vector<int>& head,
                         uint32_t seed, int kernel = 2, float scale = 0.8f) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  runtime::TcnNet net;
  int prev = inputs;
  for (size_t i = 0; i < channels.size(); ++i) {
    runtime::TcnLayer l;
    l.kernel = kernel;
    l.dilation = 1 << i;
    l.W.resize(channels[i], kernel * prev);
    l.b.resize(channels[i]);
    for (int k = 0; k < l.W.size(); ++k) l.W.data()[k] = scale * n(rng) / std::sqrt(float(kernel * prev));
    for (int k = 0; k < l.b.size(); ++k) l.b[k] = 0.1f * n(rng);
    net.layers.push_back(std::move(l));
    prev = channels[i];
  }
  std::vector<int> sizes = {prev};
  sizes.insert(sizes.end(), head.begin(), head.end());
  net.head = random_mlp(sizes, seed + 7);
  return net;
}

// `b` with its marker net replaced by a random GRU (mask and time-since-seen inputs): the
// predictions stay within a few centimetres of the template (output normalization), so the
// tracker's gates and limits see plausible hands. `head`: dense widths before the output.
inline runtime::ModelBundle with_random_gru(runtime::ModelBundle b, const std::vector<int>& hidden, uint32_t seed,
                                   float output_std_m = 0.01f, std::vector<int> head = {},
                                   bool head_sees_inputs = false) {
  const int M = b.num_markers();
  head.push_back(3 * M);
  b.marker_options.marker_input_mask = true;
  b.marker_options.time_since_seen_inputs = true;
  b.marker_net = random_gru(b.marker_net_inputs(), hidden, head, seed, 0.8f, head_sees_inputs);
  b.marker_norm = runtime::Normalization();
  b.marker_norm.input_std = Eigen::VectorXf::Constant(b.marker_net_inputs(), 0.05f);
  b.marker_norm.input_std.tail(2 * M).setConstant(0.5f);  // mask and seconds
  b.marker_norm.output_mean = Eigen::Map<const Eigen::VectorXf>(b.template_H.data(), 3 * M);
  b.marker_norm.output_std = Eigen::VectorXf::Constant(3 * M, output_std_m);
  return b;
}

// The same with a random TCN marker net.
inline runtime::ModelBundle with_random_tcn(runtime::ModelBundle b, const std::vector<int>& channels, uint32_t seed,
                                   float output_std_m = 0.01f, int kernel = 2) {
  const int M = b.num_markers();
  b = with_random_gru(std::move(b), {1}, seed, output_std_m);  // inputs and normalization
  b.marker_net = random_tcn(b.marker_net_inputs(), channels, {3 * M}, seed, kernel);
  return b;
}

}  // namespace fingertrack::testing
