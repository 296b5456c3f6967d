// Torch-free parts of the model bundle: validation and the plain Eigen forward pass.
#include "fingertrack/runtime/model_bundle.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <set>
#include <sstream>

#include "dense_kernel.h"
#include "fingertrack/core/error.h"
#include "net_kind.h"

namespace fingertrack::runtime {

const char* to_string(Activation a) {
  switch (a) {
    case Activation::kRelu: return "relu";
    case Activation::kLinear: return "linear";
  }
  return "unknown";
}

Activation parse_activation(const std::string& s, const std::string& where) {
  if (s == "relu") return Activation::kRelu;
  if (s == "linear") return Activation::kLinear;
  throw core::InputError(where, "activation \"" + s + "\": expected \"relu\" or \"linear\"");
}

int Mlp::max_width() const {
  int w = inputs();
  for (const DenseLayer& l : layers) w = std::max(w, int(l.W.rows()));
  return w;
}

std::string Mlp::describe() const {
  if (layers.empty()) return "(empty)";
  std::string s = std::to_string(inputs());
  for (const DenseLayer& l : layers) s += "-" + std::to_string(l.W.rows());
  return s;
}

namespace detail {

void validate_mlp(const Mlp& net, const std::string& name, int inputs, int outputs,
                  const std::string& where) {
  FT_CHECK_INPUT(!net.layers.empty(), where, name, ": has no layers");
  FT_CHECK_INPUT(net.inputs() == inputs, where, name, ": takes ", net.inputs(),
                 " inputs, expected ", inputs);
  FT_CHECK_INPUT(net.outputs() == outputs, where, name, ": gives ", net.outputs(),
                 " outputs, expected ", outputs);
  int prev = inputs;
  for (size_t i = 0; i < net.layers.size(); ++i) {
    const DenseLayer& l = net.layers[i];
    FT_CHECK_INPUT(l.W.cols() == prev && l.W.rows() > 0, where, name, ": layer ", i,
                   " weight is ", l.W.rows(), " x ", l.W.cols(), ", expected ", "N x ", prev);
    FT_CHECK_INPUT(l.b.size() == l.W.rows(), where, name, ": layer ", i, " bias has ",
                   l.b.size(), " values, expected ", l.W.rows());
    FT_CHECK_INPUT(l.W.allFinite() && l.b.allFinite(), where, name, ": layer ", i,
                   " has non-finite weights");
    prev = int(l.W.rows());
  }
}

}  // namespace detail

namespace {

void validate_norm(const Normalization& n, const std::string& name, int inputs, int outputs,
                   const std::string& where) {
  auto check = [&](const Eigen::VectorXf& v, const char* field, int size, bool positive) {
    if (v.size() == 0) return;
    FT_CHECK_INPUT(v.size() == size, where, name, " normalization ", field, " has ", v.size(),
                   " values, expected ", size, " (or none for identity)");
    FT_CHECK_INPUT(v.allFinite(), where, name, " normalization ", field, " is not finite");
    if (positive)
      FT_CHECK_INPUT((v.array() > 0.0f).all(), where, name, " normalization ", field,
                     " must be > 0");
  };
  check(n.input_mean, "input_mean", inputs, false);
  check(n.input_std, "input_std", inputs, true);
  check(n.output_mean, "output_mean", outputs, false);
  check(n.output_std, "output_std", outputs, true);
}

void check_unique(const std::vector<std::string>& names, const char* field,
                  const std::string& where) {
  std::set<std::string> seen;
  for (const std::string& n : names) {
    FT_CHECK_INPUT(!n.empty(), where, field, " contains an empty name");
    FT_CHECK_INPUT(seen.insert(n).second, where, field, " lists '", n, "' twice");
  }
}

}  // namespace

int ModelBundle::marker_state_size() const {
  return detail::marker_net_ops(marker_kind()).state_size(*this);
}

std::string ModelBundle::describe_marker_net() const {
  return detail::marker_net_ops(marker_kind()).describe(*this);
}

std::string ModelBundle::describe() const {
  const detail::MarkerNetOps& k = detail::marker_net_ops(marker_kind());
  // export writes "# dataset 'name' (manifest path)\n<manifest text>".
  auto first_line = [](const std::string& text) {
    std::string line = text.substr(0, text.find('\n'));
    const std::string prefix = "# dataset ";
    return line.rfind(prefix, 0) == 0 ? line.substr(prefix.size()) : line;
  };
  std::string names, aligned;
  for (int m = 0; m < num_markers(); ++m) names += (m ? ", " : "") + marker_names[size_t(m)];
  for (size_t i = 0; i < alignment_markers.size(); ++i)
    aligned += (i ? ", " : "") + marker_names[size_t(alignment_markers[i])];
  std::string inputs = "positions";
  if (marker_options.marker_input_mask) inputs += " + visibility mask";
  if (marker_options.time_since_seen_inputs) {
    std::ostringstream cap;
    cap << marker_options.time_since_seen_cap_s;
    inputs += " + time since seen (cap " + cap.str() + " s)";
  }
  if (marker_options.hold_hidden_inputs) inputs += "; hidden markers hold their last seen position";
  std::string s;
  s += "  format version  " + std::to_string(format_version) + "\n";
  s += "  hand            " + hand + "\n";
  s += "  markers         " + std::to_string(num_markers()) + ": " + names + "\n";
  s += "  aligned on      " + aligned + (marker_options.align_on_all_visible ? " (and every visible marker)" : "") + "\n";
  s += "  marker network  " + describe_marker_net() + " (" + k.name() + ", contract " +
       to_string(k.contract()) +
       (marker_state_size() > 0 ? ", state of " + std::to_string(marker_state_size()) + " floats" : "") +
       ")\n";
  s += "  marker inputs   " + inputs + " (" + std::to_string(marker_net_inputs()) + " values)\n";
  s += "  classical blend " + classical_blend.describe() + "\n";
  s += "  joint network   " +
       (has_joints() ? joint_net.describe() + ", " + std::to_string(num_joints()) + " angles (rad)"
                     : std::string("none (marker-only model: no angles)")) +
       "\n";
  s += "  hand model      " +
       std::string(hand_model.empty() ? "none (no finger post-processing, no BVH)" : "stored") + "\n";
  if (!dataset.empty()) s += "  dataset         " + first_line(dataset) + "\n";
  if (!created_by.empty()) s += "  created by      " + created_by + "\n";
  return s;
}

std::string ClassicalBlend::describe() const {
  if (!enabled()) return "off (hidden markers are the network's estimate)";
  std::ostringstream o;
  auto list = [&](const auto& v) {
    for (size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v[i];
  };
  o << alpha.rows() << " markers x " << alpha.cols() << " cells (time since seen ";
  list(edges_s);
  o << " s; deformation ";
  list(deformation_edges_m);
  o << " m";
  o << "; disagreement ";
  list(disagreement_edges_m);
  o << " m), mean alpha " << std::setprecision(2) << alpha.mean()
    << " (0 = the affine combination, 1 = the network)";
  return o.str();
}

void ClassicalBlend::validate(int M, const std::string& where) const {
  for (size_t i = 0; i < edges_s.size(); ++i)
    FT_CHECK_INPUT(std::isfinite(edges_s[i]) && edges_s[i] > 0.0f &&
                       (i == 0 || edges_s[i] > edges_s[i - 1]),
                   where, "classical_blend.edges_s[", i, "] = ", edges_s[i],
                   ": the edges must be finite, > 0 and ascending");
  auto lengths = [&](const std::vector<float>& e, const char* name) {
    for (size_t i = 0; i < e.size(); ++i)
      FT_CHECK_INPUT(std::isfinite(e[i]) && e[i] > 0.0f && (i == 0 || e[i] > e[i - 1]), where,
                     "classical_blend.", name, "[", i, "] = ", e[i],
                     ": the edges must be finite, > 0 and ascending");
  };
  lengths(deformation_edges_m, "deformation_edges_m");
  lengths(disagreement_edges_m, "disagreement_edges_m");
  if (!enabled()) return;
  FT_CHECK_INPUT(alpha.rows() == M && alpha.cols() == bins(), where, "classical_blend.alpha is ",
                 alpha.rows(), " x ", alpha.cols(), ", expected ", M, " x ", bins(),
                 " (markers x cells)");
  FT_CHECK_INPUT(alpha.allFinite() && (alpha.array() >= 0.0f).all() &&
                     (alpha.array() <= 1.0f).all(),
                 where, "classical_blend.alpha must lie in [0, 1]");
}

int marker_net_scratch_size(const ModelBundle& b) {
  return detail::marker_net_ops(b.marker_kind()).scratch_size(b);
}

void marker_net_step(const ModelBundle& b, const float* in, const float* state_in, float* out,
                     float* state_out, float* scratch) {
  detail::marker_net_ops(b.marker_kind()).step(b, in, state_in, out, state_out, scratch);
}

namespace detail {
void pack_mlp(Mlp* net) {
  for (DenseLayer& l : net->layers) l.W_packed = pack_dense(l.W);
}
}  // namespace detail

const char* to_string(WeightPrecision p) { return p == WeightPrecision::kHalf ? "half" : "float"; }

WeightPrecision parse_weight_precision(const std::string& text, const std::string& where) {
  if (text == "float") return WeightPrecision::kFloat;
  if (text == "half") return WeightPrecision::kHalf;
  throw core::InputError(where, "weight precision \"" + text + "\": expected \"float\" or \"half\"");
}

void pack_weights(ModelBundle* b, WeightPrecision precision) {
  // The kinds pack their layers with pack_dense, which reads the scope's precision.
  // The joint net stays float: in half its weights moved a worst-frame joint maximum by 1.1 %,
  // the marker net's move every evaluate figure by < 0.3 % (docs/results/runtime-speed.md).
  {
    const detail::PackPrecisionScope joint(WeightPrecision::kFloat);
    detail::pack_mlp(&b->joint_net);
  }
  const detail::PackPrecisionScope scope(precision);
  detail::marker_net_ops(b->marker_kind()).pack(b);
}

void ModelBundle::validate(const std::string& where) const {
  FT_CHECK_INPUT(format_version >= 1 && format_version <= kModelFormatVersion, where,
                 "model format version ", format_version,
                 " is not supported (this build reads versions 1 to ", kModelFormatVersion, ")");
  FT_CHECK_INPUT(format_version >= 2 || (marker_kind() == NetKind::kMlp &&
                                         !marker_options.time_since_seen_inputs),
                 where, "model format version 1 holds an mlp marker net without time inputs (this one: ",
                 to_string(marker_kind()), marker_options.time_since_seen_inputs ? ", time inputs" : "",
                 "); use version ", kModelFormatVersion);
  FT_CHECK_INPUT(!marker_options.hold_hidden_inputs || marker_kind() != NetKind::kMlp, where,
                 "marker_options.hold_hidden_inputs needs a recurrent marker net (this one: ",
                 to_string(marker_kind()), ")");
  FT_CHECK_INPUT(hand == "left" || hand == "right", where, "hand is '", hand,
                 "', expected 'left' or 'right'");
  FT_CHECK_INPUT(length_unit == "m", where, "length unit is '", length_unit, "', expected 'm'");
  FT_CHECK_INPUT(angle_unit == "rad", where, "angle unit is '", angle_unit,
                 "', expected 'rad'");
  const int M = num_markers(), J = num_joints();
  FT_CHECK_INPUT(M >= 3, where, "marker_names has ", M, " markers, need at least 3");
  FT_CHECK_INPUT(J >= 1 || !has_joints(), where, "joint_names is empty");
  FT_CHECK_INPUT(J == 0 || has_joints(), where, "joint_names lists ", J,
                 " joints but the model has no joint net (a marker-only model has no joint names)");
  check_unique(marker_names, "marker_names", where);
  classical_blend.validate(M, where);
  check_unique(joint_names, "joint_names", where);
  FT_CHECK_INPUT(template_H.cols() == M, where, "template_H has ", template_H.cols(),
                 " markers, marker_names has ", M);
  FT_CHECK_INPUT(template_H.allFinite(), where, "template_H is not finite");
  FT_CHECK_INPUT(alignment_markers.size() >= 3, where, "alignment_markers has ",
                 alignment_markers.size(), " entries, need at least 3");
  std::set<int> seen;
  for (int a : alignment_markers) {
    FT_CHECK_INPUT(a >= 0 && a < M, where, "alignment marker index ", a, " is outside [0, ",
                   M, ")");
    FT_CHECK_INPUT(seen.insert(a).second, where, "alignment marker index ", a, " is listed twice");
  }
  if (marker_options.time_since_seen_inputs)
    FT_CHECK_INPUT(std::isfinite(marker_options.time_since_seen_cap_s) &&
                       marker_options.time_since_seen_cap_s > 0.0f,
                   where, "marker_options.time_since_seen_cap_s = ",
                   marker_options.time_since_seen_cap_s, ": must be finite and > 0");
  const detail::MarkerNetOps& kind = detail::marker_net_ops(marker_kind());
  kind.validate(*this, marker_net_inputs(), 3 * M, where);
  validate_norm(marker_norm, "marker_net", marker_net_inputs(), 3 * M, where);
  if (has_joints()) {
    detail::validate_mlp(joint_net, "joint_net", 3 * M, J, where);
    validate_norm(joint_norm, "joint_net", 3 * M, J, where);
  } else {
    FT_CHECK_INPUT(joint_norm.identity(), where,
                   "joint_net normalization is set but the model has no joint net");
  }
}

void mlp_forward(const Mlp& net, const Normalization& norm, const float* in, float* out,
                 float* scratch_a, float* scratch_b) {
  const int n_in = net.inputs();
  Eigen::Map<Eigen::VectorXf> a(scratch_a, n_in);
  a = Eigen::Map<const Eigen::VectorXf>(in, n_in);
  detail::normalize_input(norm, a);
  float* cur = scratch_a;
  float* nxt = scratch_b;
  int width = n_in;
  for (const DenseLayer& l : net.layers) {
    const int n_out = int(l.W.rows());
    Eigen::Map<Eigen::VectorXf> y(nxt, n_out);
    detail::dense_forward(l.W, l.W_packed, cur, l.b.data(), nxt);
    if (l.activation == Activation::kRelu) y = y.cwiseMax(0.0f);
    std::swap(cur, nxt);
    width = n_out;
  }
  Eigen::Map<Eigen::VectorXf> y(out, width);
  y = Eigen::Map<const Eigen::VectorXf>(cur, width);
  detail::denormalize_output(norm, y);
}

Eigen::VectorXf mlp_forward(const Mlp& net, const Normalization& norm, const Eigen::VectorXf& in) {
  FT_ASSERT(in.size() == net.inputs(), "mlp_forward: ", in.size(), " inputs for a ",
            net.describe(), " network");
  std::vector<float> a(net.max_width()), b(net.max_width());
  Eigen::VectorXf out(net.outputs());
  mlp_forward(net, norm, in.data(), out.data(), a.data(), b.data());
  return out;
}

}  // namespace fingertrack::runtime
