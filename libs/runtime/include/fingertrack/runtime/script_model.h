#pragma once
// The TorchScript methods of a model file run through the TorchScript interpreter (libtorch):
// the reference the Eigen runtime is tested and benchmarked against, and batch inference for
// tools that want it. Torch-free header (pimpl).
#include <Eigen/Core>
#include <memory>
#include <string>

namespace fingertrack {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class ScriptModel {
 public:
  // Loads with torch::jit::load (InputError naming the file when it cannot). Inference runs
  // under torch::InferenceMode on the calling thread's torch thread pool settings.
  explicit ScriptModel(const std::string& path);
  ~ScriptModel();
  ScriptModel(ScriptModel&&) noexcept;
  ScriptModel& operator=(ScriptModel&&) noexcept;

  // One row per sample. predict_markers: [B, 3M] (+M mask columns) -> [B, 3M];
  // predict_joints: [B, 3M] -> [B, J]; forward: both in sequence.
  RowMatrixXf predict_markers(const RowMatrixXf& x) const;
  RowMatrixXf predict_joints(const RowMatrixXf& x) const;
  RowMatrixXf forward(const RowMatrixXf& x) const;
  // Any method by name (InputError when the module has no such method).
  RowMatrixXf run(const std::string& method, const RowMatrixXf& x) const;
  // Batch-1 call into caller-owned buffers, for latency measurements: in has the method's
  // input width, out its output width.
  void run1(const std::string& method, const float* in, int n_in, float* out, int n_out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fingertrack
