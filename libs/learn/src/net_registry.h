#pragma once
// The network kinds of learn: one row per NetKind (net_registry.cpp), built from the functions
// each kind's learn/src/net_<kind>.cpp defines. A new kind is its file and a row there.
#include "fingertrack/learn/torch_net.h"

namespace fingertrack::detail {

struct LearnNetKind {
  NetKind kind;
  // The sequence module of the spec; nullptr for the stateless kMlp (MlpNetImpl).
  std::shared_ptr<SequenceNetImpl> (*make)(const NetSpec& spec, at::Generator init);
  // Weights and biases of the spec's network (NetSpec::num_parameters).
  int64_t (*parameters)(const NetSpec& spec);
};
// The row of `kind` (an internal error if it has none).
const LearnNetKind& learn_net_kind(NetKind kind);

}  // namespace fingertrack::detail
