#pragma once
// Internals of the trainer shared by trainer.cpp, train_data.cpp and checkpoint.cpp (torch).
#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "fingertrack/learn/augmentation.h"
#include "fingertrack/learn/torch_net.h"
#include "fingertrack/learn/trainer.h"

namespace fingertrack::learn::detail {

// Per-feature normalization as 1-D float tensors (mean 0 / std 1 when disabled).
struct NormTensors {
  torch::Tensor in_mean, in_std, out_mean, out_std;
  bool enabled = true;
};
runtime::Normalization to_runtime_norm(const NormTensors& n);
NormTensors from_runtime_norm(const runtime::Normalization& n, int inputs, int outputs);

// Everything the loop needs for one model: the training batches and the validation set.
class TrainData {
 public:
  TrainData(ModelRole kind, const TrainingSet& dataset, const TrainOptions& options);
  ModelRole kind() const { return kind_; }
  int64_t train_size() const { return train_->frames; }
  int64_t val_size() const { return val_x_.size(0); }
  int inputs() const { return inputs_; }
  int outputs() const { return outputs_; }
  // Normalization from the training split (marker, and joint with shape_augment: one
  // seeded augmented pass, i.e. statistics of what the network is trained on).
  NormTensors compute_norm(bool enabled, double std_floor, bool shared_output_scale = false) const;
  // Builds the batch of the training samples idx[0..n) into x [n, in], y [n, out]
  // (unnormalized); the marker predictor draws its occlusions from `rng`, the joint
  // predictor its hand shapes when joint.shape_augment (otherwise it draws nothing).
  void batch(const int64_t* idx, int64_t n, Rng& rng, torch::Tensor* x, torch::Tensor* y);
  const torch::Tensor& val_x() const { return val_x_; }
  const torch::Tensor& val_y() const { return val_y_; }
  // Marker predictor: visibility of each val sample (samples x M); empty for joints.
  const std::vector<uint8_t>& val_visible() const { return val_set_.visible; }
  int num_markers() const { return M_; }

 private:
  ModelRole kind_;
  const SplitData* train_;
  int M_, inputs_, outputs_;
  uint64_t seed_;
  MarkerSampleLayout layout_;
  std::unique_ptr<OcclusionSampler> sampler_;
  std::unique_ptr<ShapeAugmenter> shape_;  // joint.shape_augment
  MarkerSampleSet val_set_;
  torch::Tensor train_x_, train_y_;  // joint: views of the dataset arrays
  torch::Tensor val_x_, val_y_;
  std::vector<float> x_buf_, y_buf_;  // augmented batch buffers (reused)
  std::vector<uint8_t> vis_buf_;
};

struct EvalResult {
  double loss = 0.0;       // MSE, normalized units
  double rmse = 0.0, mae = 0.0;  // model units over the evaluated subset
  int64_t count = 0;
  std::string what;
};
// Evaluates in eval mode without gradients, in chunks.
EvalResult evaluate(MlpNetImpl& net, const NormTensors& norm, const torch::Tensor& x,
                    const torch::Tensor& y, const std::vector<uint8_t>& visible, ModelRole kind,
                    int num_markers);

// The per-architecture part of training one network: its module, batches, loss and
// validation. train_model() runs the same loop (Adam, plateau, early stop, checkpoints,
// resume) over any task: the per-frame MLP task (trainer.cpp) or the sequence task
// (sequence_trainer.cpp) of a stateful marker predictor; the kind's registry row
// (net_registry.h) names which.
class TrainTask {
 public:
  virtual ~TrainTask() = default;
  virtual torch::nn::Module& module() = 0;
  virtual int64_t train_size() const = 0;       // samples (frames or windows) per epoch
  virtual int64_t val_size() const = 0;
  virtual int64_t batches() const = 0;          // per epoch
  virtual NormTensors compute_norm(const NetOptions& options) const = 0;
  // Fine-tuning: the first `n` layers keep their init weights.
  virtual void freeze(int n) = 0;
  virtual void begin_epoch(Rng& rng) = 0;
  // Loss of batch b of the epoch (graph attached, normalized units); *samples = its size.
  virtual torch::Tensor batch_loss(int64_t b, const NormTensors& norm, Rng& rng,
                                   at::Generator* dropout, int64_t* samples) = 0;
  virtual EvalResult validate(const NormTensors& norm) = 0;
};
// `model` is the marker or the joint predictor; the sequence task trains marker predictors only.
std::unique_ptr<TrainTask> make_frame_task(ModelRole model, const TrainingSet& dataset,
                                           const TrainOptions& options, const NetSpec& spec,
                                           uint64_t seed);
std::unique_ptr<TrainTask> make_sequence_task(ModelRole model, const TrainingSet& dataset,
                                              const TrainOptions& options, const NetSpec& spec,
                                              uint64_t seed);

// What --resume needs besides the weights.
struct TrainState {
  int epoch = 0;  // completed epochs
  double lr = 0.0;
  double best_val = std::numeric_limits<double>::infinity();
  int best_epoch = 0;
  double plateau_best = std::numeric_limits<double>::infinity();
  int plateau_wait = 0;
  int early_stop_wait = 0;
  bool finished = false;
  std::string stop_reason;
  std::vector<EpochRecord> log;
};

struct CheckpointMeta {
  ModelRole kind = ModelRole::kMarker;
  NetSpec spec;
  runtime::MarkerNetOptions marker_options;  // the joint predictor has no mask or time inputs
  std::string fingerprint;
  std::string config_toml;
};

// Both write atomically (serialized in memory, then temp file + rename); a failed write
// throws InputError and leaves the previous file intact.
void save_best_checkpoint(const std::string& path, torch::nn::Module& net, const NormTensors& norm,
                          const CheckpointMeta& meta, int epoch, double val_loss);
void save_last_checkpoint(const std::string& path, torch::nn::Module& net, torch::optim::Adam& optimizer,
                          const NormTensors& norm, const CheckpointMeta& meta,
                          const TrainState& state, const Rng& rng, const at::Generator& dropout);
// Restores a last.pt into net / optimizer / norm / state / rng / dropout; checks that its
// kind, network and dataset fingerprint match `meta` (InputError otherwise).
void load_last_checkpoint(const std::string& path, torch::nn::Module& net, torch::optim::Adam& optimizer,
                          NormTensors* norm, const CheckpointMeta& meta, TrainState* state,
                          Rng* rng, at::Generator* dropout);
// Fine-tuning: weights and normalization of an init run's best.pt into a new net; checks
// that its kind and network match `meta` (InputError naming the file otherwise).
void load_init_checkpoint(const std::string& path, const CheckpointMeta& meta, torch::nn::Module& net,
                          NormTensors* norm);
// Weights of a checkpoint into an existing net of the same spec.
void load_checkpoint_weights(const std::string& path, const NetSpec& spec, torch::nn::Module& net,
                             NormTensors* norm);

std::string log_csv(ModelRole kind, const std::vector<EpochRecord>& log);

}  // namespace fingertrack::learn::detail
