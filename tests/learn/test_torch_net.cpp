#include "fingertrack/learn/torch_net.h"

#include <gtest/gtest.h>

#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

NetSpec small_spec() {
  NetSpec s;
  s.inputs = 6;
  s.hidden = {10, 8};
  s.outputs = 4;
  s.dropout = {0.5, 0.0};
  return s;
}

TEST(TorchNet, ShapesAndLayers) {
  const TrainOptions o;
  MlpNet marker(make_net_spec(ModelRole::kMarker, o, 9, 26), make_cpu_generator(1));
  MlpNet joint(make_net_spec(ModelRole::kJoint, o, 9, 26), make_cpu_generator(1));
  EXPECT_EQ(marker->forward(torch::zeros({5, 27})).sizes(), (std::vector<int64_t>{5, 27}));
  EXPECT_EQ(joint->forward(torch::zeros({3, 27})).sizes(), (std::vector<int64_t>{3, 26}));
  ASSERT_EQ(marker->layers().size(), 4u);
  EXPECT_EQ(marker->layers()[1]->weight.sizes(), (std::vector<int64_t>{150, 200}));
  int64_t n = 0;
  for (const auto& p : joint->parameters()) n += p.numel();
  EXPECT_EQ(n, make_net_spec(ModelRole::kJoint, o, 9, 26).num_parameters());
}

// mlp is a kind like the others: every kind's spec comes from the options through its registry
// row, its module converts to that kind's MarkerNet alternative, and counts its own weights.
TEST(TorchNet, EveryKindMakesItsModuleAndItsMarkerNet) {
  for (size_t i = 0; i < std::variant_size_v<runtime::MarkerNet>; ++i) {
    const runtime::NetKind kind = runtime::NetKind(i);
    SCOPED_TRACE(to_string(kind));
    TrainOptions o;
    o.marker.kind = kind;
    o.marker.hidden = {6, 5};
    o.marker.dropout = {0.0, 0.0};
    if (kind != runtime::NetKind::kMlp) o.marker.head = {7};
    o.marker.head_sees_inputs = kind == runtime::NetKind::kGru;
    const NetSpec spec = make_net_spec(ModelRole::kMarker, o, 4, 0);
    EXPECT_EQ(spec.kind(), kind);
    EXPECT_EQ(spec.inputs, kind == runtime::NetKind::kMlp ? 12 : 20);  // mask and time for a stateful kind
    const std::shared_ptr<NetModuleImpl> net = make_net_module(spec, make_cpu_generator(1));
    int64_t n = 0;
    for (const auto& p : net->parameters()) n += p.numel();
    EXPECT_EQ(n, spec.num_parameters());
    const runtime::MarkerNet weights = net->to_runtime();
    EXPECT_EQ(runtime::kind_of(weights), kind);
    EXPECT_EQ(std::visit([](const auto& w) { return w.inputs(); }, weights), spec.inputs);
    EXPECT_EQ(std::visit([](const auto& w) { return w.outputs(); }, weights), 12);
  }
  TrainOptions o;
  o.marker.kind = runtime::NetKind::kGru;
  o.marker.hidden = {6};
  o.marker.dropout = {0.0};
  o.marker.head = {7};
  o.marker.head_sees_inputs = true;
  EXPECT_EQ(make_net_spec(ModelRole::kMarker, o, 4, 0).describe(), "gru 20-6+in-7-12");
  EXPECT_EQ(std::get<GruSpec>(make_net_spec(ModelRole::kMarker, o, 4, 0).arch).head,
            (std::vector<int>{7}));
  // The joint predictor is an mlp whatever the marker net's kind.
  EXPECT_EQ(make_net_spec(ModelRole::kJoint, o, 4, 3).kind(), runtime::NetKind::kMlp);
}

TEST(TorchNet, SameSeedSameWeightsAndGlorotInit) {
  MlpNet a(small_spec(), make_cpu_generator(7)), b(small_spec(), make_cpu_generator(7)),
      c(small_spec(), make_cpu_generator(8));
  EXPECT_TRUE(torch::equal(a->layers()[0]->weight, b->layers()[0]->weight));
  EXPECT_FALSE(torch::equal(a->layers()[0]->weight, c->layers()[0]->weight));
  const double limit = std::sqrt(6.0 / (6 + 10));
  EXPECT_LE(a->layers()[0]->weight.abs().max().item<double>(), limit);
  EXPECT_EQ(a->layers()[0]->bias.abs().sum().item<double>(), 0.0);
}

TEST(TorchNet, DropoutOnlyInTrainingWithAGenerator) {
  MlpNet net(small_spec(), make_cpu_generator(1));
  const torch::Tensor x = torch::ones({64, 6});
  at::Generator g1 = make_cpu_generator(3), g2 = make_cpu_generator(3);
  net->train();
  const torch::Tensor a = net->forward(x, &g1), b = net->forward(x, &g2);
  EXPECT_TRUE(torch::equal(a, b));  // same generator state, same masks
  const torch::Tensor c = net->forward(x, &g1);
  EXPECT_FALSE(torch::equal(a, c));
  net->eval();
  EXPECT_TRUE(torch::equal(net->forward(x, &g1), net->forward(x)));
  // Rows are identical without dropout.
  const torch::Tensor e = net->forward(x);
  EXPECT_TRUE(torch::allclose(e[0], e[63]));
}

TEST(TorchNet, RuntimeMlpGivesTheSameOutputs) {
  MlpNet net(small_spec(), make_cpu_generator(2));
  net->eval();
  const runtime::Mlp mlp = to_runtime_mlp(*net);
  EXPECT_EQ(mlp.describe(), "6-10-8-4");
  EXPECT_EQ(mlp.layers.back().activation, runtime::Activation::kLinear);
  EXPECT_EQ(mlp.layers.front().activation, runtime::Activation::kRelu);
  const torch::Tensor x = torch::randn({1, 6}, make_cpu_generator(5));
  const torch::Tensor y = net->forward(x).contiguous();
  Eigen::VectorXf in = Eigen::Map<const Eigen::VectorXf>(x.data_ptr<float>(), 6);
  const Eigen::VectorXf out = runtime::mlp_forward(mlp, runtime::Normalization{}, in);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(out[i], y[0][i].item<float>(), 1e-5);
}

}  // namespace
}  // namespace fingertrack::learn
