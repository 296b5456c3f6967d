#pragma once
// A training run: one directory holding everything `fingertrack train` produced and what
// `export` and `--resume` need:
//   RUN/config.toml        resolved training config (every key)
//   RUN/run.toml           dataset path and name, models, layout (markers, joints,
//                          alignment markers, template), tool version
//   RUN/hand_model.toml    hand model config text of the dataset
//   RUN/dataset_manifest.toml  the manifest as it was when training started
//   RUN/marker/, RUN/joint/    per model: log.csv, best.pt, last.pt, curve.png (trainer.h)
//   RUN/marker/classical_blend.toml  the classical blend fitted on val (marker.blend.*)
//   RUN/summary.toml       per model: epochs, stop reason, best val loss, validation figures
// Torch-free header.
#include <string>
#include <vector>

#include "fingertrack/learn/dataset.h"
#include "fingertrack/learn/train_options.h"
#include "fingertrack/learn/trainer.h"

namespace fingertrack::learn {

struct TrainRequest {
  std::string dataset;          // manifest file or folder; on resume, empty = the run's own
  std::string models = "both";  // "marker", "joint" or "both"
  std::string out;              // new run directory (ignored on resume)
  std::string resume;           // run directory to continue
  TrainOptions options;         // ignored on resume (the run's config.toml is used) ...
  // ... except these "key=value" overrides, applied over the run's config on resume. Only
  // keys that do not change the result are allowed: threads, trainer.max_epochs, output.*
  // (bitwise-equal weights also need the same threads when batches reach
  // trainer.parallel_min_batch or the validation sums are split across threads).
  std::vector<std::string> resume_overrides;
  bool force = false;           // write into an existing non-empty `out`
  std::string created_by = "fingertrack";  // tool version line stored in run.toml
};

struct TrainRunSummary {
  std::string run_dir;
  std::string dataset_description;
  std::vector<ModelTrainSummary> models;
  double seconds = 0.0;
  // The classical blend fitted after the marker predictor (empty: none; classical_blend.h).
  std::string blend_report;
  // Human summary: per model epochs, stop reason, throughput and the validation figures
  // (joint RMSE / MAE in degrees; marker RMSE / MAE in cm on the occluded markers).
  std::string report() const;
};

// Loads the dataset, writes the run files and trains the requested models in order
// (marker, then joint). Throws InputError for bad requests, data or divergence.
TrainRunSummary run_training(const TrainRequest& request, const TrainHooks& hooks = {});

// "marker" / "joint" / "both" -> the models to train, in order.
std::vector<ModelRole> parse_model_selection(const std::string& text, const std::string& where);

// What summary.toml says (used by the search to collect results of child processes).
struct RunResult {
  struct Model {
    ModelRole kind = ModelRole::kMarker;
    int epochs = 0, best_epoch = 0;
    double best_val_loss = 0.0;
    std::string stop_reason;
    ValidationFigures figures;
    double samples_per_second = 0.0;
  };
  std::vector<Model> models;
  double seconds = 0.0;
};
RunResult read_run_summary(const std::string& run_dir);

}  // namespace fingertrack::learn
