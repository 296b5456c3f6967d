#pragma once
// The torch module of a NetSpec and its conversion to the runtime's Eigen Mlp. Includes
// torch: only learn's sources, tests and benchmarks include it.
#include <torch/torch.h>

#include "fingertrack/learn/model_spec.h"
#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack {

// Dense layers with the spec's activation, dropout after each hidden layer's activation
// and a linear output. Weights are drawn from an explicit generator (Glorot uniform, zero
// biases: Keras' defaults, as the reference), and dropout masks from another one, so a run
// never touches torch's global generator: same seed, same weights, and a resumed run can
// restore every random state.
class MlpNetImpl : public torch::nn::Module {
 public:
  MlpNetImpl(const NetSpec& spec, at::Generator init_generator);
  // Dropout is active in training mode when `dropout_generator` is given.
  torch::Tensor forward(const torch::Tensor& x, at::Generator* dropout_generator = nullptr);
  const NetSpec& spec() const { return spec_; }
  const std::vector<torch::nn::Linear>& layers() const { return layers_; }

 private:
  NetSpec spec_;
  std::vector<torch::nn::Linear> layers_;
};
TORCH_MODULE(MlpNet);

// Weights to the runtime's representation (W out x in, activation per layer).
Mlp to_runtime_mlp(const MlpNetImpl& net);
DenseLayer to_runtime_dense(const torch::nn::Linear& layer, Activation activation);

// A causal sequence network (the recurrent marker predictor's interface, used by the
// sequence trainer). A new kind is one learn/src/net_<kind>.cpp with its module and parameter
// count, plus a row in net_registry.cpp, and its runtime counterpart.
class SequenceNetImpl : public torch::nn::Module {
 public:
  ~SequenceNetImpl() override = default;
  // x [B, T, inputs] normalized, state [B, state_size()] (zeros: a fresh start) ->
  // (y [B, T, outputs] normalized, state after the last frame). Dropout is active in training
  // mode when `dropout_generator` is given.
  virtual std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x,
                                                          const torch::Tensor& state,
                                                          at::Generator* dropout_generator) = 0;
  virtual int state_size() const = 0;
  // The weights in the runtime's form: sets bundle->marker_kind and that kind's net.
  virtual void to_runtime(ModelBundle* bundle) const = 0;
  const NetSpec& spec() const { return spec_; }

 protected:
  explicit SequenceNetImpl(NetSpec spec) : spec_(std::move(spec)) {}
  NetSpec spec_;
};
// The module of spec.kind (not kMlp); weights drawn from `init_generator`.
std::shared_ptr<SequenceNetImpl> make_sequence_net(const NetSpec& spec, at::Generator init_generator);
// A CPU generator with `seed`.
at::Generator make_cpu_generator(uint64_t seed);

}  // namespace fingertrack
