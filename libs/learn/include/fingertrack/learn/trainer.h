#pragma once
// Training one network (marker or joint predictor) into a model directory:
//   DIR/log.csv     epoch, train_loss, val_loss, val_rmse_<m|rad>, val_rmse_<cm|deg>, lr, seconds
//   DIR/best.pt     weights + normalization of the best val epoch (what export uses)
//   DIR/last.pt     full state after the last finished epoch (weights, Adam state, RNG
//                   states, epoch, plateau / early-stop counters): --resume continues from
//                   it and ends with the same weights as an uninterrupted run
//   DIR/curve.png   training curve (scripts/plot_training.py; skipped with a warning when
//                   python / matplotlib are missing)
// Checkpoints are written to a temporary name and renamed, so a failed write (full disk)
// leaves the previous one intact. Losses are MSE in normalized units; RMSE figures are in
// metres / radians (and cm / degrees): for the marker predictor, the Euclidean error of the
// occluded markers of the (seeded) augmented validation set.
// Torch-free header.
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "fingertrack/learn/dataset.h"
#include "fingertrack/learn/model_spec.h"
#include "fingertrack/learn/train_options.h"
#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::learn {

struct EpochRecord {
  int epoch = 0;               // 1-based
  double train_loss = 0.0;     // mean MSE over the epoch's batches (normalized units)
  double val_loss = 0.0;       // MSE on the validation set (normalized units)
  double val_rmse = 0.0;       // m (marker) or rad (joint)
  double val_rmse_report = 0.0;  // cm or degrees
  double lr = 0.0;             // learning rate used in this epoch
  double seconds = 0.0;        // wall time of the epoch
};

// Error of a model on the validation set in reporting units.
struct ValidationFigures {
  std::string what;            // "occluded markers" / "all markers" / "joint angles"
  std::string unit;            // "cm" / "deg"
  int64_t count = 0;           // markers or angle values evaluated
  double rmse = std::numeric_limits<double>::quiet_NaN();
  double mae = std::numeric_limits<double>::quiet_NaN();
};

struct ModelTrainSummary {
  ModelRole kind = ModelRole::kMarker;
  std::string dir;
  std::string architecture;    // "27-200-150-200-27"
  int64_t parameters = 0;
  int epochs = 0;              // epochs completed (including before a resume)
  int best_epoch = 0;
  double best_val_loss = std::numeric_limits<double>::infinity();
  std::string stop_reason;     // "early stop", "max epochs", "interrupted"
  bool finished = false;       // false only when a hook interrupted the run
  bool resumed = false;
  int start_epoch = 0;         // epochs already done when this call started
  int64_t train_samples = 0, val_samples = 0;
  double seconds = 0.0;        // wall time of this call's epochs
  double samples_per_second = 0.0;  // training samples (forward + backward) per second
  ValidationFigures figures;   // of the best weights
  std::vector<EpochRecord> log;
  std::string init;            // fine-tuning: the checkpoint the weights started from
  int frozen_layers = 0;       // fine-tuning: dense layers kept at their init weights
};

struct TrainHooks {
  // Called after each epoch, once its checkpoints are written. Returning false stops the
  // run there ("interrupted"); --resume can continue it.
  std::function<bool(const EpochRecord&)> after_epoch;
};

// Trains `kind` on `dataset` into `dir` (created if needed). With `resume`, continues from
// DIR/last.pt (a finished model is not trained again); the dataset fingerprint and network
// must match. Throws InputError for a NaN / infinite loss (naming epoch and batch; the last
// good checkpoint is kept), a failed checkpoint write, or a resume that does not match.
ModelTrainSummary train_model(ModelRole kind, const TrainingSet& dataset, const TrainOptions& options,
                              const std::string& dir, bool resume, const TrainHooks& hooks = {});

// Fine-tuning (TrainOptions::fine_tune): RUN/<kind>/best.pt.
std::string init_checkpoint_path(const std::string& run_dir, ModelRole kind);
// Checks before anything is written that `run_dir` can start the `models` on `dataset` with
// `options`: a training run holding each model, trained on the same marker names (and joint
// names for the joint predictor), with the same network shapes. Throws a one-line InputError
// naming the run and the first difference.
void check_init_run(const std::string& run_dir, const TrainingSet& dataset, const TrainOptions& options,
                    const std::vector<ModelRole>& models);

// A model checkpoint (best.pt or last.pt) read back without torch in the caller.
struct ModelCheckpoint {
  ModelRole kind = ModelRole::kMarker;
  int epoch = 0;
  double val_loss = 0.0;
  NetSpec spec;                // the network as trained (its kind: spec.kind())
  runtime::MarkerNet net;               // the weights in the runtime's form (the joint predictor: an Mlp)
  runtime::Normalization norm;          // empty vectors when the model was trained without it
  runtime::MarkerNetOptions marker_options;  // marker predictor inputs (the model file's, unchanged)
  std::string dataset_fingerprint;
  std::string config_toml;     // the resolved training config
};
ModelCheckpoint read_model_checkpoint(const std::string& path);

// Validation figures of a checkpoint's weights on `dataset` (the marker predictor under
// the config's augmentation of the val split, seeded as in training).
ValidationFigures validate_checkpoint(const ModelCheckpoint& checkpoint, const TrainingSet& dataset,
                                      const TrainOptions& options);

}  // namespace fingertrack::learn
