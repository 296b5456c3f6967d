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

namespace fingertrack {
namespace {

using json = nlohmann::json;
constexpr const char* kFormatTag = "fingertrack-model";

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
// Identity normalization is stored explicitly (0 / 1) so the TorchScript code has no branches.
torch::Tensor norm_tensor(const Eigen::VectorXf& v, int n, float identity) {
  return v.size() ? to_tensor(v) : torch::full({n}, identity, torch::kFloat32);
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
// Loaded 0 / 1 vectors become "identity" again so that the round trip is exact.
Eigen::VectorXf norm_from(const torch::Tensor& t, float identity, const std::string& where,
                          const std::string& name) {
  Eigen::VectorXf v = vector_from(t, where, name);
  if ((v.array() == identity).all()) return {};
  return v;
}

std::string net_source(const std::string& method, const std::string& prefix, const Mlp& net) {
  std::ostringstream s;
  s << "def " << method << "(self, x: Tensor) -> Tensor:\n";
  s << "    h = (x - self." << prefix << "_in_mean) / self." << prefix << "_in_std\n";
  for (size_t i = 0; i < net.layers.size(); ++i) {
    const std::string W = "self." + prefix + "_W" + std::to_string(i);
    const std::string b = "self." + prefix + "_b" + std::to_string(i);
    const std::string lin = "torch.addmm(" + b + ", h, " + W + ".t())";
    if (net.layers[i].activation == Activation::kRelu)
      s << "    h = torch.relu(" << lin << ")\n";
    else
      s << "    h = " << lin << "\n";
  }
  s << "    return h * self." << prefix << "_out_std + self." << prefix << "_out_mean\n";
  return s.str();
}

void register_net(torch::jit::Module& m, const std::string& prefix, const Mlp& net,
                  const Normalization& norm) {
  for (size_t i = 0; i < net.layers.size(); ++i) {
    m.register_parameter(prefix + "_W" + std::to_string(i), to_tensor(net.layers[i].W), false);
    m.register_parameter(prefix + "_b" + std::to_string(i), to_tensor(net.layers[i].b), false);
  }
  m.register_buffer(prefix + "_in_mean", norm_tensor(norm.input_mean, net.inputs(), 0.0f));
  m.register_buffer(prefix + "_in_std", norm_tensor(norm.input_std, net.inputs(), 1.0f));
  m.register_buffer(prefix + "_out_mean", norm_tensor(norm.output_mean, net.outputs(), 0.0f));
  m.register_buffer(prefix + "_out_std", norm_tensor(norm.output_std, net.outputs(), 1.0f));
}

json net_json(const Mlp& net) {
  json sizes = json::array(), acts = json::array();
  sizes.push_back(net.inputs());
  for (const DenseLayer& l : net.layers) {
    sizes.push_back(l.W.rows());
    acts.push_back(to_string(l.activation));
  }
  return json{{"sizes", sizes}, {"activations", acts}, {"describe", net.describe()}};
}

json metadata_json(const ModelBundle& b) {
  json tmpl = json::array();
  for (int m = 0; m < b.template_H.cols(); ++m)
    tmpl.push_back({b.template_H(0, m), b.template_H(1, m), b.template_H(2, m)});
  return json{
      {"format", kFormatTag},
      {"format_version", b.format_version},
      {"hand", b.hand},
      {"marker_names", b.marker_names},
      {"alignment_markers", b.alignment_markers},
      {"template_H", tmpl},
      {"joint_names", b.joint_names},
      {"marker_options",
       {{"marker_input_mask", b.marker_options.marker_input_mask},
        {"align_on_all_visible", b.marker_options.align_on_all_visible}}},
      {"marker_net", net_json(b.marker_net)},
      {"joint_net", b.has_joints() ? net_json(b.joint_net) : json(nullptr)},
      {"units", {{"length", b.length_unit}, {"angle", b.angle_unit}}},
      {"dataset", b.dataset},
      {"created_by", b.created_by},
      {"methods",
       b.has_joints()
           ? json{{"predict_markers", "[B, 3M] (+ [B, M] mask) object space, occluded = 0 -> [B, 3M]"},
                  {"predict_joints", "[B, 3M] aligned on the alignment markers -> [B, J] radians"},
                  {"forward", "predict_joints(predict_markers(x))"}}
           : json{{"predict_markers", "[B, 3M] (+ [B, M] mask) object space, occluded = 0 -> [B, 3M]"},
                  {"forward", "predict_markers(x) (marker-only model: no joint net)"}}},
  };
}

c10::List<std::string> string_list(const std::vector<std::string>& v) {
  c10::List<std::string> l;
  for (const std::string& s : v) l.push_back(s);
  return l;
}

template <typename T>
T json_get(const json& j, const char* key, const std::string& where) {
  FT_CHECK_INPUT(j.contains(key), where, "metadata.json has no '", key, "'");
  try {
    return j.at(key).get<T>();
  } catch (const json::exception& e) {
    throw InputError(where, std::string("metadata.json field '") + key + "': " + e.what());
  }
}

Mlp load_net(const torch::jit::Module& m, const json& meta, const std::string& prefix,
             const std::string& where) {
  const auto acts = json_get<std::vector<std::string>>(meta, "activations", where);
  Mlp net;
  for (size_t i = 0; i < acts.size(); ++i) {
    const std::string W = prefix + "_W" + std::to_string(i), b = prefix + "_b" + std::to_string(i);
    FT_CHECK_INPUT(m.hasattr(W) && m.hasattr(b), where, "the module has no parameter ", W,
                   " / ", b, " although the metadata lists ", acts.size(), " layers");
    DenseLayer l;
    l.W = matrix_from(m.attr(W).toTensor(), where, W);
    l.b = vector_from(m.attr(b).toTensor(), where, b);
    l.activation = parse_activation(acts[i], where);
    net.layers.push_back(std::move(l));
  }
  return net;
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

// The generated TorchScript and the Eigen pass must agree; a file whose code does not match
// its metadata (hand-edited, other tool) is refused instead of tracking differently.
void check_methods_agree(torch::jit::Module& m, const ModelBundle& b, const std::string& where) {
  torch::NoGradGuard no_grad;
  const int n_in = b.marker_net_inputs();
  Eigen::VectorXf x(n_in);
  for (int i = 0; i < n_in; ++i) x[i] = 0.05f * std::sin(0.7f * float(i) + 0.3f);
  struct Check {
    const char* method;
    const Mlp* net;
    const Normalization* norm;
    Eigen::VectorXf in;
  };
  Eigen::VectorXf xj = x.head(3 * b.num_markers());
  std::vector<Check> checks = {Check{"predict_markers", &b.marker_net, &b.marker_norm, x}};
  if (b.has_joints()) checks.push_back(Check{"predict_joints", &b.joint_net, &b.joint_norm, xj});
  for (const Check& c : checks) {
    const Eigen::VectorXf expect = mlp_forward(*c.net, *c.norm, c.in);
    torch::Tensor t = to_tensor(Eigen::MatrixXf(c.in.transpose()));
    torch::Tensor y;
    try {
      y = m.get_method(c.method)({t}).toTensor().contiguous();
    } catch (const std::exception& e) {
      throw InputError(where, std::string("method ") + c.method + " fails: " + e.what());
    }
    FT_CHECK_INPUT(y.numel() == expect.size(), where, c.method, " returns ", y.numel(),
                   " values, the metadata says ", expect.size());
    const float* yp = y.data_ptr<float>();
    FT_CHECK_INPUT(expect.allFinite(), where, c.method,
                   " gives non-finite outputs on a small test input: its weights or normalization overflow");
    const float scale = 1.0f + expect.cwiseAbs().maxCoeff();
    for (int i = 0; i < expect.size(); ++i)
      FT_CHECK_INPUT(std::abs(yp[i] - expect[i]) <= 1e-4f * scale, where, c.method,
                     " disagrees with the weights and activations in the metadata (output ",
                     i, ": ", yp[i], " vs ", expect[i], ")");
  }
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
  FT_CHECK_INPUT(b.format_version == kModelFormatVersion, path, "model format version ",
                 b.format_version, " is not supported (this build reads version ",
                 kModelFormatVersion, ")");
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
  b.marker_net = load_net(m, meta["marker_net"], "marker", path);
  if (!meta["joint_net"].is_null()) {  // null: a marker-only model
    b.joint_net = load_net(m, meta["joint_net"], "joint", path);
    b.joint_norm = load_norm(m, "joint", path);
  }
  b.marker_norm = load_norm(m, "marker", path);
  b.validate(path);
  check_methods_agree(m, b, path);
  return b;
}

}  // namespace

void save_model_file(const std::string& path, const ModelBundle& b) {
  b.validate(path);
  torch::jit::Module m("FingertrackModel");
  register_net(m, "marker", b.marker_net, b.marker_norm);
  if (b.has_joints()) register_net(m, "joint", b.joint_net, b.joint_norm);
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
  m.register_attribute("length_unit", c10::StringType::get(), b.length_unit);
  m.register_attribute("angle_unit", c10::StringType::get(), b.angle_unit);
  const std::string src =
      b.has_joints() ? net_source("predict_markers", "marker", b.marker_net) + "\n" +
                           net_source("predict_joints", "joint", b.joint_net) + "\n" +
                           "def forward(self, x: Tensor) -> Tensor:\n"
                           "    return self.predict_joints(self.predict_markers(x))\n"
                     : net_source("predict_markers", "marker", b.marker_net) + "\n" +
                           "def forward(self, x: Tensor) -> Tensor:\n"
                           "    return self.predict_markers(x)\n";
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
