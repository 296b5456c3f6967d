// The registry of marker network kinds: one row per kind (net_<kind>.cpp). A new kind is a
// new NetKind value with its MarkerNet alternative (model_bundle.h), its file and a row here.
#include "fingertrack/core/error.h"
#include "net_kind.h"

#include <sstream>

namespace fingertrack::runtime {
namespace detail {

// The rows, each defined in its net_<kind>.cpp.
const MarkerNetOps& mlp_net_ops();
const MarkerNetOps& gru_net_ops();
const MarkerNetOps& tcn_net_ops();

const MarkerNetOps* const* all_marker_net_ops() {
  static const MarkerNetOps* const rows[] = {
      &mlp_net_ops(),
      &gru_net_ops(),
      &tcn_net_ops(),
      nullptr,
  };
  return rows;
}

const MarkerNetOps& marker_net_ops(NetKind k) {
  for (const MarkerNetOps* const* r = all_marker_net_ops(); *r; ++r)
    if ((*r)->kind() == k) return **r;
  FT_ASSERT(false, "network kind ", int(k), " has no registry row");
  return **all_marker_net_ops();
}

const MarkerNetOps* find_marker_net_ops(const std::string& name) {
  for (const MarkerNetOps* const* r = all_marker_net_ops(); *r; ++r)
    if (name == (*r)->name()) return *r;
  return nullptr;
}

std::string known_marker_net_kinds() {
  std::string s;
  for (const MarkerNetOps* const* r = all_marker_net_ops(); *r; ++r)
    s += std::string(s.empty() ? "" : ", ") + "\"" + (*r)->name() + "\"";
  return s;
}

const char* to_string(NetContract c) {
  switch (c) {
    case NetContract::kStateless: return "stateless";
    case NetContract::kStep: return "step";
  }
  return "unknown";
}

std::string stateful_methods_script(const ModelBundle& b, const std::string& kind, int S) {
  std::ostringstream s;
  s << "def initial_state(self, batch: int) -> Tensor:\n"
    << "    return torch.zeros(batch, " << S << ")\n\n"
    << "def predict_sequence(self, x: Tensor) -> Tensor:\n"
    << "    assert x.dim() == 3, \"fingertrack " << kind
    << " predict_sequence: x must be [B, T, inputs], got \" + str(x.shape)\n"
    << "    state = self.initial_state(x.size(0))\n"
    << "    ys: List[Tensor] = []\n"
    << "    for t in range(x.size(1)):\n"
    << "        y, state = self.step(x[:, t], state)\n"
    << "        ys.append(y)\n"
    << "    return torch.stack(ys, 1)\n\n"
    << "def forward(self, x: Tensor) -> Tensor:\n"
    << "    y = self.predict_sequence(x)\n";
  if (b.has_joints())
    s << "    return self.predict_joints(y.reshape(-1, " << 3 * b.num_markers()
      << ")).reshape(x.size(0), x.size(1), " << b.num_joints() << ")\n";
  else
    s << "    return y\n";
  return s.str();
}

}  // namespace detail

const char* to_string(NetKind k) { return detail::marker_net_ops(k).name(); }

const std::vector<std::string>& net_kind_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const detail::MarkerNetOps* const* r = detail::all_marker_net_ops(); *r; ++r) {
      const size_t i = size_t((*r)->kind());
      if (n.size() <= i) n.resize(i + 1);
      FT_ASSERT(n[i].empty(), "network kind ", i, " has two registry rows");
      n[i] = (*r)->name();
    }
    FT_ASSERT(n.size() == std::variant_size_v<MarkerNet>, "MarkerNet has ",
              std::variant_size_v<MarkerNet>, " kinds, the registry ", n.size());
    for (size_t i = 0; i < n.size(); ++i)
      FT_ASSERT(!n[i].empty(), "network kind ", i, " has no registry row");
    return n;
  }();
  return names;
}

NetKind parse_net_kind(const std::string& text, const std::string& where) {
  const detail::MarkerNetOps* k = detail::find_marker_net_ops(text);
  FT_CHECK_INPUT(k != nullptr, where, "network kind \"", text, "\" is not known (known: ",
                 detail::known_marker_net_kinds(), ")");
  return k->kind();
}

}  // namespace fingertrack::runtime
