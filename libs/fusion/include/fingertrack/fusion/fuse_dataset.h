#pragma once
// Fusion of every session a dataset's manifest lists, in parallel, and the dataset-level
// figures: frame-weighted angle errors over the sessions and throughput.
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/fusion/fuse.h"
#include "fingertrack/fusion/options.h"

namespace fingertrack::fusion {

struct DatasetFuseOptions {
  int jobs = 0;                // sessions fused in parallel; 0 = all cores
  bool progress = true;        // a progress line on stderr
  std::string hand_config;     // "" = each session's stored model
  // Throws InputError("dataset fuse options", ...) naming the field, value and rule.
  void validate() const;
};

// An angle error over several sessions, each weighted by its compared frames.
struct PooledAngleError {
  int64_t frames = 0;          // 0 = no session had it
  double rmse_deg = 0.0, mae_deg = 0.0;
};

struct DatasetFusionSummary {
  std::string name;                        // the manifest's dataset name
  std::vector<FusionSummary> sessions;     // manifest order
  int64_t frames = 0, valid_frames = 0;
  double tracking_cpu_s = 0.0;             // summed over sessions
  double calibration_max_s = 0.0;
  PooledAngleError fused, glove_only, ik;
  std::string to_text() const;             // every session's text, then the dataset lines
};

// Pools per-session summaries (squared errors for the RMSE, errors for the MAE, both
// weighted by frames compared).
DatasetFusionSummary summarize_dataset(const std::string& name, std::vector<FusionSummary> sessions);

// Fuses every session of DIR/manifest.toml in place (fuse_session_file each; a failure in one
// stops the others at their next session and is rethrown).
DatasetFusionSummary fuse_dataset(const std::string& dir, const FusionOptions& options,
                                  const DatasetFuseOptions& dataset_options);

}  // namespace fingertrack::fusion
