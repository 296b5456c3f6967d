#pragma once
// Tensor / JSON helpers shared by the model file (model_file.cpp) and the network kinds'
// model-file hooks (net_<kind>.cpp). Private to the runtime; includes torch/script.h.
#include <torch/script.h>

#include <nlohmann/json.hpp>
#include <string>

#include "fingertrack/core/error.h"
#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::detail {

using json = nlohmann::json;

torch::Tensor to_tensor(const Eigen::MatrixXf& m);  // row-major [rows, cols] copy
torch::Tensor to_tensor(const Eigen::VectorXf& v);
Eigen::MatrixXf matrix_from(const torch::Tensor& t, const std::string& where,
                            const std::string& name);
Eigen::VectorXf vector_from(const torch::Tensor& t, const std::string& where,
                            const std::string& name);
// The module's tensor attribute `name` (InputError naming it when missing).
torch::Tensor module_tensor(const torch::jit::Module& m, const std::string& name,
                            const std::string& where);

template <typename T>
T json_get(const json& j, const char* key, const std::string& where) {
  FT_CHECK_INPUT(j.is_object() && j.contains(key), where, "metadata.json has no '", key, "'");
  try {
    return j.at(key).get<T>();
  } catch (const json::exception& e) {
    throw InputError(where, std::string("metadata.json field '") + key + "': " + e.what());
  }
}

// An MLP stored as parameters <prefix>_W<i> / <prefix>_b<i> (net_mlp.cpp).
void register_mlp(torch::jit::Module& m, const std::string& prefix, const Mlp& net);
json mlp_json(const Mlp& net);  // {"sizes", "activations", "describe"}
Mlp load_mlp(const torch::jit::Module& m, const json& meta, const std::string& prefix,
             const std::string& where);
// TorchScript lines (4-space indent) applying the MLP to the variable `var` in place.
std::string mlp_script_lines(const std::string& prefix, const Mlp& net, const std::string& var);

// Compares a method's output with the Eigen numbers (tolerance relative to their size).
void expect_close(const torch::Tensor& y, const Eigen::VectorXf& expect, const std::string& what,
                  const std::string& where);

}  // namespace fingertrack::detail
