#pragma once
// The network kinds of learn: one row per NetKind (net_registry.cpp), each defined in the kind's
// learn/src/net_<kind>.cpp. Everything kind-specific in training goes through a row: the spec
// from the options, the module, its parameter count and name, the checkpoint keys of its
// hyperparameters and the training task. A new kind is its file and a row there.
#include "train_internal.h"

namespace fingertrack::learn::detail {

struct LearnNetOps {
  runtime::NetKind kind;
  // The kind's own hyperparameters (its KindSpec alternative) from the marker options.
  KindSpec (*spec_of)(const MarkerPredictorOptions& options);
  // The torch module of the spec (its weights drawn from `init`).
  std::shared_ptr<NetModuleImpl> (*make)(const NetSpec& spec, at::Generator init);
  // Weights and biases of the spec's network (NetSpec::num_parameters).
  int64_t (*parameters)(const NetSpec& spec);
  // NetSpec::describe: "27-200-150-200-27", "gru 45-128+in-200-27".
  std::string (*describe)(const NetSpec& spec);
  // The kind's hyperparameters in a checkpoint, beside the keys every kind shares; a key an
  // older checkpoint lacks keeps the spec's default.
  void (*save_spec)(const NetSpec& spec, torch::serialize::OutputArchive& archive);
  void (*load_spec)(torch::serialize::InputArchive& archive, NetSpec* spec);
  // The training task: per-frame samples (mlp, also the joint predictor) or windows of
  // consecutive frames (the stateful kinds).
  std::unique_ptr<TrainTask> (*make_task)(ModelRole model, const TrainingSet& dataset,
                                          const TrainOptions& options, const NetSpec& spec,
                                          uint64_t init_seed);
};
// The row of `kind` (an internal error if it has none).
const LearnNetOps& learn_net_ops(runtime::NetKind kind);

// Helpers the rows share (net_registry.cpp): a list of ints as a checkpoint value and back.
c10::IValue int_list_value(const std::vector<int>& v);
std::vector<int> int_list_of(const c10::IValue& v);

}  // namespace fingertrack::learn::detail
