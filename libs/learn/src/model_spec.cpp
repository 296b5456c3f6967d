#include "fingertrack/learn/model_spec.h"

#include "fingertrack/core/error.h"
#include "net_registry.h"

namespace fingertrack::learn {

const char* to_string(ModelRole kind) { return kind == ModelRole::kMarker ? "marker" : "joint"; }

ModelRole parse_model_role(const std::string& text, const std::string& where) {
  if (text == "marker") return ModelRole::kMarker;
  if (text == "joint") return ModelRole::kJoint;
  throw core::InputError(where, "model '" + text + "': expected marker or joint");
}

std::string describe_layers(const NetSpec& spec, const std::vector<int>& head, bool plus_inputs) {
  const runtime::NetKind kind = spec.kind();
  std::string s = kind == runtime::NetKind::kMlp ? "" : std::string(to_string(kind)) + " ";
  s += std::to_string(spec.inputs);
  for (int h : spec.hidden) s += "-" + std::to_string(h);
  if (plus_inputs) s += "+in";
  for (int h : head) s += "-" + std::to_string(h);
  return s + "-" + std::to_string(spec.outputs);
}

int64_t dense_parameters(int inputs, const std::vector<int>& widths, int outputs) {
  int64_t n = 0, prev = inputs;
  for (int h : widths) {
    n += (prev + 1) * h;
    prev = h;
  }
  return n + (prev + 1) * outputs;
}

runtime::MarkerNetOptions effective_marker_inputs(const TrainOptions& options) {
  runtime::MarkerNetOptions m = options.marker.inputs;
  if (options.marker.kind != runtime::NetKind::kMlp) {
    m.marker_input_mask = true;
    m.time_since_seen_inputs = true;
  }
  return m;
}

const NetOptions& net_options(ModelRole kind, const TrainOptions& options) {
  if (kind == ModelRole::kMarker) return options.marker;
  return options.joint;
}

NetSpec make_net_spec(ModelRole kind, const TrainOptions& options, int num_markers,
                      int num_joints) {
  const NetOptions& n = net_options(kind, options);
  NetSpec s;
  if (kind == ModelRole::kMarker) {
    s.arch = detail::learn_net_ops(options.marker.kind).spec_of(options.marker);
    const runtime::MarkerNetOptions in = effective_marker_inputs(options);
    s.inputs = (3 + (in.marker_input_mask ? 1 : 0) + (in.time_since_seen_inputs ? 1 : 0)) *
               num_markers;
  } else {
    s.inputs = 3 * num_markers;
  }
  s.outputs = kind == ModelRole::kMarker ? 3 * num_markers : num_joints;
  s.hidden = n.hidden;
  s.dropout = n.dropout;
  s.activation = n.activation;
  FT_ASSERT(s.dropout.size() == s.hidden.size(), "dropout / hidden size mismatch (validate first)");
  return s;
}

}  // namespace fingertrack::learn
