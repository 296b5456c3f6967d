#include "fingertrack/runtime/script_model.h"

#include <torch/script.h>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"

namespace fingertrack::runtime {

struct ScriptModel::Impl {
  std::string path;
  mutable torch::jit::Module module;
};

ScriptModel::ScriptModel(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  FT_CHECK_INPUT(core::path_exists(path), path, "model file does not exist");
  try {
    impl_->module = torch::jit::load(path, torch::kCPU);
  } catch (const std::exception& e) {
    std::string what = e.what();
    throw core::InputError(path, "not a TorchScript file: " + what.substr(0, what.find('\n')));
  }
  impl_->module.eval();
}
ScriptModel::~ScriptModel() = default;
ScriptModel::ScriptModel(ScriptModel&&) noexcept = default;
ScriptModel& ScriptModel::operator=(ScriptModel&&) noexcept = default;

RowMatrixXf ScriptModel::run(const std::string& method, const RowMatrixXf& x) const {
  auto m = impl_->module.find_method(method);
  FT_CHECK_INPUT(m.has_value(), impl_->path, "the model has no method '", method, "'");
  torch::InferenceMode guard;
  // from_blob does not copy; the input outlives the call.
  torch::Tensor in = torch::from_blob(const_cast<float*>(x.data()), {x.rows(), x.cols()},
                                      torch::kFloat32);
  torch::Tensor y;
  try {
    y = (*m)({in}).toTensor().contiguous();
  } catch (const std::exception& e) {
    std::string what = e.what();
    throw core::InputError(impl_->path, "method " + method + " failed on a [" +
                                      std::to_string(x.rows()) + ", " + std::to_string(x.cols()) +
                                      "] input: " + what.substr(0, what.find('\n')));
  }
  FT_ASSERT(y.dim() == 2, method, " returned a ", y.dim(), "-d tensor");
  RowMatrixXf out(y.size(0), y.size(1));
  std::copy(y.data_ptr<float>(), y.data_ptr<float>() + out.size(), out.data());
  return out;
}

void ScriptModel::run1(const std::string& method, const float* in, int n_in, float* out,
                       int n_out) const {
  torch::InferenceMode guard;
  torch::Tensor x = torch::from_blob(const_cast<float*>(in), {1, n_in}, torch::kFloat32);
  torch::Tensor y = impl_->module.get_method(method)({x}).toTensor();
  FT_ASSERT(y.numel() == n_out, method, " returned ", y.numel(), " values, expected ", n_out);
  y = y.contiguous();
  std::copy(y.data_ptr<float>(), y.data_ptr<float>() + n_out, out);
}

RowMatrixXf ScriptModel::predict_markers(const RowMatrixXf& x) const {
  return run("predict_markers", x);
}
RowMatrixXf ScriptModel::predict_joints(const RowMatrixXf& x) const {
  return run("predict_joints", x);
}
RowMatrixXf ScriptModel::forward(const RowMatrixXf& x) const { return run("forward", x); }

}  // namespace fingertrack::runtime
