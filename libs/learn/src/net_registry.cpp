// The registry of learn's network kinds: one row per kind.
#include "net_registry.h"

#include "fingertrack/core/error.h"

namespace fingertrack {

namespace detail {

// The rows' functions, each defined in its net_<kind>.cpp.
std::shared_ptr<SequenceNetImpl> make_gru_net(const NetSpec& spec, at::Generator init);
int64_t gru_parameters(const NetSpec& spec);
std::shared_ptr<SequenceNetImpl> make_tcn_net(const NetSpec& spec, at::Generator init);
int64_t tcn_parameters(const NetSpec& spec);

namespace {

// Dense layers inputs -> hidden -> outputs (MlpNetImpl).
int64_t mlp_parameters(const NetSpec& spec) {
  return dense_parameters(spec.inputs, spec.hidden, spec.outputs);
}

const LearnNetKind kRows[] = {
    {NetKind::kMlp, nullptr, mlp_parameters},
    {NetKind::kGru, make_gru_net, gru_parameters},
    {NetKind::kTcn, make_tcn_net, tcn_parameters},
};

}  // namespace

const LearnNetKind& learn_net_kind(NetKind kind) {
  for (const LearnNetKind& r : kRows)
    if (r.kind == kind) return r;
  FT_ASSERT(false, "network kind ", to_string(kind), " has no learn registry row");
  return kRows[0];
}

}  // namespace detail

std::shared_ptr<SequenceNetImpl> make_sequence_net(const NetSpec& spec, at::Generator init) {
  const detail::LearnNetKind& k = detail::learn_net_kind(spec.kind);
  FT_ASSERT(k.make != nullptr, "make_sequence_net: ", to_string(spec.kind),
            " is not a sequence kind");
  return k.make(spec, std::move(init));
}

// Here rather than in model_spec.cpp: each kind counts its own layers.
int64_t NetSpec::num_parameters() const { return detail::learn_net_kind(kind).parameters(*this); }

}  // namespace fingertrack
