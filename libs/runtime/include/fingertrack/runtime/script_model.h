#pragma once
// The TorchScript side of model files, in fingertrack::runtime_script (links libtorch; the
// runtime library and libfingertrack.so do not): save_model_file (model_bundle.h), the checks
// only the interpreter can do, reading files written before weights.bin existed, and
// ScriptModel: the methods of a model file run through the TorchScript interpreter, the
// reference the Eigen runtime is tested and benchmarked against. Torch-free header (pimpl).
#include <Eigen/Core>
#include <memory>
#include <string>

#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::runtime {

// load_model_file (the runtime's reading), then what needs the TorchScript interpreter: every
// tensor of weights.bin equals the module's, and the module's methods (its kind's contract and
// predict_joints) give the Eigen steps' numbers on small inputs. InputError(path, ...) naming
// the first disagreement. `export` runs it on what it writes, `inspect` on what it reads.
ModelBundle check_model_file(const std::string& path);
// Reads a model file through torch::jit::load (the module's own tensors instead of
// weights.bin), including files written before weights.bin existed, and checks its methods.
// `inspect OLD.pt --upgrade NEW.pt` writes such a file again with save_model_file.
ModelBundle load_model_file_torch(const std::string& path);
// False for a zip archive without weights.bin (a file the runtime refuses as written by an
// older fingertrack); true when it has one. InputError when the file is no zip archive.
bool model_file_has_plain_weights(const std::string& path);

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

}  // namespace fingertrack::runtime
