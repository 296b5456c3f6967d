#pragma once
// The torch module of a NetSpec and its conversion to the runtime's Eigen Mlp. Includes
// torch: only learn's sources, tests and benchmarks include it.
#include <torch/torch.h>

#include "fingertrack/learn/model_spec.h"
#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::learn {

// The torch module of any kind (learn's side of MarkerNet): its spec, and its weights in the
// runtime's form. The registry (learn/src/net_registry.cpp) makes the module of a spec's kind.
class NetModuleImpl : public torch::nn::Module {
 public:
  ~NetModuleImpl() override = default;
  const NetSpec& spec() const { return spec_; }
  // The weights as the runtime's MarkerNet alternative of spec().kind() (an Mlp for the
  // joint predictor).
  virtual runtime::MarkerNet to_runtime() const = 0;

 protected:
  explicit NetModuleImpl(NetSpec spec) : spec_(std::move(spec)) {}
  NetSpec spec_;
};
// The module of spec.kind(); weights drawn from `init_generator`.
std::shared_ptr<NetModuleImpl> make_net_module(const NetSpec& spec, at::Generator init_generator);

// Dense layers with the spec's activation, dropout after each hidden layer's activation
// and a linear output. Weights are drawn from an explicit generator (Glorot uniform, zero
// biases: Keras' defaults, as the reference), and dropout masks from another one, so a run
// never touches torch's global generator: same seed, same weights, and a resumed run can
// restore every random state.
class MlpNetImpl : public NetModuleImpl {
 public:
  MlpNetImpl(const NetSpec& spec, at::Generator init_generator);
  // Dropout is active in training mode when `dropout_generator` is given.
  torch::Tensor forward(const torch::Tensor& x, at::Generator* dropout_generator = nullptr);
  const std::vector<torch::nn::Linear>& layers() const { return layers_; }
  runtime::MarkerNet to_runtime() const override;

 private:
  std::vector<torch::nn::Linear> layers_;
};
TORCH_MODULE(MlpNet);

// Linear layers inputs -> widths[0] -> widths[1] ... registered on `module` as "fc0", "fc1",
// ...: Glorot-uniform weights drawn from `init` in that order, zero biases (Keras' defaults,
// as the reference). The dense part of every network kind.
std::vector<torch::nn::Linear> make_dense_layers(torch::nn::Module& module, int inputs,
                                                 const std::vector<int>& widths,
                                                 at::Generator& init);

// Weights to the runtime's representation (W out x in, activation per layer).
runtime::Mlp to_runtime_mlp(const MlpNetImpl& net);
runtime::DenseLayer to_runtime_dense(const torch::nn::Linear& layer, runtime::Activation activation);

// A causal sequence network (the stateful marker predictors' interface, used by the
// sequence trainer). A new kind is one learn/src/net_<kind>.cpp with its module, spec and
// parameter count, plus a row in net_registry.cpp, and its runtime counterpart.
class SequenceNetImpl : public NetModuleImpl {
 public:
  ~SequenceNetImpl() override = default;
  // x [B, T, inputs] normalized, state [B, state_size()] (zeros: a fresh start) ->
  // (y [B, T, outputs] normalized, state after the last frame). Dropout is active in training
  // mode when `dropout_generator` is given.
  virtual std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x,
                                                          const torch::Tensor& state,
                                                          at::Generator* dropout_generator) = 0;
  virtual int state_size() const = 0;

 protected:
  explicit SequenceNetImpl(NetSpec spec) : NetModuleImpl(std::move(spec)) {}
};
// The module of a stateful spec.kind() (make_net_module); weights drawn from `init_generator`.
std::shared_ptr<SequenceNetImpl> make_sequence_net(const NetSpec& spec, at::Generator init_generator);
// A CPU generator with `seed`.
at::Generator make_cpu_generator(uint64_t seed);

}  // namespace fingertrack::learn
