#include "fingertrack/runtime/model_bundle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "fingertrack/core/error.h"
#include "runtime_test_util.h"

namespace fingertrack::runtime {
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
  Eigen::VectorXf x = Eigen::VectorXf::Random(std::get<Mlp>(b.marker_net).inputs()) * 0.1f;
  const Eigen::VectorXf y = mlp_forward(std::get<Mlp>(b.marker_net), b.marker_norm, x);
  const Eigen::VectorXf e = naive_forward(std::get<Mlp>(b.marker_net), b.marker_norm, x);
  ASSERT_EQ(y.size(), 15);
  EXPECT_LT((y - e).cwiseAbs().maxCoeff(), 1e-5f);
  const Eigen::VectorXf yj = mlp_forward(b.joint_net, b.joint_norm, y);
  EXPECT_LT((yj - naive_forward(b.joint_net, b.joint_norm, y)).cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(ModelBundle, DescribeAndWidth) {
  const ModelBundle b = random_bundle();
  EXPECT_EQ(std::get<Mlp>(b.marker_net).describe(), "15-16-12-15");
  EXPECT_EQ(std::get<Mlp>(b.marker_net).max_width(), 16);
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
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("model.pt"), std::string::npos) << e.what();
  }
}

TEST(ModelBundle, ValidationNamesTheBrokenField) {
  ModelBundle b = random_bundle();
  b.format_version = 3;
  expect_invalid(b, "format version 3 is not supported (this build reads versions 1 to 2)");
  b = random_bundle();
  b.format_version = 1;  // MLP, no time inputs: still valid
  EXPECT_NO_THROW(b.validate("x"));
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
  std::get<Mlp>(b.marker_net).layers[1].b.resize(3);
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

// One GRU step in double precision, written from torch's equations (gate order r, z, n).
void reference_gru_step(const GruNet& net, const Normalization& norm, const Eigen::VectorXf& in,
                        Eigen::VectorXd* state, Eigen::VectorXd* out) {
  Eigen::VectorXd x = in.cast<double>();
  if (norm.input_mean.size()) x -= norm.input_mean.cast<double>();
  if (norm.input_std.size()) x = x.cwiseQuotient(norm.input_std.cast<double>());
  auto sigmoid = [](double v) { return 1.0 / (1.0 + std::exp(-v)); };
  int off = 0;
  for (const GruLayer& l : net.layers) {
    const int H = l.hidden();
    const Eigen::VectorXd h = state->segment(off, H);
    Eigen::VectorXd hn(H);
    for (int i = 0; i < H; ++i) {
      double a[3], c[3];  // W_i* x + b_i*, W_h* h + b_h*
      for (int g = 0; g < 3; ++g) {
        const int row = g * H + i;
        a[g] = l.b_ih[row];
        for (int j = 0; j < x.size(); ++j) a[g] += double(l.W_ih(row, j)) * x[j];
        c[g] = l.b_hh[row];
        for (int j = 0; j < H; ++j) c[g] += double(l.W_hh(row, j)) * h[j];
      }
      const double r = sigmoid(a[0] + c[0]), z = sigmoid(a[1] + c[1]);
      const double n = std::tanh(a[2] + r * c[2]);
      hn[i] = (1.0 - z) * n + z * h[i];
    }
    state->segment(off, H) = hn;
    x = hn;
    off += H;
  }
  for (const DenseLayer& l : net.head.layers) {
    Eigen::VectorXd y = l.W.cast<double>() * x + l.b.cast<double>();
    if (l.activation == Activation::kRelu) y = y.cwiseMax(0.0);
    x = y;
  }
  if (norm.output_std.size()) x = x.cwiseProduct(norm.output_std.cast<double>());
  if (norm.output_mean.size()) x += norm.output_mean.cast<double>();
  *out = x;
}

TEST(ModelBundle, GruStepMatchesTheEquations) {
  // Two layers of different widths (one not a multiple of 8: the kernels' remainder paths),
  // a head with a hidden layer, non-identity normalization, 6 steps.
  ModelBundle b = testing::random_gru_bundle(4, {13, 40});
  std::get<GruNet>(b.marker_net).head = testing::random_mlp({40, 9, 15}, 77);
  const GruNet& net = std::get<GruNet>(b.marker_net);
  ASSERT_NO_THROW(b.validate("x"));
  ASSERT_EQ(net.state_size(), 53);
  std::mt19937 rng(3);
  std::normal_distribution<float> nd(0.0f, 1.0f);
  Eigen::VectorXd ref_state = Eigen::VectorXd::Zero(53), ref_out;
  std::vector<float> state(53, 0.0f), state2(53, 0.0f), next(53), out(15), out2(15);
  std::vector<float> scratch(gru_scratch_size(net));
  double worst_y = 0, worst_h = 0;
  for (int t = 0; t < 6; ++t) {
    Eigen::VectorXf x(25);
    for (int i = 0; i < 25; ++i) x[i] = 0.05f * nd(rng);
    x.tail(5).setConstant(0.3f * float(t));  // seconds
    reference_gru_step(net, b.marker_norm, x, &ref_state, &ref_out);
    // Separate buffers and in place must agree exactly.
    gru_step(net, b.marker_norm, x.data(), state.data(), out.data(), next.data(), scratch.data());
    state = next;
    gru_step(net, b.marker_norm, x.data(), state2.data(), out2.data(), state2.data(),
             scratch.data());
    for (int i = 0; i < 15; ++i) {
      worst_y = std::max(worst_y, std::abs(out[i] - ref_out[i]) / (1.0 + std::abs(ref_out[i])));
      EXPECT_EQ(out[i], out2[i]);
    }
    for (int i = 0; i < 53; ++i) {
      worst_h = std::max(worst_h, std::abs(state[i] - ref_state[i]));
      EXPECT_EQ(state[i], state2[i]);
    }
  }
  EXPECT_LT(worst_y, 1e-5);
  EXPECT_LT(worst_h, 1e-5);
  // The state moved (the test would pass on a net that ignores it otherwise).
  EXPECT_GT(ref_state.cwiseAbs().maxCoeff(), 0.1);
  // marker_net_step is the same step for a gru bundle, mlp_forward for an mlp one.
  std::vector<float> s(53, 0.0f), y(15), yg(15), sg(53, 0.0f);
  std::vector<float> sc(marker_net_scratch_size(b));
  const Eigen::VectorXf x = Eigen::VectorXf::Constant(25, 0.02f);
  marker_net_step(b, x.data(), s.data(), y.data(), s.data(), sc.data());
  gru_step(net, b.marker_norm, x.data(), sg.data(), yg.data(), sg.data(), scratch.data());
  EXPECT_EQ(y, yg);
  EXPECT_EQ(s, sg);
  const ModelBundle m = random_bundle(7);
  std::vector<float> sm(marker_net_scratch_size(m)), ym(15);
  const Eigen::VectorXf xm = Eigen::VectorXf::Constant(15, 0.02f);
  marker_net_step(m, xm.data(), nullptr, ym.data(), nullptr, sm.data());
  const Eigen::VectorXf em = mlp_forward(std::get<Mlp>(m.marker_net), m.marker_norm, xm);
  for (int i = 0; i < 15; ++i) EXPECT_EQ(ym[i], em[i]);
}

TEST(ModelBundle, NetKindNamesAndSizes) {
  EXPECT_STREQ(to_string(NetKind::kMlp), "mlp");
  EXPECT_STREQ(to_string(NetKind::kGru), "gru");
  EXPECT_EQ(parse_net_kind("gru", "x"), NetKind::kGru);
  EXPECT_EQ(parse_net_kind("mlp", "x"), NetKind::kMlp);
  const std::string e = testing::error_of([] { parse_net_kind("lstm", "model.pt"); });
  EXPECT_NE(e.find("model.pt"), std::string::npos) << e;
  EXPECT_NE(e.find("\"lstm\" is not known (known: \"mlp\", \"gru\", \"tcn\")"), std::string::npos) << e;
  EXPECT_STREQ(to_string(NetKind::kTcn), "tcn");
  EXPECT_EQ(parse_net_kind("tcn", "x"), NetKind::kTcn);
  // The config's enum indexes this list: it must be in the order of the values.
  EXPECT_EQ(net_kind_names(), (std::vector<std::string>{"mlp", "gru", "tcn"}));
  // A NetKind is the alternative a MarkerNet holds: one registry row per alternative.
  EXPECT_EQ(net_kind_names().size(), std::variant_size_v<MarkerNet>);
  EXPECT_EQ(kind_of(MarkerNet(Mlp())), NetKind::kMlp);
  EXPECT_EQ(kind_of(MarkerNet(GruNet())), NetKind::kGru);
  EXPECT_EQ(kind_of(MarkerNet(TcnNet())), NetKind::kTcn);
  for (size_t i = 0; i < net_kind_names().size(); ++i)
    EXPECT_EQ(parse_net_kind(net_kind_names()[i], "x"), NetKind(i)) << net_kind_names()[i];

  const ModelBundle g = testing::random_gru_bundle(1, {12});
  EXPECT_EQ(g.marker_net_inputs(), 25);
  EXPECT_EQ(g.marker_state_size(), 12);
  EXPECT_EQ(std::get<GruNet>(g.marker_net).describe(), "gru(25: 12)-15");
  EXPECT_EQ(g.describe_marker_net(), "gru(25: 12)-15");
  ModelBundle g2 = testing::random_gru_bundle(1, {8, 8});
  std::get<GruNet>(g2.marker_net).head = testing::random_mlp({8, 6, 15}, 3);
  EXPECT_EQ(std::get<GruNet>(g2.marker_net).describe(), "gru(25: 8x2)-6-15");
  EXPECT_EQ(g2.marker_state_size(), 16);
  EXPECT_EQ(std::get<GruNet>(testing::random_gru_bundle(1, {8, 5}).marker_net).describe(), "gru(25: 8-5)-15");
  EXPECT_EQ(GruNet{}.describe(), "(empty)");
  EXPECT_EQ(random_bundle().marker_state_size(), 0);
  EXPECT_EQ(random_bundle().describe_marker_net(), "15-16-12-15");
}

TEST(ModelBundle, GruValidationNamesTheBrokenField) {
  const ModelBundle good = testing::random_gru_bundle(2, {12, 10});
  ASSERT_NO_THROW(good.validate("x"));
  ModelBundle b = good;
  std::get<GruNet>(b.marker_net).layers[1].W_hh.resize(30, 9);
  expect_invalid(b, "marker_gru: layer 1 W_hh is 30 x 9, expected 3H x H");
  b = good;
  b.marker_options.time_since_seen_inputs = false;
  expect_invalid(b, "marker_gru: layer 0 W_ih is 36 x 25, expected 36 x 20");
  b = good;
  std::get<GruNet>(b.marker_net).layers[1].W_ih.resize(30, 11);
  expect_invalid(b, "marker_gru: layer 1 W_ih is 30 x 11, expected 30 x 12");
  b = good;
  std::get<GruNet>(b.marker_net).layers[0].b_hh.resize(35);
  expect_invalid(b, "marker_gru: layer 0 biases have 36 / 35 values, expected 36");
  b = good;
  std::get<GruNet>(b.marker_net).layers[1].W_hh(3, 4) = std::numeric_limits<float>::infinity();
  expect_invalid(b, "marker_gru: layer 1 has non-finite weights");
  b = good;
  std::get<GruNet>(b.marker_net).head = testing::random_mlp({12, 15}, 1);
  expect_invalid(b, "marker_gru head: takes 12 inputs, expected 10");
  b = good;
  std::get<GruNet>(b.marker_net).head = testing::random_mlp({10, 14}, 1);
  expect_invalid(b, "marker_gru head: gives 14 outputs, expected 15");
  b = good;
  std::get<GruNet>(b.marker_net).head.layers.back().activation = Activation::kRelu;
  expect_invalid(b, "the last layer must be linear");
  b = good;
  std::get<GruNet>(b.marker_net).layers.clear();
  expect_invalid(b, "marker_gru: has no GRU layers");
  // The net is its kind (MarkerNet): another kind's weights replace it, never sit beside it.
  b = good;
  b.marker_net = random_bundle().marker_net;
  EXPECT_EQ(b.marker_kind(), NetKind::kMlp);
  b = random_bundle();
  b.marker_net = std::get<GruNet>(good.marker_net);
  EXPECT_EQ(b.marker_kind(), NetKind::kGru);
  b = good;
  b.format_version = 1;
  expect_invalid(b, "model format version 1 holds an mlp marker net without time inputs");
  b = good;
  b.marker_options.time_since_seen_cap_s = 0.0f;
  expect_invalid(b, "time_since_seen_cap_s = 0: must be finite and > 0");
  b = good;
  b.marker_norm.input_std.resize(20);
  expect_invalid(b, "input_std has 20 values, expected 25");
}

// A TCN over a whole sequence written out the slow obvious way: every layer's output at every
// frame from its inputs at t - (kernel - 1 - j) * dilation (zero before the first frame).
// y: [T] outputs; *history: each layer's last history() inputs, oldest first (the state).
void reference_tcn(const TcnNet& net, const Normalization& norm, const std::vector<Eigen::VectorXf>& xs,
                   std::vector<Eigen::VectorXd>* y, Eigen::VectorXd* history) {
  std::vector<Eigen::VectorXd> h;
  for (const Eigen::VectorXf& in : xs) {
    Eigen::VectorXd x = in.cast<double>();
    if (norm.input_mean.size()) x -= norm.input_mean.cast<double>();
    if (norm.input_std.size()) x = x.cwiseQuotient(norm.input_std.cast<double>());
    h.push_back(x);
  }
  const int T = int(xs.size());
  std::vector<double> state;
  for (const TcnLayer& l : net.layers) {
    const int n = l.inputs();
    for (int t = T - l.history(); t < T; ++t)
      for (int c = 0; c < n; ++c) state.push_back(t >= 0 ? h[size_t(t)][c] : 0.0);
    std::vector<Eigen::VectorXd> next;
    for (int t = 0; t < T; ++t) {
      Eigen::VectorXd o = l.b.cast<double>();
      for (int j = 0; j < l.kernel; ++j) {
        const int src = t - (l.kernel - 1 - j) * l.dilation;
        if (src < 0) continue;
        for (int r = 0; r < l.outputs(); ++r)
          for (int c = 0; c < n; ++c) o[r] += double(l.W(r, j * n + c)) * h[size_t(src)][c];
      }
      if (l.activation == Activation::kRelu) o = o.cwiseMax(0.0);
      next.push_back(o);
    }
    h = next;
  }
  y->clear();
  for (Eigen::VectorXd x : h) {
    for (const DenseLayer& l : net.head.layers) {
      Eigen::VectorXd o = l.W.cast<double>() * x + l.b.cast<double>();
      if (l.activation == Activation::kRelu) o = o.cwiseMax(0.0);
      x = o;
    }
    if (norm.output_std.size()) x = x.cwiseProduct(norm.output_std.cast<double>());
    if (norm.output_mean.size()) x += norm.output_mean.cast<double>();
    y->push_back(x);
  }
  *history = Eigen::Map<const Eigen::VectorXd>(state.data(), Eigen::Index(state.size()));
}

TEST(ModelBundle, TcnStepMatchesTheConvolutionOverTheSequence) {
  // Three layers (dilations 1, 2, 4; widths not multiples of 8), kernel 2 and 3, a head with a
  // hidden layer, non-identity normalization, more frames than the receptive field.
  for (int kernel : {2, 3}) {
    ModelBundle b = testing::random_tcn_bundle(4, {13, 9, 11}, kernel);
    std::get<TcnNet>(b.marker_net).head = testing::random_mlp({11, 7, 15}, 77);
    const TcnNet& net = std::get<TcnNet>(b.marker_net);
    ASSERT_NO_THROW(b.validate("x"));
    const int S = (kernel - 1) * (25 + 2 * 13 + 4 * 9);
    ASSERT_EQ(net.state_size(), S);
    ASSERT_EQ(b.marker_state_size(), S);
    ASSERT_EQ(net.receptive_field(), 1 + (kernel - 1) * 7);
    std::mt19937 rng(3);
    std::normal_distribution<float> nd(0.0f, 1.0f);
    std::vector<float> state(S, 0.0f), state2(S, 0.0f), next(S), out(15), out2(15);
    std::vector<float> scratch(marker_net_scratch_size(b));
    std::vector<Eigen::VectorXf> xs;
    double worst_y = 0, worst_s = 0, moved = 0;
    const int T = net.receptive_field() + 4;
    for (int t = 0; t < T; ++t) {
      Eigen::VectorXf x(25);
      for (int i = 0; i < 25; ++i) x[i] = 0.05f * nd(rng);
      x.tail(5).setConstant(0.3f * float(t));  // seconds
      xs.push_back(x);
      std::vector<Eigen::VectorXd> ref_y;
      Eigen::VectorXd ref_state;
      reference_tcn(net, b.marker_norm, xs, &ref_y, &ref_state);
      // Separate buffers and in place must agree exactly.
      marker_net_step(b, x.data(), state.data(), out.data(), next.data(), scratch.data());
      state = next;
      marker_net_step(b, x.data(), state2.data(), out2.data(), state2.data(), scratch.data());
      ASSERT_EQ(ref_state.size(), S);
      for (int i = 0; i < 15; ++i) {
        const double r = ref_y.back()[i];
        worst_y = std::max(worst_y, std::abs(out[i] - r) / (1.0 + std::abs(r)));
        EXPECT_EQ(out[i], out2[i]);
      }
      for (int i = 0; i < S; ++i) {
        worst_s = std::max(worst_s, std::abs(state[i] - ref_state[i]));
        EXPECT_EQ(state[i], state2[i]);
      }
      // How much the history changes this frame's output (the test could not tell else).
      std::vector<float> zeros(S, 0.0f), fresh(15);
      marker_net_step(b, x.data(), zeros.data(), fresh.data(), zeros.data(), scratch.data());
      for (int i = 0; i < 15; ++i) moved = std::max(moved, double(std::abs(fresh[i] - out[i])));
    }
    EXPECT_LT(worst_y, 1e-5) << "kernel " << kernel;
    EXPECT_LT(worst_s, 1e-5) << "kernel " << kernel;
    EXPECT_GT(moved, 1e-3) << "kernel " << kernel;
  }
}

TEST(ModelBundle, TcnDescribeAndValidation) {
  const ModelBundle good = testing::random_tcn_bundle(2, {12, 10});
  ASSERT_NO_THROW(good.validate("x"));
  EXPECT_EQ(good.describe_marker_net(), "tcn(25: 12-10 k2 d1-2)-15");
  EXPECT_EQ(testing::random_tcn_bundle(2, {8, 8, 8}, 3).describe_marker_net(),
            "tcn(25: 8x3 k3 d1-2-4)-15");
  EXPECT_EQ(TcnNet{}.describe(), "(empty)");
  EXPECT_EQ(good.marker_state_size(), 25 + 2 * 12);
  ModelBundle b = good;
  std::get<TcnNet>(b.marker_net).layers[1].W.resize(10, 25);
  expect_invalid(b, "marker_tcn: layer 1 W is 10 x 25, expected N x 24 (kernel 2 x 12 inputs)");
  b = good;
  b.marker_options.time_since_seen_inputs = false;
  expect_invalid(b, "marker_tcn: layer 0 W is 12 x 50, expected N x 40");
  b = good;
  std::get<TcnNet>(b.marker_net).layers[0].b.resize(11);
  expect_invalid(b, "marker_tcn: layer 0 bias has 11 values, expected 12");
  b = good;
  std::get<TcnNet>(b.marker_net).layers[1].dilation = 0;
  expect_invalid(b, "marker_tcn: layer 1 kernel 2 / dilation 0: must be in [1, 16] / [1, 4096]");
  b = good;
  std::get<TcnNet>(b.marker_net).layers[0].W(3, 4) = std::numeric_limits<float>::quiet_NaN();
  expect_invalid(b, "marker_tcn: layer 0 has non-finite weights");
  b = good;
  std::get<TcnNet>(b.marker_net).head = testing::random_mlp({12, 15}, 1);
  expect_invalid(b, "marker_tcn head: takes 12 inputs, expected 10");
  b = good;
  std::get<TcnNet>(b.marker_net).head.layers.back().activation = Activation::kRelu;
  expect_invalid(b, "marker_tcn head: the last layer must be linear");
  b = good;
  std::get<TcnNet>(b.marker_net).layers.clear();
  expect_invalid(b, "marker_tcn: has no conv layers");
  b = good;
  b.marker_net = std::get<GruNet>(testing::random_gru_bundle(2).marker_net);
  EXPECT_EQ(b.marker_kind(), NetKind::kGru);
  b = testing::random_gru_bundle(2);
  b.marker_net = std::get<TcnNet>(good.marker_net);
  EXPECT_EQ(b.marker_kind(), NetKind::kTcn);
  b = good;
  b.format_version = 1;
  expect_invalid(b, "model format version 1 holds an mlp marker net");
}

}  // namespace
}  // namespace fingertrack::runtime
