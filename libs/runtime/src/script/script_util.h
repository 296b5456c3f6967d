#pragma once
// torch <-> the model file's tensors, and the comparisons of the TorchScript checks. Private
// to fingertrack::runtime_script (the torch side of model files).
#include <torch/script.h>

#include <string>

#include "../model_file_util.h"

namespace fingertrack::runtime::detail {

torch::Tensor torch_tensor(const Eigen::MatrixXf& m);  // row-major [rows, cols] copy
torch::Tensor torch_tensor(const NamedTensor& t);
NamedTensor named_tensor(const torch::Tensor& t);       // float32, contiguous copy

// Compares a method's output with the Eigen numbers (tolerance relative to their size).
void expect_close(const torch::Tensor& y, const Eigen::VectorXf& expect, const std::string& what,
                  const std::string& where);

// Runs the file's marker-net TorchScript methods of b's contract (net_checks.cpp, one function per
// contract) and predict_joints on small inputs and compares them with the Eigen steps;
// InputError(where, ...) when they disagree (code that does not match its metadata).
void check_methods_agree(torch::jit::Module& m, const ModelBundle& b, const std::string& where);

}  // namespace fingertrack::runtime::detail
