// The recurrent marker predictor in learn: the torch GRU against the runtime's step, and the
// training loop over sequences (learning, determinism, resume, checkpoints).
#include <gtest/gtest.h>

#include "fingertrack/learn/torch_net.h"
#include "fingertrack/learn/trainer.h"
#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::error_of;
using testing::TempDir;

const TrainingSet& dataset() {
  static TempDir* dir = new TempDir();
  static const TrainingSet ds = [] {
    testing::write_small_dataset(dir->path());
    DataOptions d;
    d.targets = TargetSource::kTruth;
    return load_training_set(dir->path(), d);
  }();
  return ds;
}

TrainOptions gru_options() {
  TrainOptions o = testing::tiny_options();
  o.marker.kind = runtime::NetKind::kGru;
  o.marker.hidden = {16};
  o.marker.dropout = {0.0};
  o.marker.sequence.length = 16;
  o.marker.sequence.burn_in = 4;
  o.marker.sequence.windows_per_epoch = 64;
  o.marker.sequence.val_windows = 16;
  o.trainer.batch_size = 16;
  o.validate("test");
  return o;
}

bool same_weights(const runtime::GruNet& a, const runtime::GruNet& b) {
  if (a.layers.size() != b.layers.size() || a.head.layers.size() != b.head.layers.size())
    return false;
  for (size_t i = 0; i < a.layers.size(); ++i)
    if (a.layers[i].W_ih != b.layers[i].W_ih || a.layers[i].W_hh != b.layers[i].W_hh ||
        a.layers[i].b_ih != b.layers[i].b_ih || a.layers[i].b_hh != b.layers[i].b_hh)
      return false;
  for (size_t i = 0; i < a.head.layers.size(); ++i)
    if (a.head.layers[i].W != b.head.layers[i].W || a.head.layers[i].b != b.head.layers[i].b)
      return false;
  return true;
}

// The torch module over a whole sequence and the runtime's one-frame step on its exported
// weights give the same outputs and states (two GRU layers of different sizes, a dense head;
// with and without the head seeing the inputs).
TEST(SequenceNet, TorchGruMatchesTheRuntimeStepFrameByFrame) {
  for (bool sees : {false, true}) {
  SCOPED_TRACE(sees ? "head sees inputs" : "head sees the state");
  NetSpec spec;
  spec.arch = GruSpec{{5}, sees};
  spec.inputs = 10;
  spec.hidden = {8, 6};
  spec.dropout = {0.0, 0.0};
  spec.outputs = 4;
  auto net = make_sequence_net(spec, make_cpu_generator(3));
  ASSERT_EQ(net->state_size(), 14);
  int64_t n = 0;
  for (const auto& p : net->parameters()) n += p.numel();
  EXPECT_EQ(n, spec.num_parameters());
  net->eval();
  const int64_t T = 7;
  torch::manual_seed(0);
  const torch::Tensor x = torch::randn({1, T, spec.inputs});
  torch::Tensor y, state;
  {
    torch::NoGradGuard no_grad;
    std::tie(y, state) = net->forward(x, torch::zeros({1, 14}), nullptr);
  }
  runtime::ModelBundle b;
  b.marker_net = net->to_runtime();
  ASSERT_EQ(b.marker_kind(), runtime::NetKind::kGru);
  ASSERT_EQ(std::get<runtime::GruNet>(b.marker_net).state_size(), 14);
  ASSERT_EQ(std::get<runtime::GruNet>(b.marker_net).inputs(), 10);
  ASSERT_EQ(std::get<runtime::GruNet>(b.marker_net).outputs(), 4);
  ASSERT_EQ(std::get<runtime::GruNet>(b.marker_net).head_sees_inputs, sees);
  ASSERT_EQ(std::get<runtime::GruNet>(b.marker_net).head.inputs(), sees ? 6 + 10 : 6);
  std::vector<float> h(14, 0.0f), out(4), scratch(size_t(runtime::gru_scratch_size(std::get<runtime::GruNet>(b.marker_net))));
  const torch::Tensor xc = x.contiguous(), yc = y.contiguous();
  for (int64_t t = 0; t < T; ++t) {
    runtime::gru_step(std::get<runtime::GruNet>(b.marker_net), runtime::Normalization(), xc.data_ptr<float>() + t * spec.inputs, h.data(),
             out.data(), h.data(), scratch.data());
    for (int k = 0; k < 4; ++k)
      EXPECT_NEAR(out[size_t(k)], yc.data_ptr<float>()[t * 4 + k], 1e-5) << "frame " << t;
  }
  const torch::Tensor sc = state.contiguous();
  for (int k = 0; k < 14; ++k) EXPECT_NEAR(h[size_t(k)], sc.data_ptr<float>()[k], 1e-5) << k;
  }
}

// The kind's own hyperparameters (GruSpec) go into the checkpoint through its registry row
// and come back: spec, weights and the exported net agree.
TEST(SequenceTrainer, CheckpointKeepsTheKindsOwnHyperparameters) {
  TrainOptions o = gru_options();
  o.marker.head = {5};
  o.marker.head_sees_inputs = true;
  o.trainer.max_epochs = 1;
  TempDir dir;
  train_model(ModelRole::kMarker, dataset(), o, dir.path(), false);
  const ModelCheckpoint c = read_model_checkpoint(dir.file("best.pt"));
  const GruSpec& g = std::get<GruSpec>(c.spec.arch);
  EXPECT_EQ(g.head, (std::vector<int>{5}));
  EXPECT_TRUE(g.head_sees_inputs);
  EXPECT_EQ(c.spec.describe(), make_net_spec(ModelRole::kMarker, o, dataset().num_markers(), 0).describe());
  EXPECT_NE(c.spec.describe().find("-16+in-5-"), std::string::npos) << c.spec.describe();
  const runtime::GruNet& net = std::get<runtime::GruNet>(c.net);
  EXPECT_TRUE(net.head_sees_inputs);
  EXPECT_EQ(net.head.inputs(), 16 + 5 * dataset().num_markers());
}

TEST(SequenceTrainer, LearnsIsDeterministicAndResumesToTheSameWeights) {
  TrainOptions o = gru_options();
  o.trainer.max_epochs = 6;
  o.trainer.lr = 3e-3;
  o.marker.sequence.windows_per_epoch = 128;
  TempDir full, again, split;
  const ModelTrainSummary a = train_model(ModelRole::kMarker, dataset(), o, full.path(), false);
  ASSERT_EQ(a.log.size(), 6u);
  EXPECT_EQ(a.architecture, "gru " + std::to_string(5 * dataset().num_markers()) + "-16-" +
                                std::to_string(3 * dataset().num_markers()));
  EXPECT_EQ(a.figures.what.rfind("hidden markers in ", 0), 0u) << a.figures.what;
  EXPECT_GT(a.figures.count, 0);
  // It learns: the validation loss falls from the first epoch to the best one (48 steps).
  EXPECT_LT(a.best_val_loss, 0.9 * a.log.front().val_loss) << a.log.front().val_loss;
  const ModelCheckpoint c = read_model_checkpoint(full.file("best.pt"));
  EXPECT_EQ(c.spec.kind(), runtime::NetKind::kGru);
  EXPECT_EQ(std::get<runtime::GruNet>(c.net).state_size(), 16);
  EXPECT_TRUE(c.marker_options.marker_input_mask);
  EXPECT_TRUE(c.marker_options.time_since_seen_inputs);
  EXPECT_EQ(c.norm.input_mean.size(), 5 * dataset().num_markers());

  train_model(ModelRole::kMarker, dataset(), o, again.path(), false);
  EXPECT_TRUE(same_weights(std::get<runtime::GruNet>(c.net), std::get<runtime::GruNet>(read_model_checkpoint(again.file("best.pt")).net)));

  TrainHooks stop_after_2;
  stop_after_2.after_epoch = [](const EpochRecord& r) { return r.epoch < 2; };
  train_model(ModelRole::kMarker, dataset(), o, split.path(), false, stop_after_2);
  const ModelTrainSummary b = train_model(ModelRole::kMarker, dataset(), o, split.path(), true);
  EXPECT_TRUE(b.resumed);
  EXPECT_EQ(b.epochs, 6);
  EXPECT_TRUE(same_weights(std::get<runtime::GruNet>(read_model_checkpoint(full.file("last.pt")).net),
                           std::get<runtime::GruNet>(read_model_checkpoint(split.file("last.pt")).net)));
}

bool same_weights(const runtime::TcnNet& a, const runtime::TcnNet& b) {
  if (a.layers.size() != b.layers.size() || a.head.layers.size() != b.head.layers.size())
    return false;
  for (size_t i = 0; i < a.layers.size(); ++i)
    if (a.layers[i].W != b.layers[i].W || a.layers[i].b != b.layers[i].b ||
        a.layers[i].kernel != b.layers[i].kernel || a.layers[i].dilation != b.layers[i].dilation)
      return false;
  for (size_t i = 0; i < a.head.layers.size(); ++i)
    if (a.head.layers[i].W != b.head.layers[i].W || a.head.layers[i].b != b.head.layers[i].b)
      return false;
  return true;
}

// The torch TCN over a whole sequence (zero state = zero left padding) and the runtime's
// one-frame step on its exported weights give the same outputs and states, over more frames
// than the receptive field; and a window continued from a carried state equals the whole.
TEST(SequenceNet, TorchTcnMatchesTheRuntimeStepFrameByFrame) {
  NetSpec spec;
  spec.arch = TcnSpec{{5}};
  spec.inputs = 10;
  spec.hidden = {8, 6, 7};
  spec.dropout = {0.0, 0.0, 0.0};
  spec.outputs = 4;
  auto net = make_sequence_net(spec, make_cpu_generator(3));
  const int S = 10 + 2 * 8 + 4 * 6;
  ASSERT_EQ(net->state_size(), S);
  int64_t n = 0;
  for (const auto& p : net->parameters()) n += p.numel();
  EXPECT_EQ(n, spec.num_parameters());
  net->eval();
  const int64_t T = 13;
  torch::manual_seed(0);
  const torch::Tensor x = torch::randn({2, T, spec.inputs});
  torch::Tensor y, state, y1, s1, y2, s2;
  {
    torch::NoGradGuard no_grad;
    std::tie(y, state) = net->forward(x, torch::zeros({2, S}), nullptr);
    std::tie(y1, s1) = net->forward(x.narrow(1, 0, 5), torch::zeros({2, S}), nullptr);
    std::tie(y2, s2) = net->forward(x.narrow(1, 5, T - 5), s1, nullptr);
  }
  EXPECT_LT((torch::cat({y1, y2}, 1) - y).abs().max().item<float>(), 1e-5f);
  EXPECT_LT((s2 - state).abs().max().item<float>(), 1e-6f);
  runtime::ModelBundle b;
  b.marker_net = net->to_runtime();
  ASSERT_EQ(b.marker_kind(), runtime::NetKind::kTcn);
  const runtime::TcnNet& tcn = std::get<runtime::TcnNet>(b.marker_net);
  ASSERT_EQ(tcn.state_size(), S);
  ASSERT_EQ(tcn.receptive_field(), 8);
  ASSERT_EQ(tcn.inputs(), 10);
  ASSERT_EQ(tcn.outputs(), 4);
  EXPECT_EQ(tcn.layers[2].dilation, 4);
  EXPECT_EQ(tcn.layers[2].kernel, kTcnKernel);
  // Only the marker fields the step reads: the bundle's norm is identity.
  std::vector<float> h(size_t(S), 0.0f), out(4), scratch(size_t(runtime::marker_net_scratch_size(b)));
  const torch::Tensor xc = x.select(0, 1).contiguous(), yc = y.select(0, 1).contiguous();
  float worst = 0.0f;
  for (int64_t t = 0; t < T; ++t) {
    runtime::marker_net_step(b, xc.data_ptr<float>() + t * spec.inputs, h.data(), out.data(), h.data(),
                    scratch.data());
    for (int k = 0; k < 4; ++k)
      worst = std::max(worst, std::abs(out[size_t(k)] - yc.data_ptr<float>()[t * 4 + k]));
  }
  EXPECT_LT(worst, 1e-5f);
  const torch::Tensor sc = state.select(0, 1).contiguous();
  for (int k = 0; k < S; ++k) EXPECT_NEAR(h[size_t(k)], sc.data_ptr<float>()[k], 1e-5) << k;
}

TEST(SequenceTrainer, TcnLearnsIsDeterministicAndResumesToTheSameWeights) {
  TrainOptions o = gru_options();
  o.marker.kind = runtime::NetKind::kTcn;
  o.marker.hidden = {16, 16, 16};
  o.marker.dropout = {0.0, 0.0, 0.0};
  o.validate("test");
  o.trainer.max_epochs = 6;
  o.trainer.lr = 3e-3;
  o.marker.sequence.windows_per_epoch = 128;
  TempDir full, again, split;
  const ModelTrainSummary a = train_model(ModelRole::kMarker, dataset(), o, full.path(), false);
  ASSERT_EQ(a.log.size(), 6u);
  EXPECT_EQ(a.architecture, "tcn " + std::to_string(5 * dataset().num_markers()) + "-16-16-16-" +
                                std::to_string(3 * dataset().num_markers()));
  EXPECT_EQ(a.figures.what.rfind("hidden markers in ", 0), 0u) << a.figures.what;
  EXPECT_GT(a.figures.count, 0);
  EXPECT_LT(a.best_val_loss, 0.9 * a.log.front().val_loss) << a.log.front().val_loss;
  const ModelCheckpoint c = read_model_checkpoint(full.file("best.pt"));
  EXPECT_EQ(c.spec.kind(), runtime::NetKind::kTcn);
  EXPECT_EQ(std::get<runtime::TcnNet>(c.net).state_size(), 5 * dataset().num_markers() + 2 * 16 + 4 * 16);
  EXPECT_TRUE(c.marker_options.time_since_seen_inputs);

  train_model(ModelRole::kMarker, dataset(), o, again.path(), false);
  EXPECT_TRUE(same_weights(std::get<runtime::TcnNet>(c.net), std::get<runtime::TcnNet>(read_model_checkpoint(again.file("best.pt")).net)));

  TrainHooks stop_after_2;
  stop_after_2.after_epoch = [](const EpochRecord& r) { return r.epoch < 2; };
  train_model(ModelRole::kMarker, dataset(), o, split.path(), false, stop_after_2);
  const ModelTrainSummary b = train_model(ModelRole::kMarker, dataset(), o, split.path(), true);
  EXPECT_TRUE(b.resumed);
  EXPECT_EQ(b.epochs, 6);
  EXPECT_TRUE(same_weights(std::get<runtime::TcnNet>(read_model_checkpoint(full.file("last.pt")).net),
                           std::get<runtime::TcnNet>(read_model_checkpoint(split.file("last.pt")).net)));
}

TEST(SequenceTrainer, ConfigErrorsNameTheKey) {
  TrainOptions o = testing::tiny_options();
  o.marker.head = {8};
  EXPECT_NE(error_of([&] { o.validate("cfg"); }).find("marker.head"), std::string::npos);
  o = testing::tiny_options();
  o.marker.inputs.time_since_seen_inputs = true;
  EXPECT_NE(error_of([&] { o.validate("cfg"); }).find("marker.time_since_seen_inputs"),
            std::string::npos);
  o = gru_options();
  o.marker.sequence.burn_in = 16;
  EXPECT_NE(error_of([&] { o.validate("cfg"); }).find("marker.sequence.burn_in"), std::string::npos);
  o = gru_options();
  o.marker.sequence.temporal_weight = o.marker.sequence.per_frame_weight =
      o.marker.sequence.none_weight = 0.0;
  EXPECT_NE(error_of([&] { o.validate("cfg"); }).find("weights sum to 0"), std::string::npos);
  // The keys exist in the config table and round-trip.
  TrainOptions p = testing::tiny_options();
  set_train_option(&p, "marker.kind", "\"gru\"", "cli");
  set_train_option(&p, "marker.sequence.length", "32", "cli");
  EXPECT_EQ(p.marker.kind, runtime::NetKind::kGru);
  const TrainOptions q = parse_train_options(to_toml(p), "round trip");
  EXPECT_EQ(q.marker.kind, runtime::NetKind::kGru);
  EXPECT_EQ(q.marker.sequence.length, 32);
  set_train_option(&p, "marker.kind", "\"tcn\"", "cli");
  EXPECT_EQ(parse_train_options(to_toml(p), "round trip").marker.kind, runtime::NetKind::kTcn);
  o = gru_options();
  o.marker.kind = runtime::NetKind::kTcn;
  o.marker.hidden.assign(13, 8);
  o.marker.dropout.assign(13, 0.0);
  EXPECT_NE(error_of([&] { o.validate("cfg"); }).find("at most 12"), std::string::npos);
}

}  // namespace
}  // namespace fingertrack::learn
