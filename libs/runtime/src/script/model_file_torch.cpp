// The TorchScript side of model files (fingertrack::runtime_script, links libtorch): writing
// the module (the C++ frontend cannot script torch::nn modules, so it is built directly: the
// tensors of model_file_parts as parameters / buffers, metadata as attributes, the methods
// from generated source), reading a file through torch::jit::load (files written before
// weights.bin existed), and the checks that need the interpreter.
#include <torch/script.h>

#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/script_model.h"
#include "../net_kind.h"
#include "../zip_reader.h"
#include "script_util.h"

namespace fingertrack::runtime {
namespace detail {

torch::Tensor torch_tensor(const Eigen::MatrixXf& m) {
  torch::Tensor t = torch::empty({m.rows(), m.cols()}, torch::kFloat32);
  auto a = t.accessor<float, 2>();
  for (int64_t r = 0; r < m.rows(); ++r)
    for (int64_t c = 0; c < m.cols(); ++c) a[r][c] = m(r, c);
  return t;
}

torch::Tensor torch_tensor(const NamedTensor& t) {
  return torch::from_blob(const_cast<float*>(t.data.data()), t.shape, torch::kFloat32).clone();
}

NamedTensor named_tensor(const torch::Tensor& t0) {
  const torch::Tensor t = t0.to(torch::kFloat32).contiguous();
  NamedTensor n;
  n.shape = t.sizes().vec();
  n.data.assign(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
  return n;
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

c10::List<std::string> string_list(const std::vector<std::string>& v) {
  c10::List<std::string> l;
  for (const std::string& s : v) l.push_back(s);
  return l;
}

std::string first_line(const std::exception& e) {
  const std::string what = e.what();
  return what.substr(0, what.find('\n'));
}

// torch::jit::load with the extra text files; InputError naming the file when it is no
// TorchScript archive.
torch::jit::Module load_module(const std::string& path, torch::jit::ExtraFilesMap* extra) {
  FT_CHECK_INPUT(core::path_exists(path), path, "model file does not exist");
  torch::jit::Module m;
  try {
    m = torch::jit::load(path, torch::kCPU, *extra);
  } catch (const std::exception& e) {
    throw core::InputError(path, "not a TorchScript model file (expected a fingertrack export): " +
                               first_line(e));
  }
  m.eval();
  return m;
}

// json and c10 throw their own exception types on a field of the wrong type or unexpected
// module content: that is a damaged file (InputError), not a bug in fingertrack.
template <typename F>
auto as_input_errors(const std::string& path, F&& f) {
  try {
    return f();
  } catch (const json::exception& e) {
    throw core::InputError(path, std::string("metadata.json has a field of the wrong type: ") + e.what());
  } catch (const c10::Error& e) {
    throw core::InputError(path, "unexpected module content: " + first_line(e));
  }
}

}  // namespace

void save_model_file(const std::string& path, const ModelBundle& b) {
  b.validate(path);
  const MarkerNetOps& kind = marker_net_ops(b.marker_kind());
  const ModelFileParts parts = model_file_parts(b);
  torch::jit::Module m("FingertrackModel");
  for (const auto& [name, t] : parts.tensors.items())
    m.register_parameter(name, torch_tensor(t), t.buffer);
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
  // A failed define() leaves the module unusable; it is discarded with the exception.
  try {
    m.define(parts.script);
  } catch (const std::exception& e) {
    FT_ASSERT(false, "generated TorchScript does not compile: ", e.what(), "\n", parts.script);
  }
  torch::jit::ExtraFilesMap extra{{"metadata.json", parts.metadata.dump(2)},
                                  {kWeightsEntry, parts.weights_bin}};
  for (const auto& [name, text] : parts.extra) extra[name] = text;
  core::AtomicOutput out(path);
  try {
    m.save(out.temp_path(), extra);
  } catch (const std::exception& e) {
    throw core::InputError(path, std::string("cannot write the model: ") + e.what());
  }
  out.commit();
}

ModelBundle load_model_file_torch(const std::string& path) {
  torch::jit::ExtraFilesMap extra{{"metadata.json", ""}};
  for (const char* name : kExtraTextFiles) extra[name] = "";
  torch::jit::Module m = load_module(path, &extra);
  return as_input_errors(path, [&] {
    const json meta = parse_metadata(extra["metadata.json"], path);
    TensorSet tensors;
    for (const auto& p : m.named_parameters(false)) tensors.register_parameter(p.name, named_tensor(p.value), false);
    for (const auto& p : m.named_buffers(false)) tensors.register_buffer(p.name, named_tensor(p.value));
    std::map<std::string, std::string> texts;
    for (const char* name : kExtraTextFiles) texts[name] = extra[name];
    ModelBundle b = bundle_from_parts(meta, tensors, texts, path);
    check_methods_agree(m, b, path);
    return b;
  });
}

bool model_file_has_plain_weights(const std::string& path) {
  FT_CHECK_INPUT(core::path_exists(path), path, "model file does not exist");
  const std::string bytes = core::read_text_file(path);
  try {
    const ZipReader zip(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), path);
    return zip.find_torch_extra(kWeightsEntry) != nullptr;
  } catch (const core::InputError& e) {
    const std::string what = e.what();
    throw core::InputError(path, "not a TorchScript model file (expected a fingertrack export): " +
                               what.substr(std::min(what.size(), path.size() + 2)));
  }
}

ModelBundle check_model_file(const std::string& path) {
  const ModelBundle b = load_model_file(path);
  torch::jit::ExtraFilesMap extra;
  torch::jit::Module m = load_module(path, &extra);
  as_input_errors(path, [&] {
    // Every tensor the runtime reads must be the module's, value for value.
    const ModelFileParts parts = model_file_parts(b);
    for (const auto& [name, t] : parts.tensors.items()) {
      FT_CHECK_INPUT(m.hasattr(name) && m.attr(name).isTensor(), path,
                     "weights.bin holds tensor ", name, " but the TorchScript module does not");
      const NamedTensor s = named_tensor(m.attr(name).toTensor());
      FT_CHECK_INPUT(s.shape == t.shape && s.data == t.data, path, "weights.bin tensor ", name,
                     " differs from the TorchScript module's");
    }
    check_methods_agree(m, b, path);
    return 0;
  });
  return b;
}

}  // namespace fingertrack::runtime
