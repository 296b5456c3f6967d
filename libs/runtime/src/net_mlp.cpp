// NetKind::kMlp: the stateless marker autoencoder (reference behaviour), plus the MLP
// model-file helpers every kind and the joint net use. (The stateless contract's TorchScript
// check: script/net_checks.cpp.)
#include <algorithm>
#include <cmath>
#include <sstream>

#include "model_file_util.h"
#include "net_kind.h"

namespace fingertrack::runtime::detail {

void register_mlp(TensorSet& m, const std::string& prefix, const Mlp& net) {
  for (size_t i = 0; i < net.layers.size(); ++i) {
    m.register_parameter(prefix + "_W" + std::to_string(i), to_tensor(net.layers[i].W), false);
    m.register_parameter(prefix + "_b" + std::to_string(i), to_tensor(net.layers[i].b), false);
  }
}

json mlp_json(const Mlp& net) {
  json sizes = json::array(), acts = json::array();
  sizes.push_back(net.inputs());
  for (const DenseLayer& l : net.layers) {
    sizes.push_back(l.W.rows());
    acts.push_back(to_string(l.activation));
  }
  return json{{"sizes", sizes}, {"activations", acts}, {"describe", net.describe()}};
}

Mlp load_mlp(const TensorSet& m, const json& meta, const std::string& prefix,
             const std::string& where) {
  const auto acts = json_get<std::vector<std::string>>(meta, "activations", where);
  Mlp net;
  for (size_t i = 0; i < acts.size(); ++i) {
    const std::string W = prefix + "_W" + std::to_string(i), b = prefix + "_b" + std::to_string(i);
    FT_CHECK_INPUT(m.hasattr(W) && m.hasattr(b), where, "the module has no parameter ", W,
                   " / ", b, " although the metadata lists ", acts.size(), " layers");
    DenseLayer l;
    l.W = matrix_from(module_tensor(m, W, where), where, W);
    l.b = vector_from(module_tensor(m, b, where), where, b);
    l.activation = parse_activation(acts[i], where);
    net.layers.push_back(std::move(l));
  }
  return net;
}

std::string mlp_script_lines(const std::string& prefix, const Mlp& net, const std::string& var) {
  std::ostringstream s;
  for (size_t i = 0; i < net.layers.size(); ++i) {
    const std::string W = "self." + prefix + "_W" + std::to_string(i);
    const std::string b = "self." + prefix + "_b" + std::to_string(i);
    const std::string lin = "torch.addmm(" + b + ", " + var + ", " + W + ".t())";
    if (net.layers[i].activation == Activation::kRelu)
      s << "    " << var << " = torch.relu(" << lin << ")\n";
    else
      s << "    " << var << " = " << lin << "\n";
  }
  return s.str();
}

namespace {

class MlpOps final : public MarkerNetOps {
 public:
  NetKind kind() const override { return NetKind::kMlp; }
  const char* name() const override { return "mlp"; }
  NetContract contract() const override { return NetContract::kStateless; }

  int state_size(const ModelBundle&) const override { return 0; }
  int scratch_size(const ModelBundle& b) const override { return 2 * std::get<Mlp>(b.marker_net).max_width(); }
  void step(const ModelBundle& b, const float* in, const float*, float* out, float*,
            float* scratch) const override {
    const int w = std::get<Mlp>(b.marker_net).max_width();
    mlp_forward(std::get<Mlp>(b.marker_net), b.marker_norm, in, out, scratch, scratch + w);
  }
  std::string describe(const ModelBundle& b) const override { return std::get<Mlp>(b.marker_net).describe(); }
  void pack(ModelBundle* b) const override { pack_mlp(&std::get<Mlp>(b->marker_net)); }
  void validate(const ModelBundle& b, int inputs, int outputs,
                const std::string& where) const override {
    validate_mlp(std::get<Mlp>(b.marker_net), "marker_net", inputs, outputs, where);
  }

  json metadata(const ModelBundle& b) const override { return mlp_json(std::get<Mlp>(b.marker_net)); }
  void save_parameters(TensorSet& m, const ModelBundle& b) const override {
    register_mlp(m, "marker", std::get<Mlp>(b.marker_net));
  }
  std::string script(const ModelBundle& b) const override {
    std::ostringstream s;
    s << "def predict_markers(self, x: Tensor) -> Tensor:\n"
         "    h = (x - self.marker_in_mean) / self.marker_in_std\n"
      << mlp_script_lines("marker", std::get<Mlp>(b.marker_net), "h")
      << "    return h * self.marker_out_std + self.marker_out_mean\n\n"
         "def forward(self, x: Tensor) -> Tensor:\n"
      << (b.has_joints() ? "    return self.predict_joints(self.predict_markers(x))\n"
                         : "    return self.predict_markers(x)\n");
    return s.str();
  }
  void load(const TensorSet& m, const json& meta, ModelBundle* b,
            const std::string& where) const override {
    b->marker_net = load_mlp(m, meta, "marker", where);
  }
};

}  // namespace

const MarkerNetOps& mlp_net_ops() {
  static const MlpOps k;
  return k;
}

}  // namespace fingertrack::runtime::detail
