// ModelBundle <-> the parts of one model file, and the runtime's reader of that file. Torch-free:
// the archive is read with zip_reader.h (metadata.json + weights.bin + the extra text files);
// the TorchScript writer (script/model_file_torch.cpp) writes the same parts into the module.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string_view>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/runtime/model_bundle.h"
#include "model_file_util.h"
#include "net_kind.h"
#include "zip_reader.h"

namespace fingertrack::runtime {
namespace detail {

int64_t NamedTensor::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

void TensorSet::register_parameter(const std::string& name, NamedTensor t, bool is_buffer) {
  FT_ASSERT(!name.empty() && index_.count(name) == 0, "tensor '", name, "' registered twice");
  FT_ASSERT(t.numel() == int64_t(t.data.size()), "tensor '", name, "' has ", t.data.size(),
            " values for its shape");
  t.buffer = is_buffer;
  index_[name] = items_.size();
  items_.emplace_back(name, std::move(t));
}

const NamedTensor* TensorSet::find(const std::string& name) const {
  const auto it = index_.find(name);
  return it == index_.end() ? nullptr : &items_[it->second].second;
}

NamedTensor to_tensor(const Eigen::MatrixXf& m) {
  NamedTensor t;
  t.shape = {m.rows(), m.cols()};
  t.data.resize(size_t(m.size()));
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) t.data[size_t(r * m.cols() + c)] = m(r, c);
  return t;
}
NamedTensor to_tensor(const Eigen::VectorXf& v) {
  NamedTensor t;
  t.shape = {v.size()};
  t.data.assign(v.data(), v.data() + v.size());
  return t;
}

Eigen::MatrixXf matrix_from(const NamedTensor& t, const std::string& where, const std::string& name) {
  FT_CHECK_INPUT(t.shape.size() == 2, where, name, " has ", t.shape.size(), " dimensions, expected 2");
  Eigen::MatrixXf m(t.shape[0], t.shape[1]);
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) m(r, c) = t.data[size_t(r * m.cols() + c)];
  return m;
}
Eigen::VectorXf vector_from(const NamedTensor& t, const std::string& where, const std::string& name) {
  FT_CHECK_INPUT(t.shape.size() == 1, where, name, " has ", t.shape.size(), " dimensions, expected 1");
  return Eigen::Map<const Eigen::VectorXf>(t.data.data(), Eigen::Index(t.data.size()));
}

const NamedTensor& module_tensor(const TensorSet& m, const std::string& name, const std::string& where) {
  const NamedTensor* t = m.find(name);
  FT_CHECK_INPUT(t != nullptr, where, "the module has no parameter ", name);
  return *t;
}

}  // namespace detail

namespace {

using namespace detail;
constexpr const char* kFormatTag = "fingertrack-model";

// Identity normalization is stored explicitly (0 / 1) so the TorchScript code has no branches.
NamedTensor norm_tensor(const Eigen::VectorXf& v, int n, float identity) {
  return v.size() ? to_tensor(v) : to_tensor(Eigen::VectorXf(Eigen::VectorXf::Constant(n, identity)));
}

// Loaded 0 / 1 vectors become "identity" again so that the round trip is exact.
Eigen::VectorXf norm_from(const NamedTensor& t, float identity, const std::string& where,
                          const std::string& name) {
  Eigen::VectorXf v = vector_from(t, where, name);
  if ((v.array() == identity).all()) return {};
  return v;
}

void register_norm(TensorSet& m, const std::string& prefix, const Normalization& norm, int inputs,
                   int outputs) {
  m.register_buffer(prefix + "_in_mean", norm_tensor(norm.input_mean, inputs, 0.0f));
  m.register_buffer(prefix + "_in_std", norm_tensor(norm.input_std, inputs, 1.0f));
  m.register_buffer(prefix + "_out_mean", norm_tensor(norm.output_mean, outputs, 0.0f));
  m.register_buffer(prefix + "_out_std", norm_tensor(norm.output_std, outputs, 1.0f));
}

Normalization load_norm(const TensorSet& m, const std::string& prefix, const std::string& where) {
  auto get = [&](const std::string& name) {
    FT_CHECK_INPUT(m.hasattr(name), where, "the module has no buffer ", name);
    return *m.find(name);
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
  const MarkerNetOps& kind = marker_net_ops(b.marker_kind());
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
  if (b.classical_blend.enabled()) {
    const ClassicalBlend& cb = b.classical_blend;
    json alpha = json::array();
    for (Eigen::Index m = 0; m < cb.alpha.rows(); ++m) {
      json row = json::array();
      for (Eigen::Index c = 0; c < cb.alpha.cols(); ++c) row.push_back(cb.alpha(m, c));
      alpha.push_back(row);
    }
    meta["classical_blend"] = {{"edges_s", cb.edges_s},
                               {"deformation_edges_m", cb.deformation_edges_m},
                               {"disagreement_edges_m", cb.disagreement_edges_m},
                               {"alpha", alpha},
                               {"rule", "hidden marker = classical + alpha[marker][cell] * "
                                        "(network - classical); see model_bundle.h"}};
  }
  return meta;
}

bool host_is_little_endian() {
  const uint32_t one = 1;
  uint8_t first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

void copy_floats_le(const char* src, size_t n, float* dst) {
  std::memcpy(dst, src, 4 * n);
  if (host_is_little_endian()) return;
  for (size_t i = 0; i < n; ++i) {
    uint8_t b[4];
    std::memcpy(b, dst + i, 4);
    std::swap(b[0], b[3]);
    std::swap(b[1], b[2]);
    std::memcpy(dst + i, b, 4);
  }
}

// weights.bin: the tensors' float32 values, little-endian, row-major, one after the other in
// the order of the index (no padding); the index says each one's name, shape and byte offset.
void encode_weights(const TensorSet& t, std::string* bin, json* index) {
  json tensors = json::array();
  bin->clear();
  for (const auto& [name, x] : t.items()) {
    tensors.push_back({{"name", name},
                       {"shape", x.shape},
                       {"offset", bin->size()},
                       {"buffer", x.buffer}});
    const size_t at = bin->size();
    bin->resize(at + 4 * x.data.size());
    copy_floats_le(reinterpret_cast<const char*>(x.data.data()), x.data.size(),
                   reinterpret_cast<float*>(bin->data() + at));
  }
  *index = {{"entry", kWeightsEntry},
            {"dtype", "float32"},
            {"byte_order", "little"},
            {"layout", "row-major, tensors back to back in this order"},
            {"bytes", bin->size()},
            {"tensors", tensors}};
}

}  // namespace

namespace detail {

ModelFileParts model_file_parts(const ModelBundle& b) {
  const MarkerNetOps& kind = marker_net_ops(b.marker_kind());
  ModelFileParts p;
  TensorSet& m = p.tensors;
  kind.save_parameters(m, b);
  register_norm(m, "marker", b.marker_norm, b.marker_net_inputs(), 3 * b.num_markers());
  if (b.has_joints()) {
    register_mlp(m, "joint", b.joint_net);
    register_norm(m, "joint", b.joint_norm, 3 * b.num_markers(), b.num_joints());
  }
  m.register_buffer("template_H", to_tensor(Eigen::MatrixXf(b.template_H)));
  p.metadata = metadata_json(b);
  encode_weights(m, &p.weights_bin, &p.metadata["weights"]);
  p.extra = {{"hand_model.toml", b.hand_model},
             {"train_config.toml", b.train_config},
             {"dataset.txt", b.dataset}};
  p.script = kind.script(b);
  if (b.has_joints()) p.script += "\n" + joint_source(b.joint_net);
  return p;
}

json parse_metadata(const std::string& text, const std::string& where) {
  FT_CHECK_INPUT(!text.empty(), where,
                 "a TorchScript file but not a fingertrack export (no metadata.json inside)");
  json meta;
  try {
    meta = json::parse(text);
  } catch (const json::exception& e) {
    throw core::InputError(where, std::string("metadata.json is not valid JSON: ") + e.what());
  }
  FT_CHECK_INPUT(meta.is_object() && meta.value("format", "") == kFormatTag, where,
                 "not a fingertrack export (metadata.json format is not '", kFormatTag, "')");
  return meta;
}

TensorSet decode_weights(const json& meta, std::string_view bytes, const std::string& where) {
  const json index = json_get<json>(meta, "weights", where);
  FT_CHECK_INPUT(index.is_object(), where, "metadata.json weights is not an object");
  const std::string entry = json_get<std::string>(index, "entry", where);
  FT_CHECK_INPUT(entry == kWeightsEntry && json_get<std::string>(index, "dtype", where) == "float32" &&
                     json_get<std::string>(index, "byte_order", where) == "little",
                 where, "metadata.json weights: expected entry '", kWeightsEntry,
                 "', dtype float32, byte_order little");
  FT_CHECK_INPUT(json_get<uint64_t>(index, "bytes", where) == bytes.size(), where, kWeightsEntry,
                 " has ", bytes.size(), " bytes, metadata.json says ",
                 json_get<uint64_t>(index, "bytes", where));
  const json list = json_get<json>(index, "tensors", where);
  FT_CHECK_INPUT(list.is_array(), where, "metadata.json weights.tensors is not a list");
  TensorSet t;
  uint64_t at = 0;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string name = json_get<std::string>(list[i], "name", where);
    const std::string w = where + ": " + kWeightsEntry + " tensor " + std::to_string(i);
    FT_CHECK_INPUT(!name.empty() && !t.hasattr(name), w, " has an empty or repeated name '", name, "'");
    const auto shape = json_get<std::vector<int64_t>>(list[i], "shape", where);
    FT_CHECK_INPUT(shape.size() >= 1 && shape.size() <= 4, w, " (", name, ") has ", shape.size(),
                   " dimensions (1 to 4 expected)");
    uint64_t n = 1;
    for (int64_t d : shape) {
      FT_CHECK_INPUT(d >= 0 && d <= (int64_t(1) << 31), w, " (", name, ") has a dimension of ", d);
      n *= uint64_t(d);
      FT_CHECK_INPUT(n <= bytes.size() / 4, w, " (", name, ") is larger than ", kWeightsEntry);
    }
    FT_CHECK_INPUT(json_get<uint64_t>(list[i], "offset", where) == at, w, " (", name,
                   ") does not start where the previous one ends (byte ", at, ")");
    FT_CHECK_INPUT(bytes.size() - at >= 4 * n, w, " (", name, ") overruns ", kWeightsEntry);
    NamedTensor x;
    x.shape = shape;
    x.data.resize(size_t(n));
    copy_floats_le(bytes.data() + at, size_t(n), x.data.data());
    at += 4 * n;
    const bool buffer = list[i].contains("buffer") && json_get<bool>(list[i], "buffer", where);
    t.register_parameter(name, std::move(x), buffer);
  }
  FT_CHECK_INPUT(at == bytes.size(), where, kWeightsEntry, " has ", bytes.size() - at,
                 " bytes after its last tensor");
  return t;
}

ModelBundle bundle_from_parts(const json& meta, const TensorSet& tensors,
                              const std::map<std::string, std::string>& extra,
                              const std::string& path) {
  auto text = [&](const char* name) {
    const auto it = extra.find(name);
    return it == extra.end() ? std::string() : it->second;
  };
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
  if (meta.contains("classical_blend")) {
    const json& cb = meta["classical_blend"];
    b.classical_blend.edges_s = json_get<std::vector<float>>(cb, "edges_s", path);
    b.classical_blend.deformation_edges_m =
        json_get<std::vector<float>>(cb, "deformation_edges_m", path);
    b.classical_blend.disagreement_edges_m =
        json_get<std::vector<float>>(cb, "disagreement_edges_m", path);
    const auto alpha = json_get<std::vector<std::vector<float>>>(cb, "alpha", path);
    const size_t cols = alpha.empty() ? 0 : alpha.front().size();
    b.classical_blend.alpha.resize(Eigen::Index(alpha.size()), Eigen::Index(cols));
    for (size_t m = 0; m < alpha.size(); ++m) {
      FT_CHECK_INPUT(alpha[m].size() == cols, path, "classical_blend.alpha row ", m, " has ",
                     alpha[m].size(), " values, row 0 has ", cols);
      for (size_t c = 0; c < cols; ++c)
        b.classical_blend.alpha(Eigen::Index(m), Eigen::Index(c)) = alpha[m][c];
    }
  }
  const json units = meta.value("units", json::object());
  b.length_unit = units.value("length", "");
  b.angle_unit = units.value("angle", "");
  b.dataset = text("dataset.txt");
  b.created_by = meta.value("created_by", "");
  b.hand_model = text("hand_model.toml");
  b.train_config = text("train_config.toml");
  FT_CHECK_INPUT(meta.contains("marker_net") && meta.contains("joint_net"), path,
                 "metadata.json lacks marker_net / joint_net");
  int state_size = 0;
  NetKind marker_kind = NetKind::kMlp;  // version 1: an MLP
  if (b.format_version >= 2) {
    b.marker_options.time_since_seen_inputs = opts.value("time_since_seen_inputs", false);
    b.marker_options.time_since_seen_cap_s =
        opts.value("time_since_seen_cap_s", MarkerNetOptions{}.time_since_seen_cap_s);
    b.marker_options.hold_hidden_inputs = opts.value("hold_hidden_inputs", false);
    marker_kind = parse_net_kind(json_get<std::string>(meta, "marker_kind", path), path);
    const std::string contract = json_get<std::string>(meta, "marker_contract", path);
    const MarkerNetOps& kind = marker_net_ops(marker_kind);
    FT_CHECK_INPUT(contract == to_string(kind.contract()), path, "marker_contract \"", contract,
                   "\" does not match marker_kind \"", kind.name(), "\" (its contract is \"",
                   to_string(kind.contract()), "\")");
    state_size = json_get<int>(meta, "marker_state_size", path);
  }  // version 1: an MLP, stateless, no time inputs (the defaults)
  // Sets b.marker_net to this kind's alternative.
  const MarkerNetOps& kind = marker_net_ops(marker_kind);
  kind.load(tensors, meta["marker_net"], &b, path);
  b.marker_norm = load_norm(tensors, "marker", path);
  if (!meta["joint_net"].is_null()) {  // null: a marker-only model
    b.joint_net = load_mlp(tensors, meta["joint_net"], "joint", path);
    b.joint_norm = load_norm(tensors, "joint", path);
  }
  const NamedTensor* t = tensors.find("template_H");
  FT_CHECK_INPUT(t && matrix_from(*t, path, "template_H") == Eigen::MatrixXf(b.template_H), path,
                 "the template_H tensor differs from metadata.json's template_H");
  b.validate(path);
  FT_CHECK_INPUT(state_size == b.marker_state_size(), path, "metadata.json marker_state_size is ",
                 state_size, " but the ", kind.name(), " marker net's state has ",
                 b.marker_state_size(), " floats");
  return b;
}

}  // namespace detail

ModelBundle load_model_bytes(const void* data, size_t size, const std::string& where) {
  // json::value() / get() throw their own exception types on a field of the wrong type: that
  // is a damaged file (InputError), not a bug in fingertrack.
  try {
    std::optional<ZipReader> zip;
    try {
      zip.emplace(static_cast<const uint8_t*>(data), size, where);
    } catch (const core::InputError& e) {
      const std::string what = e.what();
      throw core::InputError(where, "not a TorchScript model file (expected a fingertrack export): " +
                                  what.substr(std::min(what.size(), where.size() + 2)));
    }
    FT_CHECK_INPUT(!zip->torch_prefix().empty(), where,
                   "not a TorchScript model file (expected a fingertrack export): the zip "
                   "archive's entries share no top-level folder");
    auto entry = [&](const std::string& name) -> std::string_view {
      const ZipEntry* e = zip->find_torch_extra(name);
      return e ? zip->read(*e) : std::string_view();
    };
    const json meta = parse_metadata(std::string(entry("metadata.json")), where);
    FT_CHECK_INPUT(meta.contains("weights") && zip->find_torch_extra(kWeightsEntry), where,
                   "written by an older fingertrack (no plain weights.bin inside, only TorchScript "
                   "tensors): re-export it with this version (`fingertrack export`, or `fingertrack "
                   "inspect OLD.pt --upgrade NEW.pt`)");
    const TensorSet tensors = decode_weights(meta, entry(kWeightsEntry), where);
    std::map<std::string, std::string> extra;
    for (const char* name : kExtraTextFiles) extra[name] = std::string(entry(name));
    return bundle_from_parts(meta, tensors, extra, where);
  } catch (const json::exception& e) {
    throw core::InputError(where, std::string("metadata.json has a field of the wrong type: ") + e.what());
  }
}

ModelBundle load_model_file(const std::string& path) {
  FT_CHECK_INPUT(core::path_exists(path), path, "model file does not exist");
  // A training run's folder is what `evaluate --model` takes; the runtime reads its export.
  FT_CHECK_INPUT(!std::filesystem::is_directory(path), path,
                 "is a folder, not a model file (a training run? write its model file with `fingertrack export --run ",
                 path, " --out MODEL.pt`)");
  // One read into one buffer of the file's size (read_text_file's stream copies it twice).
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  FT_CHECK_INPUT(f && std::filesystem::is_regular_file(path), path, "cannot open the model file");
  const std::streamoff size = f.tellg();
  FT_CHECK_INPUT(size >= 0 && size <= (std::streamoff(1) << 31), path, "model file of ", size,
                 " bytes: not a model (at most 2 GiB)");
  // Not zero-filled first (std::string would be): every byte is read over.
  const std::unique_ptr<char[]> bytes(new char[size_t(size)]);
  f.seekg(0);
  FT_CHECK_INPUT(f.read(bytes.get(), size), path, "cannot read the model file");
  return load_model_bytes(bytes.get(), size_t(size), path);
}

}  // namespace fingertrack::runtime
