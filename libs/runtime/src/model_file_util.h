#pragma once
// Tensor / JSON helpers shared by the model file (model_file.cpp), the network kinds'
// model-file hooks (net_<kind>.cpp) and the TorchScript side (script/). Private to the
// runtime; torch-free.
//
// The weights of a model file are named float32 tensors (row-major). The same set is written
// twice into the archive: as the TorchScript module's parameters / buffers (what Python's
// torch.jit.load runs) and as the plain entry weights.bin indexed in metadata.json (what the
// runtime reads without a TorchScript interpreter). The kinds' hooks fill and read a
// TensorSet; its members are named like torch::jit::Module's so that the hooks read the same
// as the torch code they replace.
#include <nlohmann/json.hpp>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "fingertrack/core/error.h"
#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::runtime::detail {

using json = nlohmann::json;

struct NamedTensor {
  std::vector<int64_t> shape;  // [rows, cols] or [n]
  std::vector<float> data;     // row-major, product(shape) values
  bool buffer = false;         // TorchScript: a buffer (normalization, template) or a parameter
  int64_t numel() const;
};

class TensorSet {
 public:
  // Adds a tensor (InternalError when the name is taken: the writer names each tensor once).
  void register_parameter(const std::string& name, NamedTensor t, bool is_buffer);
  void register_buffer(const std::string& name, NamedTensor t) {
    register_parameter(name, std::move(t), true);
  }
  bool hasattr(const std::string& name) const { return index_.count(name) != 0; }
  const NamedTensor* find(const std::string& name) const;
  // In the order they were added (the order of weights.bin and of the module's parameters).
  const std::vector<std::pair<std::string, NamedTensor>>& items() const { return items_; }

 private:
  std::vector<std::pair<std::string, NamedTensor>> items_;
  std::map<std::string, size_t> index_;
};

NamedTensor to_tensor(const Eigen::MatrixXf& m);  // [rows, cols], row-major copy
NamedTensor to_tensor(const Eigen::VectorXf& v);  // [n]
Eigen::MatrixXf matrix_from(const NamedTensor& t, const std::string& where, const std::string& name);
Eigen::VectorXf vector_from(const NamedTensor& t, const std::string& where, const std::string& name);
// The tensor `name` of the file (InputError naming it when missing).
const NamedTensor& module_tensor(const TensorSet& m, const std::string& name, const std::string& where);

template <typename T>
T json_get(const json& j, const char* key, const std::string& where) {
  FT_CHECK_INPUT(j.is_object() && j.contains(key), where, "metadata.json has no '", key, "'");
  try {
    return j.at(key).get<T>();
  } catch (const json::exception& e) {
    throw core::InputError(where, std::string("metadata.json field '") + key + "': " + e.what());
  }
}

// An MLP stored as parameters <prefix>_W<i> / <prefix>_b<i> (net_mlp.cpp).
void register_mlp(TensorSet& m, const std::string& prefix, const Mlp& net);
json mlp_json(const Mlp& net);  // {"sizes", "activations", "describe"}
Mlp load_mlp(const TensorSet& m, const json& meta, const std::string& prefix,
             const std::string& where);
// TorchScript lines (4-space indent) applying the MLP to the variable `var` in place.
std::string mlp_script_lines(const std::string& prefix, const Mlp& net, const std::string& var);

// ---- The model file's parts (model_file.cpp), shared by the reader and the torch writer ----

// Extra entries of the archive beside metadata.json and weights.bin (torch's extra files).
constexpr const char* kExtraTextFiles[] = {"hand_model.toml", "train_config.toml", "dataset.txt"};
constexpr const char* kWeightsEntry = "weights.bin";

struct ModelFileParts {
  json metadata;                              // metadata.json, with the "weights" index
  TensorSet tensors;                          // every tensor of the file
  std::string weights_bin;                    // the tensors as weights.bin
  std::map<std::string, std::string> extra;   // kExtraTextFiles, by name
  std::string script;                         // TorchScript source of every method
};
// What save_model_file writes for a validated bundle (no torch involved).
ModelFileParts model_file_parts(const ModelBundle& b);

// The bundle from metadata.json's text, the tensors and the extra text files (missing ones
// read as ""). Validates; InputError(where, ...) naming the first problem.
ModelBundle bundle_from_parts(const json& meta, const TensorSet& tensors,
                              const std::map<std::string, std::string>& extra,
                              const std::string& where);
// metadata.json's text parsed and checked to be a fingertrack export (InputError otherwise).
json parse_metadata(const std::string& text, const std::string& where);
// weights.bin decoded with metadata.json's "weights" index (bounds, sizes and names checked).
TensorSet decode_weights(const json& meta, std::string_view bytes, const std::string& where);

}  // namespace fingertrack::runtime::detail
