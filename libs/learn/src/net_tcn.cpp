// The temporal convolution marker predictor: causal dilated conv1d layers (layer i: kernel
// kTcnKernel, dilation 2^i, the spec's activation, dropout on its output in training), then
// dense head layers and a linear output on every frame. The state is each layer's last
// (kernel - 1) * dilation input frames, oldest first (the runtime's TcnNet layout): a window
// is convolved after them, so a zero state is the zero left padding of a causal convolution.
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/learn/torch_net.h"
#include "net_registry.h"

namespace fingertrack::learn::detail {

namespace {

class TcnSequenceNet : public SequenceNetImpl {
 public:
  TcnSequenceNet(const NetSpec& spec, at::Generator init) : SequenceNetImpl(spec) {
    FT_ASSERT(spec.inputs > 0 && spec.outputs > 0 && !spec.hidden.empty(), "empty TCN spec ",
              spec.describe());
    FT_ASSERT(spec.dropout.size() == spec.hidden.size(), "one dropout rate per conv layer");
    FT_ASSERT(spec.hidden.size() <= 12, "TCN of ", spec.hidden.size(), " layers (dilation 2^i)");
    torch::NoGradGuard no_grad;
    int prev = spec.inputs;
    for (size_t i = 0; i < spec.hidden.size(); ++i) {
      const int C = spec.hidden[i], d = 1 << i;
      auto conv = register_module(
          "conv" + std::to_string(i),
          torch::nn::Conv1d(torch::nn::Conv1dOptions(prev, C, kTcnKernel).dilation(d)));
      // torch's default, U(-1/sqrt(fan_in), 1/sqrt(fan_in)) on weight and bias, from our generator.
      const double k = 1.0 / std::sqrt(double(prev * kTcnKernel));
      for (auto& p : conv->parameters()) p.uniform_(-k, k, init);
      convs_.push_back(conv);
      dilation_.push_back(d);
      history_.push_back((kTcnKernel - 1) * d);
      state_size_ += history_.back() * prev;
      prev = C;
    }
    std::vector<int> widths = std::get<TcnSpec>(spec.arch).head;
    widths.push_back(spec.outputs);
    head_ = make_dense_layers(*this, int(prev), widths, init);
  }

  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x, const torch::Tensor& state,
                                                  at::Generator* dropout) override {
    FT_ASSERT(x.dim() == 3 && x.size(2) == spec_.inputs, "TCN input of shape ", x.sizes());
    FT_ASSERT(state.dim() == 2 && state.size(1) == state_size_ && state.size(0) == x.size(0),
              "TCN state of shape ", state.sizes());
    const int64_t B = x.size(0), T = x.size(1);
    torch::Tensor h = x;  // [B, T, C]
    std::vector<torch::Tensor> out_states;
    int64_t offset = 0;
    for (size_t i = 0; i < convs_.size(); ++i) {
      const int64_t P = history_[i], C = h.size(2);
      const torch::Tensor past = state.narrow(1, offset, P * C).reshape({B, P, C});
      const torch::Tensor padded = torch::cat({past, h}, 1);  // [B, P + T, C]
      out_states.push_back(padded.narrow(1, T, P).reshape({B, P * C}));
      h = convs_[i]->forward(padded.transpose(1, 2)).transpose(1, 2);  // [B, T, out]
      if (spec_.activation == runtime::Activation::kRelu) h = torch::relu(h);
      h = apply_dropout(h, spec_.dropout[i], dropout);
      offset += P * C;
    }
    for (size_t i = 0; i < head_.size(); ++i) {
      h = head_[i]->forward(h);
      if (i + 1 < head_.size() && spec_.activation == runtime::Activation::kRelu) h = torch::relu(h);
    }
    return {h, torch::cat(out_states, 1)};
  }

  int state_size() const override { return int(state_size_); }

  runtime::MarkerNet to_runtime() const override {
    using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    runtime::TcnNet net;
    for (size_t i = 0; i < convs_.size(); ++i) {
      // [out, in, k] -> [out, k, in]: the taps side by side, oldest first.
      const torch::Tensor w = convs_[i]->weight.detach().to(torch::kFloat);
      const torch::Tensor W = w.permute({0, 2, 1}).reshape({w.size(0), w.size(1) * w.size(2)}).contiguous();
      const torch::Tensor bias = convs_[i]->bias.detach().to(torch::kFloat).contiguous();
      runtime::TcnLayer layer;
      layer.W = Eigen::Map<const RowMajor>(W.data_ptr<float>(), W.size(0), W.size(1));
      layer.b = Eigen::Map<const Eigen::VectorXf>(bias.data_ptr<float>(), bias.numel());
      layer.kernel = int(w.size(2));
      layer.dilation = dilation_[i];
      layer.activation = spec_.activation;
      net.layers.push_back(std::move(layer));
    }
    for (size_t i = 0; i < head_.size(); ++i)
      net.head.layers.push_back(to_runtime_dense(
          head_[i], i + 1 == head_.size() ? runtime::Activation::kLinear : spec_.activation));
    return net;
  }

 private:
  torch::Tensor apply_dropout(const torch::Tensor& h, double p, at::Generator* g) const {
    if (!(p > 0.0) || !is_training() || !g) return h;
    const torch::Tensor keep = torch::empty_like(h).bernoulli_(1.0 - p, *g);
    return h * keep * float(1.0 / (1.0 - p));
  }

  std::vector<torch::nn::Conv1d> convs_;
  std::vector<int> dilation_;
  std::vector<int64_t> history_;
  std::vector<torch::nn::Linear> head_;
  int64_t state_size_ = 0;
};

KindSpec spec_of(const MarkerPredictorOptions& o) { return TcnSpec{o.head}; }

std::shared_ptr<NetModuleImpl> make(const NetSpec& spec, at::Generator init) {
  return std::make_shared<TcnSequenceNet>(spec, std::move(init));
}

int64_t parameters(const NetSpec& spec) {
  // A conv layer: one weight per tap and input, one bias per channel.
  int64_t n = 0, prev = spec.inputs;
  for (int h : spec.hidden) {
    n += (kTcnKernel * prev + 1) * h;
    prev = h;
  }
  return n + dense_parameters(int(prev), std::get<TcnSpec>(spec.arch).head, spec.outputs);
}

std::string describe(const NetSpec& spec) {
  return describe_layers(spec, std::get<TcnSpec>(spec.arch).head, false);
}

void save_spec(const NetSpec& spec, torch::serialize::OutputArchive& a) {
  a.write("head", int_list_value(std::get<TcnSpec>(spec.arch).head));
}

void load_spec(torch::serialize::InputArchive& a, NetSpec* spec) {
  TcnSpec t;
  c10::IValue v;
  if (a.try_read("head", v)) t.head = int_list_of(v);
  spec->arch = t;
}

}  // namespace

const LearnNetOps& tcn_learn_ops() {
  static const LearnNetOps k{runtime::NetKind::kTcn, spec_of, make, parameters, describe,
                              save_spec, load_spec, make_sequence_task};
  return k;
}

}  // namespace fingertrack::learn::detail
