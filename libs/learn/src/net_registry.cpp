// The registry of learn's network kinds: one row per kind (net_<kind>.cpp).
#include "net_registry.h"

#include "fingertrack/core/error.h"

namespace fingertrack::learn {

namespace detail {

// The rows, each defined in its net_<kind>.cpp.
const LearnNetOps& mlp_learn_ops();
const LearnNetOps& gru_learn_ops();
const LearnNetOps& tcn_learn_ops();

namespace {

const LearnNetOps* const* rows() {
  static const LearnNetOps* const r[] = {&mlp_learn_ops(), &gru_learn_ops(), &tcn_learn_ops(),
                                          nullptr};
  return r;
}

}  // namespace

const LearnNetOps& learn_net_ops(runtime::NetKind kind) {
  static_assert(std::variant_size_v<KindSpec> == std::variant_size_v<runtime::MarkerNet>,
                "one KindSpec alternative per MarkerNet alternative");
  for (const LearnNetOps* const* r = rows(); *r; ++r)
    if ((*r)->kind == kind) return **r;
  FT_ASSERT(false, "network kind ", to_string(kind), " has no learn registry row");
  return **rows();
}

c10::IValue int_list_value(const std::vector<int>& v) {
  return c10::IValue(std::vector<int64_t>(v.begin(), v.end()));
}

std::vector<int> int_list_of(const c10::IValue& v) {
  std::vector<int> out;
  for (int64_t x : v.toIntVector()) out.push_back(int(x));
  return out;
}

}  // namespace detail

std::shared_ptr<NetModuleImpl> make_net_module(const NetSpec& spec, at::Generator init) {
  return detail::learn_net_ops(spec.kind()).make(spec, std::move(init));
}

std::shared_ptr<SequenceNetImpl> make_sequence_net(const NetSpec& spec, at::Generator init) {
  auto net = std::dynamic_pointer_cast<SequenceNetImpl>(make_net_module(spec, std::move(init)));
  FT_ASSERT(net != nullptr, "make_sequence_net: ", to_string(spec.kind()),
            " is not a sequence kind");
  return net;
}

// Here rather than in model_spec.cpp: each kind counts and names its own layers.
int64_t NetSpec::num_parameters() const { return detail::learn_net_ops(kind()).parameters(*this); }
std::string NetSpec::describe() const { return detail::learn_net_ops(kind()).describe(*this); }

}  // namespace fingertrack::learn
