// ModelBundle <-> one TorchScript file. The module is built directly as a torch::jit::Module
// (the C++ frontend cannot script torch::nn modules): weights as parameters, normalization and
// template as buffers, metadata as attributes, forward methods from generated source.
#include <torch/script.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/runtime/model_bundle.h"
#include "model_file_util.h"
#include "net_kind.h"

namespace fingertrack {
namespace detail {

torch::Tensor to_tensor(const Eigen::MatrixXf& m) {  // row-major [rows, cols] copy
  torch::Tensor t = torch::empty({m.rows(), m.cols()}, torch::kFloat32);
  auto a = t.accessor<float, 2>();
  for (int64_t r = 0; r < m.rows(); ++r)
    for (int64_t c = 0; c < m.cols(); ++c) a[r][c] = m(r, c);
  return t;
}
torch::Tensor to_tensor(const Eigen::VectorXf& v) {
  torch::Tensor t = torch::empty({v.size()}, torch::kFloat32);
  std::copy(v.data(), v.data() + v.size(), t.data_ptr<float>());
  return t;
}

Eigen::MatrixXf matrix_from(const torch::Tensor& t0, const std::string& where,
                            const std::string& name) {
  FT_CHECK_INPUT(t0.dim() == 2, where, name, " has ", t0.dim(), " dimensions, expected 2");
  const torch::Tensor t = t0.to(torch::kFloat32).contiguous();
  Eigen::MatrixXf m(t.size(0), t.size(1));
  auto a = t.accessor<float, 2>();
  for (int64_t r = 0; r < m.rows(); ++r)
    for (int64_t c = 0; c < m.cols(); ++c) m(r, c) = a[r][c];
  return m;
}
Eigen::VectorXf vector_from(const torch::Tensor& t0, const std::string& where,
                            const std::string& name) {
  FT_CHECK_INPUT(t0.dim() == 1, where, name, " has ", t0.dim(), " dimensions, expected 1");
  const torch::Tensor t = t0.to(torch::kFloat32).contiguous();
  Eigen::VectorXf v(t.size(0));
  std::copy(t.data_ptr<float>(), t.data_ptr<float>() + v.size(), v.data());
  return v;
}

torch::Tensor module_tensor(const torch::jit::Module& m, const std::string& name,
                            const std::string& where) {
  FT_CHECK_INPUT(m.hasattr(name), where, "the module has no parameter ", name);
  return m.attr(name).toTensor();
}

void expect_close(const torch::Tensor& y0, const Eigen::VectorXf& expect, const std::string& what,
                  const std::string& where) {
  const torch::Tensor y = y0.to(torch::kFloat32).contiguous();
  FT_CHECK_INPUT(y.numel() == expect.size(), where, what, " returns ", y.numel(),
                 " values, the metadata says ", expect.size());
  FT_CHECK_INPUT(expect.allFinite(), where, what,
                 " gives non-finite outputs on a small test input: its weights or normalization overflow");
  const float* yp = y.data_ptr<float>();
  const float scale = 1.0f + expect.cwiseAbs().maxCoeff();
  for (int i = 0; i < expect.size(); ++i)
    FT_CHECK_INPUT(std::abs(yp[i] - expect[i]) <= 1e-4f * scale, where, what,
                   " disagrees with the weights and activations in the metadata (output ", i,
                   ": ", yp[i], " vs ", expect[i], ")");
}

}  // namespace detail

namespace {

using namespace detail;
constexpr const char* kFormatTag = "fingertrack-model";

// Identity normalization is stored explicitly (0 / 1) so the TorchScript code has no branches.
torch::Tensor norm_tensor(const Eigen::VectorXf& v, int n, float identity) {
  return v.size() ? to_tensor(v) : torch::full({n}, identity, torch::kFloat32);
}

// Loaded 0 / 1 vectors become "identity" again so that the round trip is exact.
Eigen::VectorXf norm_from(const torch::Tensor& t, float identity, const std::string& where,
                          const std::string& name) {
  Eigen::VectorXf v = vector_from(t, where, name);
  if ((v.array() == identity).all()) return {};
  return v;
}

void register_norm(torch::jit::Module& m, const std::string& prefix, const Normalization& norm,
                   int inputs, int outputs) {
  m.register_buffer(prefix + "_in_mean", norm_tensor(norm.input_mean, inputs, 0.0f));
  m.register_buffer(prefix + "_in_std", norm_tensor(norm.input_std, inputs, 1.0f));
  m.register_buffer(prefix + "_out_mean", norm_tensor(norm.output_mean, outputs, 0.0f));
  m.register_buffer(prefix + "_out_std", norm_tensor(norm.output_std, outputs, 1.0f));
}

Normalization load_norm(const torch::jit::Module& m, const std::string& prefix,
                        const std::string& where) {
  auto get = [&](const std::string& name) {
    FT_CHECK_INPUT(m.hasattr(name), where, "the module has no buffer ", name);
    return m.attr(name).toTensor();
  };
  Normalization n;
  n.input_mean = norm_from(get(prefix + "_in_mean"), 0.0f, where, prefix + "_in_mean");
  n.input_std = norm_from(get(prefix + "_in_std"), 1.0f, where, prefix + "_in_std");
  n.output_mean = norm_from(get(prefix + "_out_mean"), 0.0f, where, prefix + "_out_mean");
  n.output_std = norm_from(get(prefix + "_out_std"), 1.0f, where, prefix + "_out_std");
  return n;
}

std::string joint_source(const Mlp& net) {
  return "def predict_joints(self, x: Tensor) -> Tensor:\n"
         "    h = (x - self.joint_in_mean) / self.joint_in_std\n" +
         mlp_script_lines("joint", net, "h") +
         "    return h * self.joint_out_std + self.joint_out_mean\n";
}

json methods_json(const ModelBundle& b, NetContract contract) {
  const std::string x = b.format_version >= 2
                            ? "[B, 3M] (+ [B, M] mask) (+ [B, M] time since seen) object space, occluded = 0"
                            : "[B, 3M] (+ [B, M] mask) object space, occluded = 0";
  json j;
  if (contract == NetContract::kStateless) {
    j["predict_markers"] = x + " -> [B, 3M]";
    j["forward"] = b.has_joints() ? "predict_joints(predict_markers(x))"
                                  : "predict_markers(x) (marker-only model: no joint net)";
  } else {
    j["step"] = "(x " + x + ", state [B, S]) -> (y [B, 3M], state [B, S])";
    j["initial_state"] = "(batch: int) -> zeros [B, S]";
    j["predict_sequence"] = "x [B, T, inputs] -> [B, T, 3M], from the initial state";
    j["forward"] = b.has_joints() ? "x [B, T, inputs] -> predict_joints of every frame [B, T, J]"
                                  : "predict_sequence(x) (marker-only model: no joint net)";
  }
  if (b.has_joints())
    j["predict_joints"] = "[B, 3M] aligned on the alignment markers -> [B, J] radians";
  return j;
}

// Version 1 is the layout of the MLP-only files (kept byte-compatible so that version-1
// readers still open what this build writes with format_version = 1); version 2 adds the
// marker net's kind, contract and state size and the time-since-seen options.
json metadata_json(const ModelBundle& b) {
  const MarkerNetKind& kind = marker_net_kind(b.marker_kind);
  json tmpl = json::array();
  for (int m = 0; m < b.template_H.cols(); ++m)
    tmpl.push_back({b.template_H(0, m), b.template_H(1, m), b.template_H(2, m)});
  json opts = {{"marker_input_mask", b.marker_options.marker_input_mask},
               {"align_on_all_visible", b.marker_options.align_on_all_visible}};
  json meta{
      {"format", kFormatTag},
      {"format_version", b.format_version},
      {"hand", b.hand},
      {"marker_names", b.marker_names},
      {"alignment_markers", b.alignment_markers},
      {"template_H", tmpl},
      {"joint_names", b.joint_names},
      {"marker_net", kind.metadata(b)},
      {"joint_net", b.has_joints() ? mlp_json(b.joint_net) : json(nullptr)},
      {"units", {{"length", b.length_unit}, {"angle", b.angle_unit}}},
      {"dataset", b.dataset},
      {"created_by", b.created_by},
      {"methods", methods_json(b, kind.contract())},
  };
  if (b.format_version >= 2) {
    opts["time_since_seen_inputs"] = b.marker_options.time_since_seen_inputs;
    opts["time_since_seen_cap_s"] = b.marker_options.time_since_seen_cap_s;
    opts["hold_hidden_inputs"] = b.marker_options.hold_hidden_inputs;
    meta["marker_kind"] = kind.name();
    meta["marker_contract"] = to_string(kind.contract());
    meta["marker_state_size"] = b.marker_state_size();
  }
  meta["marker_options"] = opts;
  return meta;
}

c10::List<std::string> string_list(const std::vector<std::string>& v) {
  c10::List<std::string> l;
  for (const std::string& s : v) l.push_back(s);
  return l;
}

// The generated TorchScript and the Eigen pass must agree; a file whose code does not match
// its metadata (hand-edited, other tool) is refused instead of tracking differently.
void check_methods_agree(torch::jit::Module& m, const ModelBundle& b, const std::string& where) {
  marker_net_kind(b.marker_kind).check_script(m, b, where);
  if (!b.has_joints()) return;
  torch::NoGradGuard no_grad;
  Eigen::VectorXf x(3 * b.num_markers());
  for (int i = 0; i < x.size(); ++i) x[i] = 0.05f * std::sin(0.7f * float(i) + 0.3f);
  torch::Tensor y;
  try {
    y = m.get_method("predict_joints")({to_tensor(Eigen::MatrixXf(x.transpose()))}).toTensor();
  } catch (const std::exception& e) {
    std::string what = e.what();
    throw InputError(where, "method predict_joints fails: " + what.substr(0, what.find('\n')));
  }
  expect_close(y, mlp_forward(b.joint_net, b.joint_norm, x), "predict_joints", where);
}

// The bundle described by a loaded module and its extra files.
ModelBundle bundle_from_module(torch::jit::Module& m, torch::jit::ExtraFilesMap& extra,
                               const std::string& path) {
  const std::string& meta_text = extra["metadata.json"];
  FT_CHECK_INPUT(!meta_text.empty(), path,
                 "a TorchScript file but not a fingertrack export (no metadata.json inside)");
  json meta;
  try {
    meta = json::parse(meta_text);
  } catch (const json::exception& e) {
    throw InputError(path, std::string("metadata.json is not valid JSON: ") + e.what());
  }
  FT_CHECK_INPUT(meta.is_object() && meta.value("format", "") == kFormatTag, path,
                 "not a fingertrack export (metadata.json format is not '", kFormatTag, "')");
  ModelBundle b;
  b.format_version = json_get<int>(meta, "format_version", path);
  FT_CHECK_INPUT(b.format_version >= 1 && b.format_version <= kModelFormatVersion, path,
                 "model format version ", b.format_version,
                 " is not supported (this build reads versions 1 to ", kModelFormatVersion, ")");
  b.hand = json_get<std::string>(meta, "hand", path);
  b.marker_names = json_get<std::vector<std::string>>(meta, "marker_names", path);
  b.joint_names = json_get<std::vector<std::string>>(meta, "joint_names", path);
  b.alignment_markers = json_get<std::vector<int>>(meta, "alignment_markers", path);
  const auto tmpl = json_get<std::vector<std::vector<float>>>(meta, "template_H", path);
  b.template_H.resize(3, Eigen::Index(tmpl.size()));
  for (size_t i = 0; i < tmpl.size(); ++i) {
    FT_CHECK_INPUT(tmpl[i].size() == 3, path, "template_H entry ", i, " has ", tmpl[i].size(),
                   " values, expected 3");
    for (int k = 0; k < 3; ++k) b.template_H(k, Eigen::Index(i)) = tmpl[i][k];
  }
  const json opts = meta.value("marker_options", json::object());
  b.marker_options.marker_input_mask = opts.value("marker_input_mask", false);
  b.marker_options.align_on_all_visible = opts.value("align_on_all_visible", true);
  const json units = meta.value("units", json::object());
  b.length_unit = units.value("length", "");
  b.angle_unit = units.value("angle", "");
  b.dataset = extra["dataset.txt"];
  b.created_by = meta.value("created_by", "");
  b.hand_model = extra["hand_model.toml"];
  b.train_config = extra["train_config.toml"];
  FT_CHECK_INPUT(meta.contains("marker_net") && meta.contains("joint_net"), path,
                 "metadata.json lacks marker_net / joint_net");
  int state_size = 0;
  if (b.format_version >= 2) {
    b.marker_options.time_since_seen_inputs = opts.value("time_since_seen_inputs", false);
    b.marker_options.time_since_seen_cap_s =
        opts.value("time_since_seen_cap_s", MarkerNetOptions{}.time_since_seen_cap_s);
    b.marker_options.hold_hidden_inputs = opts.value("hold_hidden_inputs", false);
    b.marker_kind = parse_net_kind(json_get<std::string>(meta, "marker_kind", path), path);
    const std::string contract = json_get<std::string>(meta, "marker_contract", path);
    const MarkerNetKind& kind = marker_net_kind(b.marker_kind);
    FT_CHECK_INPUT(contract == to_string(kind.contract()), path, "marker_contract \"", contract,
                   "\" does not match marker_kind \"", kind.name(), "\" (its contract is \"",
                   to_string(kind.contract()), "\")");
    state_size = json_get<int>(meta, "marker_state_size", path);
  }  // version 1: an MLP, stateless, no time inputs (the defaults)
  const MarkerNetKind& kind = marker_net_kind(b.marker_kind);
  kind.load(m, meta["marker_net"], &b, path);
  b.marker_norm = load_norm(m, "marker", path);
  if (!meta["joint_net"].is_null()) {  // null: a marker-only model
    b.joint_net = load_mlp(m, meta["joint_net"], "joint", path);
    b.joint_norm = load_norm(m, "joint", path);
  }
  b.validate(path);
  FT_CHECK_INPUT(state_size == b.marker_state_size(), path, "metadata.json marker_state_size is ",
                 state_size, " but the ", kind.name(), " marker net's state has ",
                 b.marker_state_size(), " floats");
  check_methods_agree(m, b, path);
  return b;
}

}  // namespace

void save_model_file(const std::string& path, const ModelBundle& b) {
  b.validate(path);
  const MarkerNetKind& kind = marker_net_kind(b.marker_kind);
  torch::jit::Module m("FingertrackModel");
  kind.save_parameters(m, b);
  register_norm(m, "marker", b.marker_norm, b.marker_net_inputs(), 3 * b.num_markers());
  if (b.has_joints()) {
    register_mlp(m, "joint", b.joint_net);
    register_norm(m, "joint", b.joint_norm, 3 * b.num_markers(), b.num_joints());
  }
  m.register_buffer("template_H", to_tensor(Eigen::MatrixXf(b.template_H)));
  m.register_attribute("training", c10::BoolType::get(), false);
  m.register_attribute("fingertrack_format_version", c10::IntType::get(),
                       int64_t(b.format_version));
  m.register_attribute("hand", c10::StringType::get(), b.hand);
  m.register_attribute("marker_names", c10::ListType::ofStrings(), string_list(b.marker_names));
  m.register_attribute("joint_names", c10::ListType::ofStrings(), string_list(b.joint_names));
  c10::List<int64_t> align;
  for (int a : b.alignment_markers) align.push_back(a);
  m.register_attribute("alignment_markers", c10::ListType::ofInts(), align);
  m.register_attribute("marker_input_mask", c10::BoolType::get(),
                       b.marker_options.marker_input_mask);
  if (b.format_version >= 2) {
    m.register_attribute("marker_kind", c10::StringType::get(), std::string(kind.name()));
    m.register_attribute("marker_state_size", c10::IntType::get(), int64_t(b.marker_state_size()));
    m.register_attribute("time_since_seen_inputs", c10::BoolType::get(),
                         b.marker_options.time_since_seen_inputs);
    m.register_attribute("time_since_seen_cap_s", c10::FloatType::get(),
                         double(b.marker_options.time_since_seen_cap_s));
    m.register_attribute("hold_hidden_inputs", c10::BoolType::get(),
                         b.marker_options.hold_hidden_inputs);
  }
  m.register_attribute("length_unit", c10::StringType::get(), b.length_unit);
  m.register_attribute("angle_unit", c10::StringType::get(), b.angle_unit);
  std::string src = kind.script(b);
  if (b.has_joints()) src += "\n" + joint_source(b.joint_net);
  // A failed define() leaves the module unusable; it is discarded with the exception.
  try {
    m.define(src);
  } catch (const std::exception& e) {
    FT_ASSERT(false, "generated TorchScript does not compile: ", e.what(), "\n", src);
  }
  torch::jit::ExtraFilesMap extra{{"metadata.json", metadata_json(b).dump(2)},
                                  {"hand_model.toml", b.hand_model},
                                  {"train_config.toml", b.train_config},
                                  {"dataset.txt", b.dataset}};
  AtomicOutput out(path);
  try {
    m.save(out.temp_path(), extra);
  } catch (const std::exception& e) {
    throw InputError(path, std::string("cannot write the model: ") + e.what());
  }
  out.commit();
}

ModelBundle load_model_file(const std::string& path) {
  FT_CHECK_INPUT(path_exists(path), path, "model file does not exist");
  torch::jit::ExtraFilesMap extra{{"metadata.json", ""},
                                  {"hand_model.toml", ""},
                                  {"train_config.toml", ""},
                                  {"dataset.txt", ""}};
  torch::jit::Module m;
  try {
    m = torch::jit::load(path, torch::kCPU, extra);
  } catch (const std::exception& e) {
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    throw InputError(path, "not a TorchScript model file (expected a fingertrack export): " + what);
  }
  m.eval();
  // json::value() / get() and torch's attr().toTensor() throw their own exception types on a
  // field of the wrong type: that is a damaged file (InputError), not a bug in fingertrack.
  try {
    return bundle_from_module(m, extra, path);
  } catch (const json::exception& e) {
    throw InputError(path, std::string("metadata.json has a field of the wrong type: ") + e.what());
  } catch (const c10::Error& e) {
    std::string what = e.what();
    throw InputError(path, "unexpected module content: " + what.substr(0, what.find('\n')));
  }
}

}  // namespace fingertrack
