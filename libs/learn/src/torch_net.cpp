#include "fingertrack/learn/torch_net.h"

#include <ATen/CPUGeneratorImpl.h>

#include <cmath>

#include "fingertrack/core/error.h"

namespace fingertrack::learn {

at::Generator make_cpu_generator(uint64_t seed) {
  return at::make_generator<at::CPUGeneratorImpl>(seed);
}

MlpNetImpl::MlpNetImpl(const NetSpec& spec, at::Generator init_generator) : NetModuleImpl(spec) {
  FT_ASSERT(spec.inputs > 0 && spec.outputs > 0, "empty network spec ", spec.describe());
  FT_ASSERT(spec.dropout.size() == spec.hidden.size(), "one dropout rate per hidden layer");
  std::vector<int> widths = spec.hidden;
  widths.push_back(spec.outputs);
  layers_ = make_dense_layers(*this, spec.inputs, widths, init_generator);
}

std::vector<torch::nn::Linear> make_dense_layers(torch::nn::Module& module, int inputs,
                                                 const std::vector<int>& widths,
                                                 at::Generator& init) {
  torch::NoGradGuard no_grad;
  std::vector<torch::nn::Linear> layers;
  int prev = inputs;
  for (size_t i = 0; i < widths.size(); ++i) {
    auto layer = module.register_module(
        "fc" + std::to_string(i), torch::nn::Linear(torch::nn::LinearOptions(prev, widths[i])));
    const double limit = std::sqrt(6.0 / double(prev + widths[i]));
    layer->weight.uniform_(-limit, limit, init);
    layer->bias.zero_();
    layers.push_back(layer);
    prev = widths[i];
  }
  return layers;
}

torch::Tensor MlpNetImpl::forward(const torch::Tensor& x, at::Generator* dropout_generator) {
  torch::Tensor h = x;
  const size_t n_hidden = spec_.hidden.size();
  for (size_t i = 0; i < layers_.size(); ++i) {
    h = layers_[i]->forward(h);
    if (i == n_hidden) break;  // linear output
    if (spec_.activation == runtime::Activation::kRelu) h = torch::relu(h);
    const double p = spec_.dropout[i];
    if (p > 0.0 && is_training() && dropout_generator) {
      const torch::Tensor keep = torch::empty_like(h).bernoulli_(1.0 - p, *dropout_generator);
      h = h * keep * float(1.0 / (1.0 - p));
    }
  }
  return h;
}

runtime::DenseLayer to_runtime_dense(const torch::nn::Linear& layer, runtime::Activation activation) {
  const torch::Tensor W = layer->weight.detach().to(torch::kFloat).contiguous();
  const torch::Tensor b = layer->bias.detach().to(torch::kFloat).contiguous();
  runtime::DenseLayer d;
  const int rows = int(W.size(0)), cols = int(W.size(1));
  // torch is row-major [out, in]; Eigen's default is column-major.
  d.W = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      W.data_ptr<float>(), rows, cols);
  d.b = Eigen::Map<const Eigen::VectorXf>(b.data_ptr<float>(), rows);
  d.activation = activation;
  return d;
}

runtime::Mlp to_runtime_mlp(const MlpNetImpl& net) {
  runtime::Mlp mlp;
  const auto& layers = net.layers();
  for (size_t i = 0; i < layers.size(); ++i)
    mlp.layers.push_back(to_runtime_dense(
        layers[i], i + 1 == layers.size() ? runtime::Activation::kLinear : net.spec().activation));
  return mlp;
}

runtime::MarkerNet MlpNetImpl::to_runtime() const { return to_runtime_mlp(*this); }

}  // namespace fingertrack::learn
