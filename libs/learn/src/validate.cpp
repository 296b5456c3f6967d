// Validation figures of a checkpoint with the runtime's Eigen forward pass: the same numbers
// the trainer reports (computed there with torch), through the exported representation.
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"
#include "fingertrack/learn/augmentation.h"
#include "fingertrack/learn/trainer.h"

namespace fingertrack::learn {

ValidationFigures validate_checkpoint(const ModelCheckpoint& c, const TrainingSet& ds,
                                      const TrainOptions& options) {
  const runtime::Mlp* net = std::get_if<runtime::Mlp>(&c.net);
  FT_CHECK_INPUT(net, "validate",
                 "validating a checkpoint here needs a per-frame (mlp) network; this one is a ",
                 to_string(runtime::kind_of(c.net)), " (its validation figures are in the run's summary.toml)");
  const int M = ds.num_markers(), J = ds.num_joints();
  std::vector<float> a(size_t(net->max_width())), b(size_t(net->max_width()));
  double sq = 0.0, ab = 0.0;
  int64_t count = 0;
  ValidationFigures f;
  if (c.kind == ModelRole::kJoint) {
    FT_CHECK_INPUT(net->inputs() == 3 * M && net->outputs() == J, "validate",
                   "joint network ", net->describe(), " does not fit the dataset (", M,
                   " markers, ", J, " angles)");
    std::vector<float> out(static_cast<size_t>(J));
    for (int64_t t = 0; t < ds.val.frames; ++t) {
      runtime::mlp_forward(*net, c.norm, &ds.val.markers_O[size_t(t) * 3 * M], out.data(), a.data(), b.data());
      for (int j = 0; j < J; ++j) {
        const double e = double(out[size_t(j)]) - ds.val.angles[size_t(t) * J + j];
        sq += e * e;
        ab += std::abs(e);
        ++count;
      }
    }
    f.what = "joint angles";
    f.unit = "deg";
    f.count = count;
    f.rmse = std::sqrt(sq / double(count)) * core::kDegPerRad;
    f.mae = ab / double(count) * core::kDegPerRad;
    return f;
  }
  MarkerSampleLayout layout;
  layout.template_H = ds.template_H;
  layout.alignment_markers = ds.alignment_markers;
  layout.inputs = c.marker_options;
  FT_CHECK_INPUT(net->inputs() == layout.input_size() && net->outputs() == 3 * M, "validate",
                 "marker network ", net->describe(), " does not fit the dataset (", M, " markers)");
  const OcclusionSampler sampler(options.marker.occlusion, layout, ds.marker_names,
                                 ds.train_visibility, "training config");
  const MarkerSampleSet set = make_marker_sample_set(layout, &sampler, ds.val,
                                                     options.marker.val_samples_per_frame,
                                                     core::derive_seed(options.seed, 101));
  bool any_occluded = false;
  for (uint8_t v : set.visible) any_occluded |= v == 0;
  std::vector<float> out(static_cast<size_t>(3 * M));
  for (int64_t i = 0; i < set.samples; ++i) {
    runtime::mlp_forward(*net, c.norm, &set.inputs[size_t(i) * set.input_size], out.data(), a.data(), b.data());
    for (int m = 0; m < M; ++m) {
      if (any_occluded && set.visible[size_t(i) * M + m]) continue;
      double d2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double e = double(out[size_t(3 * m + k)]) - set.targets[size_t(i) * 3 * M + 3 * m + k];
        d2 += e * e;
      }
      sq += d2;
      ab += std::sqrt(d2);
      ++count;
    }
  }
  f.what = any_occluded ? "occluded markers" : "all markers";
  f.unit = "cm";
  f.count = count;
  f.rmse = std::sqrt(sq / double(count)) * core::kCmPerM;
  f.mae = ab / double(count) * core::kCmPerM;
  return f;
}

}  // namespace fingertrack::learn
