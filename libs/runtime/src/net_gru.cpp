// NetKind::kGru: a causal recurrent marker predictor (GRU layers + dense head), stepped once
// per tracked frame with a preallocated state. torch's equations and gate order (r, z, n).
#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "dense_kernel.h"
#include "model_file_util.h"
#include "net_kind.h"

namespace fingertrack::runtime {

int GruNet::state_size() const {
  int s = 0;
  for (const GruLayer& l : layers) s += l.hidden();
  return s;
}

std::string GruNet::describe() const {
  if (layers.empty()) return "(empty)";
  std::string s = "gru(" + std::to_string(inputs()) + ": ";
  bool same = true;
  for (const GruLayer& l : layers) same = same && l.hidden() == layers.front().hidden();
  if (same) {
    s += std::to_string(layers.front().hidden());
    if (layers.size() > 1) s += "x" + std::to_string(layers.size());
  } else {
    for (size_t i = 0; i < layers.size(); ++i)
      s += (i ? "-" : "") + std::to_string(layers[i].hidden());
  }
  s += ")";
  if (head_sees_inputs) s += "+in";
  for (const DenseLayer& l : head.layers) s += "-" + std::to_string(l.W.rows());
  return s;
}

namespace {

int max_gates(const GruNet& net) {
  int g = 0;
  for (const GruLayer& l : net.layers) g = std::max(g, 3 * l.hidden());
  return g;
}

const Normalization kIdentity{};

}  // namespace

int gru_scratch_size(const GruNet& net) {
  const int cat = net.head_sees_inputs && !net.layers.empty() ? net.layers.back().hidden() + net.inputs() : 0;
  return net.inputs() + 2 * max_gates(net) + 2 * net.head.max_width() + cat;
}

void gru_step(const GruNet& net, const Normalization& norm, const float* in, const float* state_in,
              float* out, float* state_out, float* scratch) {
  const int n_in = net.inputs(), g = max_gates(net);
  float* x = scratch;
  float* gi = x + n_in;  // W_ih x + b_ih, then r | z | n in place
  float* gh = gi + g;    // W_hh h + b_hh
  float* head_a = gh + g;
  float* head_b = head_a + net.head.max_width();
  float* head_in = head_b + net.head.max_width();  // [state ; inputs] when head_sees_inputs
  Eigen::Map<Eigen::VectorXf> xn(x, n_in);
  xn = Eigen::Map<const Eigen::VectorXf>(in, n_in);
  detail::normalize_input(norm, xn);
  const float* layer_in = x;
  int off = 0;
  for (const GruLayer& l : net.layers) {
    const int H = l.hidden();
    // Both products before any write: state_out may be state_in.
    detail::dense_forward(l.W_ih, l.W_ih_packed, layer_in, l.b_ih.data(), gi);
    detail::dense_forward(l.W_hh, l.W_hh_packed, state_in + off, l.b_hh.data(), gh);
    detail::gru_gates(gi, gh, state_in + off, H, state_out + off);
    layer_in = state_out + off;
    off += H;
  }
  if (net.head_sees_inputs) {
    const int H = net.layers.back().hidden();
    std::copy(layer_in, layer_in + H, head_in);
    std::copy(x, x + n_in, head_in + H);
    layer_in = head_in;
  }
  mlp_forward(net.head, kIdentity, layer_in, out, head_a, head_b);
  Eigen::Map<Eigen::VectorXf> y(out, net.outputs());
  detail::denormalize_output(norm, y);
}

namespace detail {
namespace {

std::string layer_name(const char* field, size_t k) { return std::string(field) + std::to_string(k); }

class GruOps final : public MarkerNetOps {
 public:
  NetKind kind() const override { return NetKind::kGru; }
  const char* name() const override { return "gru"; }
  NetContract contract() const override { return NetContract::kStep; }

  int state_size(const ModelBundle& b) const override { return std::get<GruNet>(b.marker_net).state_size(); }
  int scratch_size(const ModelBundle& b) const override { return gru_scratch_size(std::get<GruNet>(b.marker_net)); }
  void step(const ModelBundle& b, const float* in, const float* state_in, float* out,
            float* state_out, float* scratch) const override {
    gru_step(std::get<GruNet>(b.marker_net), b.marker_norm, in, state_in, out, state_out, scratch);
  }
  std::string describe(const ModelBundle& b) const override { return std::get<GruNet>(b.marker_net).describe(); }
  void pack(ModelBundle* b) const override {
    for (GruLayer& l : std::get<GruNet>(b->marker_net).layers) {
      l.W_ih_packed = pack_dense(l.W_ih);
      l.W_hh_packed = pack_dense(l.W_hh);
    }
    pack_mlp(&std::get<GruNet>(b->marker_net).head);
  }

  void validate(const ModelBundle& b, int inputs, int outputs,
                const std::string& where) const override {
    const GruNet& net = std::get<GruNet>(b.marker_net);
    FT_CHECK_INPUT(!net.layers.empty(), where, "marker_gru: has no GRU layers");
    int prev = inputs;
    for (size_t k = 0; k < net.layers.size(); ++k) {
      const GruLayer& l = net.layers[k];
      const int H = l.hidden();
      FT_CHECK_INPUT(H > 0 && l.W_hh.rows() == 3 * H, where, "marker_gru: layer ", k,
                     " W_hh is ", l.W_hh.rows(), " x ", l.W_hh.cols(), ", expected 3H x H");
      FT_CHECK_INPUT(l.W_ih.rows() == 3 * H && l.W_ih.cols() == prev, where, "marker_gru: layer ",
                     k, " W_ih is ", l.W_ih.rows(), " x ", l.W_ih.cols(), ", expected ", 3 * H,
                     " x ", prev);
      FT_CHECK_INPUT(l.b_ih.size() == 3 * H && l.b_hh.size() == 3 * H, where, "marker_gru: layer ",
                     k, " biases have ", l.b_ih.size(), " / ", l.b_hh.size(), " values, expected ",
                     3 * H);
      FT_CHECK_INPUT(l.W_ih.allFinite() && l.W_hh.allFinite() && l.b_ih.allFinite() &&
                         l.b_hh.allFinite(),
                     where, "marker_gru: layer ", k, " has non-finite weights");
      prev = H;
    }
    validate_mlp(net.head, "marker_gru head", prev + (net.head_sees_inputs ? inputs : 0), outputs,
                 where);
    FT_CHECK_INPUT(net.head.layers.back().activation == Activation::kLinear, where,
                   "marker_gru head: the last layer must be linear");
  }

  json metadata(const ModelBundle& b) const override {
    json layers = json::array();
    for (const GruLayer& l : std::get<GruNet>(b.marker_net).layers)
      layers.push_back({{"inputs", l.inputs()}, {"hidden", l.hidden()}});
    return json{{"kind", name()},
                {"layers", layers},
                {"head", mlp_json(std::get<GruNet>(b.marker_net).head)},
                {"head_sees_inputs", std::get<GruNet>(b.marker_net).head_sees_inputs},
                {"describe", describe(b)}};
  }

  void save_parameters(TensorSet& m, const ModelBundle& b) const override {
    for (size_t k = 0; k < std::get<GruNet>(b.marker_net).layers.size(); ++k) {
      const GruLayer& l = std::get<GruNet>(b.marker_net).layers[k];
      m.register_parameter(layer_name("marker_gru_W_ih", k), to_tensor(l.W_ih), false);
      m.register_parameter(layer_name("marker_gru_W_hh", k), to_tensor(l.W_hh), false);
      m.register_parameter(layer_name("marker_gru_b_ih", k), to_tensor(l.b_ih), false);
      m.register_parameter(layer_name("marker_gru_b_hh", k), to_tensor(l.b_hh), false);
    }
    register_mlp(m, "marker_head", std::get<GruNet>(b.marker_net).head);
  }

  std::string script(const ModelBundle& b) const override {
    const GruNet& net = std::get<GruNet>(b.marker_net);
    const int S = net.state_size();
    std::ostringstream s;
    s << "def step(self, x: Tensor, state: Tensor) -> Tuple[Tensor, Tensor]:\n"
      // (`raise` does not resolve in define(): only assert raises.)
      << "    assert state.dim() == 2 and state.size(1) == " << S << " and state.size(0) == x.size(0), "
      << "\"fingertrack gru step: the state must be [B, " << S
      << "] (initial_state(B)), got \" + str(state.shape) + \" for x \" + str(x.shape)\n"
      << "    xn = (x - self.marker_in_mean) / self.marker_in_std\n"
      << "    h = xn\n";
    int off = 0;
    std::string cat;
    for (size_t k = 0; k < net.layers.size(); ++k) {
      const int H = net.layers[k].hidden();
      const std::string K = std::to_string(k), hk = "h" + K;
      auto cols = [&](int a, int e) { return "[:, " + std::to_string(a) + ":" + std::to_string(e) + "]"; };
      s << "    " << hk << " = state" << cols(off, off + H) << "\n"
        << "    gi = torch.addmm(self.marker_gru_b_ih" << K << ", h, self.marker_gru_W_ih" << K << ".t())\n"
        << "    gh = torch.addmm(self.marker_gru_b_hh" << K << ", " << hk << ", self.marker_gru_W_hh" << K << ".t())\n"
        << "    r = torch.sigmoid(gi" << cols(0, H) << " + gh" << cols(0, H) << ")\n"
        << "    z = torch.sigmoid(gi" << cols(H, 2 * H) << " + gh" << cols(H, 2 * H) << ")\n"
        << "    n = torch.tanh(gi" << cols(2 * H, 3 * H) << " + r * gh" << cols(2 * H, 3 * H) << ")\n"
        << "    " << hk << " = (1.0 - z) * n + z * " << hk << "\n"
        << "    h = " << hk << "\n";
      cat += (k ? ", " : "") + hk;
      off += H;
    }
    if (net.head_sees_inputs) s << "    h = torch.cat([h, xn], 1)\n";
    s << mlp_script_lines("marker_head", net.head, "h")
      << "    return h * self.marker_out_std + self.marker_out_mean, "
      << (net.layers.size() == 1 ? std::string("h0") : "torch.cat([" + cat + "], 1)") << "\n\n";
    s << stateful_methods_script(b, "gru", S);
    return s.str();
  }

  void load(const TensorSet& m, const json& meta, ModelBundle* b,
            const std::string& where) const override {
    const json layers = json_get<json>(meta, "layers", where);
    FT_CHECK_INPUT(layers.is_array(), where, "metadata.json marker_net layers is not a list");
    GruNet net;
    for (size_t k = 0; k < layers.size(); ++k) {
      GruLayer l;
      l.W_ih = matrix_from(module_tensor(m, layer_name("marker_gru_W_ih", k), where), where,
                           layer_name("marker_gru_W_ih", k));
      l.W_hh = matrix_from(module_tensor(m, layer_name("marker_gru_W_hh", k), where), where,
                           layer_name("marker_gru_W_hh", k));
      l.b_ih = vector_from(module_tensor(m, layer_name("marker_gru_b_ih", k), where), where,
                           layer_name("marker_gru_b_ih", k));
      l.b_hh = vector_from(module_tensor(m, layer_name("marker_gru_b_hh", k), where), where,
                           layer_name("marker_gru_b_hh", k));
      FT_CHECK_INPUT(json_get<int>(layers[k], "hidden", where) == l.hidden(), where,
                     "metadata.json marker_net layer ", k, " hidden size ",
                     json_get<int>(layers[k], "hidden", where), " differs from its weights (",
                     l.hidden(), ")");
      net.layers.push_back(std::move(l));
    }
    net.head = load_mlp(m, json_get<json>(meta, "head", where), "marker_head", where);
    // Written since the option exists; absent = the head sees the state only.
    if (meta.contains("head_sees_inputs")) net.head_sees_inputs = json_get<bool>(meta, "head_sees_inputs", where);
    b->marker_net = std::move(net);
  }
};

}  // namespace

const MarkerNetOps& gru_net_ops() {
  static const GruOps k;
  return k;
}

}  // namespace detail
}  // namespace fingertrack::runtime
