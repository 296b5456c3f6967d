// The registry of marker network kinds: one row per kind (net_<kind>.cpp). A new kind is a
// new NetKind value with its MarkerNet alternative (model_bundle.h), its file and a row here.
#include "fingertrack/core/error.h"
#include "net_kind.h"

#include <sstream>

namespace fingertrack::runtime {
namespace detail {

// The rows, each defined in its net_<kind>.cpp.
const MarkerNetKind& mlp_net_kind();
const MarkerNetKind& gru_net_kind();
const MarkerNetKind& tcn_net_kind();

const MarkerNetKind* const* marker_net_kinds() {
  static const MarkerNetKind* const rows[] = {
      &mlp_net_kind(),
      &gru_net_kind(),
      &tcn_net_kind(),
      nullptr,
  };
  return rows;
}

const MarkerNetKind& marker_net_kind(NetKind k) {
  for (const MarkerNetKind* const* r = marker_net_kinds(); *r; ++r)
    if ((*r)->kind() == k) return **r;
  FT_ASSERT(false, "network kind ", int(k), " has no registry row");
  return **marker_net_kinds();
}

const MarkerNetKind* find_marker_net_kind(const std::string& name) {
  for (const MarkerNetKind* const* r = marker_net_kinds(); *r; ++r)
    if (name == (*r)->name()) return *r;
  return nullptr;
}

std::string known_marker_net_kinds() {
  std::string s;
  for (const MarkerNetKind* const* r = marker_net_kinds(); *r; ++r)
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

const char* to_string(NetKind k) { return detail::marker_net_kind(k).name(); }

const std::vector<std::string>& net_kind_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const detail::MarkerNetKind* const* r = detail::marker_net_kinds(); *r; ++r) {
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
  const detail::MarkerNetKind* k = detail::find_marker_net_kind(text);
  FT_CHECK_INPUT(k != nullptr, where, "network kind \"", text, "\" is not known (known: ",
                 detail::known_marker_net_kinds(), ")");
  return k->kind();
}

}  // namespace fingertrack::runtime
