#pragma once
// Fitting a model's classical blend (ModelBundle::classical_blend, model_bundle.h) on the
// validation split: the tracker runs over every val run under the occlusion scenarios of
// BlendCalibrationOptions (the generators evaluate uses, with their own seed), and each cell's
// alpha is the least-squares weight of the network's estimate against the affine
// combination on the hidden markers whose position is known, clamped to [0, 1]. A marker's
// alpha is pulled towards its cell's alpha pooled over markers (prior_samples pseudo-samples);
// a cell with fewer than min_samples samples pooled gets 0: with little data the blend is
// the classical estimate. Torch-free.
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/learn/sequence.h"
#include "fingertrack/learn/train_options.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/tracker.h"

namespace fingertrack::learn {

struct BlendCalibrationSummary {
  int64_t frames = 0;           // val frames streamed per scenario (summed)
  int64_t samples = 0;          // hidden samples with a known position and an affine estimate
  int cells_used = 0;           // cells (pooled over markers) with >= min_samples samples
  int cells = 0;
  // In-sample RMSE (m) on those samples: the network's estimate, the affine combination,
  // the calibrated blend; per scenario then overall (last entry "all").
  struct Row {
    std::string scenario;
    int64_t samples = 0;
    double network_m = 0.0, classical_m = 0.0, blend_m = 0.0;
  };
  std::vector<Row> rows;
  // "classical blend (val, in-sample): temporal-0-3s 812 samples: network 1.20 cm, affine
  // 1.50, blend 1.05; ...".
  std::string report() const;
};

// `bundle`'s blend is ignored (refitted); the returned blend has the bundle's edges and a
// fitted alpha. `val` holds the val split's every frame (load_sequence_split). Throws
// InputError when the split's markers differ from the model's or no sample was found.
runtime::ClassicalBlend calibrate_classical_blend(const runtime::ModelBundle& bundle, const SequenceSplit& val,
                                         const BlendCalibrationOptions& options,
                                         const runtime::TrackerOptions& tracker,
                                         BlendCalibrationSummary* summary = nullptr);

// RUN/marker/classical_blend.toml (written by `train`, read by bundle_from_run).
void write_classical_blend(const std::string& path, const runtime::ClassicalBlend& blend);
runtime::ClassicalBlend read_classical_blend(const std::string& path, int num_markers);

}  // namespace fingertrack::learn
