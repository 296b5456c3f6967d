// The GRU marker predictor: GRU layers (one torch::nn::GRU each, so their sizes may differ),
// dropout on each layer's output in training, then dense head layers and a linear output,
// applied to every frame's hidden state.
#include <ATen/CPUGeneratorImpl.h>

#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/learn/torch_net.h"
#include "net_registry.h"

namespace fingertrack::learn::detail {

namespace {

const GruSpec& gru_spec(const NetSpec& spec) { return std::get<GruSpec>(spec.arch); }

class GruSequenceNet : public SequenceNetImpl {
 public:
  GruSequenceNet(const NetSpec& spec, at::Generator init)
      : SequenceNetImpl(spec), own_(gru_spec(spec)) {
    FT_ASSERT(spec.inputs > 0 && spec.outputs > 0 && !spec.hidden.empty(), "empty GRU spec ",
              spec.describe());
    FT_ASSERT(spec.dropout.size() == spec.hidden.size(), "one dropout rate per GRU layer");
    torch::NoGradGuard no_grad;
    int prev = spec.inputs;
    for (size_t i = 0; i < spec.hidden.size(); ++i) {
      const int H = spec.hidden[i];
      auto gru = register_module("gru" + std::to_string(i),
                                 torch::nn::GRU(torch::nn::GRUOptions(prev, H).batch_first(true)));
      // torch's default, U(-1/sqrt(H), 1/sqrt(H)) on every weight and bias, from our generator.
      const double k = 1.0 / std::sqrt(double(H));
      for (auto& p : gru->parameters()) p.uniform_(-k, k, init);
      grus_.push_back(gru);
      state_size_ += H;
      prev = H;
    }
    if (own_.head_sees_inputs) prev += spec.inputs;  // [last state ; inputs]
    std::vector<int> widths = own_.head;
    widths.push_back(spec.outputs);
    head_ = make_dense_layers(*this, int(prev), widths, init);
  }

  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x, const torch::Tensor& state,
                                                  at::Generator* dropout) override {
    FT_ASSERT(x.dim() == 3 && x.size(2) == spec_.inputs, "GRU input of shape ", x.sizes());
    FT_ASSERT(state.dim() == 2 && state.size(1) == state_size_, "GRU state of shape ",
              state.sizes());
    torch::Tensor h = x;
    std::vector<torch::Tensor> out_states;
    int64_t offset = 0;
    for (size_t i = 0; i < grus_.size(); ++i) {
      const int64_t H = spec_.hidden[i];
      const torch::Tensor h0 = state.narrow(1, offset, H).unsqueeze(0).contiguous();
      auto [y, hn] = grus_[i]->forward(h, h0);
      out_states.push_back(hn.squeeze(0));
      h = apply_dropout(y, spec_.dropout[i], dropout);
      offset += H;
    }
    if (own_.head_sees_inputs) h = torch::cat({h, x}, 2);
    for (size_t i = 0; i < head_.size(); ++i) {
      h = head_[i]->forward(h);
      if (i + 1 < head_.size() && spec_.activation == runtime::Activation::kRelu) h = torch::relu(h);
    }
    return {h, torch::cat(out_states, 1)};
  }

  int state_size() const override { return state_size_; }

  runtime::MarkerNet to_runtime() const override {
    runtime::GruNet net;
    for (size_t i = 0; i < grus_.size(); ++i) {
      auto get = [&](const char* name) {
        return grus_[i]->named_parameters()[name].detach().to(torch::kFloat).contiguous();
      };
      using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
      auto matrix = [](const torch::Tensor& t) {
        return Eigen::MatrixXf(Eigen::Map<const RowMajor>(t.data_ptr<float>(), t.size(0), t.size(1)));
      };
      auto vector = [](const torch::Tensor& t) {
        return Eigen::VectorXf(Eigen::Map<const Eigen::VectorXf>(t.data_ptr<float>(), t.numel()));
      };
      runtime::GruLayer layer;
      layer.W_ih = matrix(get("weight_ih_l0"));
      layer.W_hh = matrix(get("weight_hh_l0"));
      layer.b_ih = vector(get("bias_ih_l0"));
      layer.b_hh = vector(get("bias_hh_l0"));
      net.layers.push_back(std::move(layer));
    }
    for (size_t i = 0; i < head_.size(); ++i)
      net.head.layers.push_back(to_runtime_dense(
          head_[i], i + 1 == head_.size() ? runtime::Activation::kLinear : spec_.activation));
    net.head_sees_inputs = own_.head_sees_inputs;
    return net;
  }

 private:
  torch::Tensor apply_dropout(const torch::Tensor& h, double p, at::Generator* g) const {
    if (!(p > 0.0) || !is_training() || !g) return h;
    const torch::Tensor keep = torch::empty_like(h).bernoulli_(1.0 - p, *g);
    return h * keep * float(1.0 / (1.0 - p));
  }

  GruSpec own_;
  std::vector<torch::nn::GRU> grus_;
  std::vector<torch::nn::Linear> head_;
  int state_size_ = 0;
};

KindSpec spec_of(const MarkerPredictorOptions& o) { return GruSpec{o.head, o.head_sees_inputs}; }

std::shared_ptr<NetModuleImpl> make(const NetSpec& spec, at::Generator init) {
  return std::make_shared<GruSequenceNet>(spec, std::move(init));
}

int64_t parameters(const NetSpec& spec) {
  // A GRU layer: 3 gates, input and recurrent weights, two biases each.
  int64_t n = 0, prev = spec.inputs;
  for (int h : spec.hidden) {
    n += 3 * int64_t(h) * (prev + h + 2);
    prev = h;
  }
  if (gru_spec(spec).head_sees_inputs) prev += spec.inputs;
  return n + dense_parameters(int(prev), gru_spec(spec).head, spec.outputs);
}

std::string describe(const NetSpec& spec) {
  return describe_layers(spec, gru_spec(spec).head, gru_spec(spec).head_sees_inputs);
}

void save_spec(const NetSpec& spec, torch::serialize::OutputArchive& a) {
  a.write("head", int_list_value(gru_spec(spec).head));
  a.write("head_sees_inputs", c10::IValue(gru_spec(spec).head_sees_inputs));
}

void load_spec(torch::serialize::InputArchive& a, NetSpec* spec) {
  GruSpec g;
  c10::IValue v;
  if (a.try_read("head", v)) g.head = int_list_of(v);
  if (a.try_read("head_sees_inputs", v)) g.head_sees_inputs = v.toBool();
  spec->arch = g;
}

}  // namespace

const LearnNetOps& gru_learn_ops() {
  static const LearnNetOps k{runtime::NetKind::kGru, spec_of, make, parameters, describe,
                              save_spec, load_spec, make_sequence_task};
  return k;
}

}  // namespace fingertrack::learn::detail
