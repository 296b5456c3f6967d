// The per-frame marker predictor (reference behaviour; also the joint predictor's network):
// MlpNetImpl (torch_net.h) trained on independent frames (make_frame_task, trainer.cpp).
#include "net_registry.h"

namespace fingertrack::learn::detail {

namespace {

KindSpec spec_of(const MarkerPredictorOptions&) { return MlpSpec{}; }

std::shared_ptr<NetModuleImpl> make(const NetSpec& spec, at::Generator init) {
  return std::make_shared<MlpNetImpl>(spec, std::move(init));
}

// Dense layers inputs -> hidden -> outputs.
int64_t parameters(const NetSpec& spec) {
  return dense_parameters(spec.inputs, spec.hidden, spec.outputs);
}

std::string describe(const NetSpec& spec) { return describe_layers(spec, {}, false); }

// No hyperparameters of its own.
void save_spec(const NetSpec&, torch::serialize::OutputArchive&) {}
void load_spec(torch::serialize::InputArchive&, NetSpec*) {}

}  // namespace

const LearnNetOps& mlp_learn_ops() {
  static const LearnNetOps k{runtime::NetKind::kMlp, spec_of, make, parameters, describe,
                              save_spec, load_spec, make_frame_task};
  return k;
}

}  // namespace fingertrack::learn::detail
