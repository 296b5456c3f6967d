// NetKind::kTcn: a causal dilated temporal convolution marker predictor (conv layers + dense
// head), stepped once per tracked frame. Each layer's state is its last history() input
// frames, oldest first: a step reads its taps from there, then shifts the frame in.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <vector>

#include "dense_kernel.h"
#include "model_file_util.h"
#include "net_kind.h"

namespace fingertrack::runtime {

int TcnNet::state_size() const {
  int s = 0;
  for (const TcnLayer& l : layers) s += l.history() * l.inputs();
  return s;
}

int TcnNet::receptive_field() const {
  int r = 1;
  for (const TcnLayer& l : layers) r += l.history();
  return r;
}

std::string TcnNet::describe() const {
  if (layers.empty()) return "(empty)";
  std::string s = "tcn(" + std::to_string(inputs()) + ": ";
  bool same = true, same_k = true;
  for (const TcnLayer& l : layers) {
    same = same && l.outputs() == layers.front().outputs();
    same_k = same_k && l.kernel == layers.front().kernel;
  }
  if (same) {
    s += std::to_string(layers.front().outputs());
    if (layers.size() > 1) s += "x" + std::to_string(layers.size());
  } else {
    for (size_t i = 0; i < layers.size(); ++i)
      s += (i ? "-" : "") + std::to_string(layers[i].outputs());
  }
  if (same_k) {
    s += " k" + std::to_string(layers.front().kernel);
  } else {
    s += " k";
    for (size_t i = 0; i < layers.size(); ++i)
      s += (i ? "-" : "") + std::to_string(layers[i].kernel);
  }
  s += " d";
  for (size_t i = 0; i < layers.size(); ++i)
    s += (i ? "-" : "") + std::to_string(layers[i].dilation);
  s += ")";
  for (const DenseLayer& l : head.layers) s += "-" + std::to_string(l.W.rows());
  return s;
}

namespace detail {
namespace {

const Normalization kIdentity{};

int max_taps(const TcnNet& net) {
  int w = 0;
  for (const TcnLayer& l : net.layers) w = std::max(w, int(l.W.cols()));
  return w;
}

int max_channels(const TcnNet& net) {
  int w = 0;
  for (const TcnLayer& l : net.layers) w = std::max(w, l.outputs());
  return w;
}

int tcn_scratch_size(const TcnNet& net) {
  return net.inputs() + max_taps(net) + 2 * max_channels(net) + 2 * net.head.max_width();
}

// One frame; state_out may be state_in. No allocation.
void tcn_step(const TcnNet& net, const Normalization& norm, const float* in, const float* state_in,
              float* out, float* state_out, float* scratch) {
  const int n_in = net.inputs(), C = max_channels(net);
  float* x = scratch;
  float* taps = x + n_in;
  float* ping = taps + max_taps(net);
  float* pong = ping + C;
  float* head_a = pong + C;
  float* head_b = head_a + net.head.max_width();
  Eigen::Map<Eigen::VectorXf> xn(x, n_in);
  xn = Eigen::Map<const Eigen::VectorXf>(in, n_in);
  detail::normalize_input(norm, xn);
  const float* layer_in = x;
  int off = 0;
  for (size_t k = 0; k < net.layers.size(); ++k) {
    const TcnLayer& l = net.layers[k];
    const int n = l.inputs(), P = l.history();
    // Tap j reads frame t - (kernel - 1 - j) * dilation: buffer slot j * dilation.
    for (int j = 0; j + 1 < l.kernel; ++j)
      std::memcpy(taps + j * n, state_in + off + j * l.dilation * n, sizeof(float) * size_t(n));
    std::memcpy(taps + (l.kernel - 1) * n, layer_in, sizeof(float) * size_t(n));
    float* y = k % 2 == 0 ? ping : pong;
    detail::dense_forward(l.W, l.W_packed, taps, l.b.data(), y);
    if (l.activation == Activation::kRelu)
      Eigen::Map<Eigen::ArrayXf>(y, l.outputs()) = Eigen::Map<Eigen::ArrayXf>(y, l.outputs()).max(0.0f);
    // Shift this frame in (the taps are read: state_out may be state_in).
    if (P > 0) {
      std::memmove(state_out + off, state_in + off + n, sizeof(float) * size_t((P - 1) * n));
      std::memcpy(state_out + off + (P - 1) * n, layer_in, sizeof(float) * size_t(n));
    }
    layer_in = y;
    off += P * n;
  }
  mlp_forward(net.head, kIdentity, layer_in, out, head_a, head_b);
  Eigen::Map<Eigen::VectorXf> yo(out, net.outputs());
  detail::denormalize_output(norm, yo);
}

std::string layer_name(const char* field, size_t k) { return std::string(field) + std::to_string(k); }

class TcnOps final : public MarkerNetOps {
 public:
  NetKind kind() const override { return NetKind::kTcn; }
  const char* name() const override { return "tcn"; }
  NetContract contract() const override { return NetContract::kStep; }

  int state_size(const ModelBundle& b) const override { return std::get<TcnNet>(b.marker_net).state_size(); }
  int scratch_size(const ModelBundle& b) const override { return tcn_scratch_size(std::get<TcnNet>(b.marker_net)); }
  void step(const ModelBundle& b, const float* in, const float* state_in, float* out,
            float* state_out, float* scratch) const override {
    tcn_step(std::get<TcnNet>(b.marker_net), b.marker_norm, in, state_in, out, state_out, scratch);
  }
  std::string describe(const ModelBundle& b) const override { return std::get<TcnNet>(b.marker_net).describe(); }
  // Past the longest history, so every tap of every layer reads a frame it was given.
  int check_frames(const ModelBundle& b) const override {
    int longest = 0;
    for (const TcnLayer& l : std::get<TcnNet>(b.marker_net).layers) longest = std::max(longest, l.history());
    return std::min(longest + 2, 64);
  }
  void pack(ModelBundle* b) const override {
    for (TcnLayer& l : std::get<TcnNet>(b->marker_net).layers) l.W_packed = pack_dense(l.W);
    pack_mlp(&std::get<TcnNet>(b->marker_net).head);
  }

  void validate(const ModelBundle& b, int inputs, int outputs,
                const std::string& where) const override {
    const TcnNet& net = std::get<TcnNet>(b.marker_net);
    FT_CHECK_INPUT(!net.layers.empty(), where, "marker_tcn: has no conv layers");
    int prev = inputs;
    for (size_t k = 0; k < net.layers.size(); ++k) {
      const TcnLayer& l = net.layers[k];
      // Bounds keep the state size (history * inputs) far from int overflow.
      FT_CHECK_INPUT(l.kernel >= 1 && l.kernel <= 16 && l.dilation >= 1 && l.dilation <= 4096,
                     where, "marker_tcn: layer ", k, " kernel ", l.kernel, " / dilation ",
                     l.dilation, ": must be in [1, 16] / [1, 4096]");
      FT_CHECK_INPUT(l.W.rows() > 0 && l.W.cols() == int64_t(l.kernel) * prev, where,
                     "marker_tcn: layer ", k, " W is ", l.W.rows(), " x ", l.W.cols(),
                     ", expected N x ", int64_t(l.kernel) * prev, " (kernel ", l.kernel, " x ",
                     prev, " inputs)");
      FT_CHECK_INPUT(l.b.size() == l.W.rows(), where, "marker_tcn: layer ", k, " bias has ",
                     l.b.size(), " values, expected ", l.W.rows());
      FT_CHECK_INPUT(l.W.allFinite() && l.b.allFinite(), where, "marker_tcn: layer ", k,
                     " has non-finite weights");
      prev = l.outputs();
    }
    int64_t state = 0;
    for (const TcnLayer& l : net.layers) state += int64_t(l.history()) * l.inputs();
    FT_CHECK_INPUT(state <= (int64_t(1) << 24), where, "marker_tcn: the state would hold ", state,
                   " floats (histories x widths), more than 2^24");
    validate_mlp(net.head, "marker_tcn head", prev, outputs, where);
    FT_CHECK_INPUT(net.head.layers.back().activation == Activation::kLinear, where,
                   "marker_tcn head: the last layer must be linear");
  }

  json metadata(const ModelBundle& b) const override {
    json layers = json::array();
    for (const TcnLayer& l : std::get<TcnNet>(b.marker_net).layers)
      layers.push_back({{"inputs", l.inputs()},
                        {"channels", l.outputs()},
                        {"kernel", l.kernel},
                        {"dilation", l.dilation},
                        {"activation", to_string(l.activation)}});
    return json{{"kind", name()},
                {"layers", layers},
                {"head", mlp_json(std::get<TcnNet>(b.marker_net).head)},
                {"receptive_field_frames", std::get<TcnNet>(b.marker_net).receptive_field()},
                {"describe", describe(b)}};
  }

  void save_parameters(TensorSet& m, const ModelBundle& b) const override {
    for (size_t k = 0; k < std::get<TcnNet>(b.marker_net).layers.size(); ++k) {
      const TcnLayer& l = std::get<TcnNet>(b.marker_net).layers[k];
      m.register_parameter(layer_name("marker_tcn_W", k), to_tensor(l.W), false);
      m.register_parameter(layer_name("marker_tcn_b", k), to_tensor(l.b), false);
    }
    register_mlp(m, "marker_head", std::get<TcnNet>(b.marker_net).head);
  }

  std::string script(const ModelBundle& b) const override {
    const TcnNet& net = std::get<TcnNet>(b.marker_net);
    const int S = net.state_size();
    auto cols = [](int a, int e) {
      return "[:, " + std::to_string(a) + ":" + std::to_string(e) + "]";
    };
    std::ostringstream s;
    s << "def step(self, x: Tensor, state: Tensor) -> Tuple[Tensor, Tensor]:\n"
      << "    assert state.dim() == 2 and state.size(1) == " << S << " and state.size(0) == x.size(0), "
      << "\"fingertrack tcn step: the state must be [B, " << S
      << "] (initial_state(B)), got \" + str(state.shape) + \" for x \" + str(x.shape)\n"
      << "    h = (x - self.marker_in_mean) / self.marker_in_std\n";
    int off = 0;
    std::string cat;
    for (size_t k = 0; k < net.layers.size(); ++k) {
      const TcnLayer& l = net.layers[k];
      const int n = l.inputs(), P = l.history();
      const std::string K = std::to_string(k), sk = "s" + K;
      // Taps oldest first from the buffer (slot j * dilation), the current frame last.
      std::string taps;
      for (int j = 0; j + 1 < l.kernel; ++j) {
        const int a = off + j * l.dilation * n;
        taps += "state" + cols(a, a + n) + ", ";
      }
      taps += "h";
      const std::string lin = "torch.addmm(self.marker_tcn_b" + K + ", " +
                              (l.kernel > 1 ? "torch.cat([" + taps + "], 1)" : std::string("h")) +
                              ", self.marker_tcn_W" + K + ".t())";
      if (P > 0) {
        s << "    " << sk << " = "
          << (P > 1 ? "torch.cat([state" + cols(off + n, off + P * n) + ", h], 1)" : std::string("h"))
          << "\n";
        cat += (cat.empty() ? "" : ", ") + sk;
      }
      s << "    h = " << (l.activation == Activation::kRelu ? "torch.relu(" + lin + ")" : lin)
        << "\n";
      off += P * n;
    }
    s << mlp_script_lines("marker_head", net.head, "h")
      << "    return h * self.marker_out_std + self.marker_out_mean, "
      << (cat.empty() ? "state" : "torch.cat([" + cat + "], 1)") << "\n\n";
    s << stateful_methods_script(b, "tcn", S);
    return s.str();
  }

  void load(const TensorSet& m, const json& meta, ModelBundle* b,
            const std::string& where) const override {
    const json layers = json_get<json>(meta, "layers", where);
    FT_CHECK_INPUT(layers.is_array(), where, "metadata.json marker_net layers is not a list");
    TcnNet net;
    for (size_t k = 0; k < layers.size(); ++k) {
      TcnLayer l;
      l.W = matrix_from(module_tensor(m, layer_name("marker_tcn_W", k), where), where,
                        layer_name("marker_tcn_W", k));
      l.b = vector_from(module_tensor(m, layer_name("marker_tcn_b", k), where), where,
                        layer_name("marker_tcn_b", k));
      l.kernel = json_get<int>(layers[k], "kernel", where);
      l.dilation = json_get<int>(layers[k], "dilation", where);
      l.activation = parse_activation(json_get<std::string>(layers[k], "activation", where), where);
      FT_CHECK_INPUT(json_get<int>(layers[k], "channels", where) == l.outputs(), where,
                     "metadata.json marker_net layer ", k, " channels ",
                     json_get<int>(layers[k], "channels", where), " differs from its weights (",
                     l.outputs(), ")");
      net.layers.push_back(std::move(l));
    }
    net.head = load_mlp(m, json_get<json>(meta, "head", where), "marker_head", where);
    b->marker_net = std::move(net);
  }
};

}  // namespace

const MarkerNetOps& tcn_net_ops() {
  static const TcnOps k;
  return k;
}

}  // namespace detail
}  // namespace fingertrack::runtime
