#pragma once
// Occlusion augmentation for the marker predictor (reference behaviour): whole markers are
// dropped (x, y, z together) and the remaining visible markers are RE-ALIGNED to the
// template, so the network sees what the runtime sees after a real occlusion. The target is
// every marker in the object space of that same alignment. Torch-free, no allocation per
// sample.
#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "fingertrack/core/error.h"
#include "fingertrack/core/hash.h"
#include "fingertrack/learn/dataset.h"
#include "fingertrack/learn/train_options.h"
#include "fingertrack/runtime/object_space.h"

namespace fingertrack::learn {

// The trainer's random source: std::mt19937_64 (its state is written to checkpoints as
// text), with distributions written out here so results do not depend on the standard
// library's distribution implementations.
using Rng = std::mt19937_64;
inline double uniform01(Rng& rng) { return double(rng() >> 11) * (1.0 / 9007199254740992.0); }
inline uint64_t uniform_index(Rng& rng, uint64_t n) { return uint64_t(uniform01(rng) * double(n)) % n; }
// Independent streams from one seed: derive_seed(seed, tag) in core/hash.h.
// Fisher-Yates permutation of 0..n-1 into `order`.
void shuffle_indices(Rng& rng, std::vector<int64_t>* order, int64_t n);

// Draws index i with probability weights[i] / sum (weights >= 0, sum > 0).
class DiscreteSampler {
 public:
  DiscreteSampler() = default;
  explicit DiscreteSampler(const std::vector<double>& weights);
  int sample(Rng& rng) const;
  int size() const { return int(cdf_.size()); }

 private:
  std::vector<double> cdf_;
};

struct MarkerSampleLayout {
  Eigen::Matrix3Xf template_H;
  std::vector<int> alignment_markers;
  runtime::MarkerNetOptions inputs;  // mask / time inputs, alignment set (TrainOptions::marker.inputs)
  int num_markers() const { return int(template_H.cols()); }
  int input_size() const {
    return (3 + (inputs.marker_input_mask ? 1 : 0) + (inputs.time_since_seen_inputs ? 1 : 0)) *
           num_markers();
  }
  int output_size() const { return 3 * num_markers(); }
};

// Builds the marker predictor's (input, target) for one complete frame `p_O` (3M floats)
// under the visibility `visible` (M bytes): the visible markers are aligned to the template,
// input = visible markers in that object space, 0 for the occluded ones (then the mask when
// layout.inputs.marker_input_mask), target = all markers in that object space. Returns false (outputs
// untouched) when the visible markers do not give an alignment.
bool make_marker_sample(const MarkerSampleLayout& layout, const float* p_O, const uint8_t* visible,
                        float* input, float* target);

// Chooses which markers to drop for one sample, under the configured distribution and
// constraints: never below min_visible visible, never a protected marker, only droppable
// ones, and always leaving a non-degenerate alignment (re-drawn up to max_attempts times,
// then dropping fewer markers).
class OcclusionSampler {
 public:
  // `recorded`: visibility patterns of the training sessions (mode "recorded"). Throws
  // InputError(where, ...) for unknown marker names, counts that cannot be honoured by the
  // layout (nothing droppable, a count > droppable markers), or no usable recorded pattern.
  OcclusionSampler(const OcclusionOptions& options, const MarkerSampleLayout& layout,
                   const std::vector<std::string>& marker_names,
                   const std::vector<VisibilityPattern>& recorded, const std::string& where);

  // Draws the visibility of one sample for the complete frame p_O (3M floats) into
  // `visible` (M bytes) and builds the sample (make_marker_sample) into `input` /
  // `target`; returns the number of dropped markers. Draws only from `rng`.
  int sample(const float* p_O, Rng& rng, uint8_t* visible, float* input, float* target) const;
  // The count draw of mode "counts" on its own: k from `counts`, k droppable markers chosen
  // uniformly, `visible` (M bytes) = 1 but for those; accept(visible) (it may narrow
  // `visible`) says whether the sample is usable, else it is drawn again, and after
  // max_attempts refusals with fewer markers. Returns the accepted k, or 0 with `visible`
  // all 1 (then accept was not asked about it). Draws only from `rng`.
  template <class Accept>
  int draw_counts(Rng& rng, uint8_t* visible, Accept&& accept) const;
  // Largest number of markers a sample can lose.
  int max_dropped() const { return max_dropped_; }
  const std::vector<int>& droppable() const { return droppable_; }

 private:
  int sample_counts(const float* p_O, Rng& rng, uint8_t* visible, float* in, float* out) const;
  int sample_recorded(const float* p_O, Rng& rng, uint8_t* visible, float* in, float* out) const;
  int keep_all(const float* p_O, uint8_t* visible, float* in, float* out) const;

  OcclusionOptions options_;
  MarkerSampleLayout layout_;
  std::vector<int> droppable_;              // marker indices that may be dropped
  std::vector<int> count_values_;           // counts with positive weight
  DiscreteSampler count_sampler_;
  std::vector<std::vector<uint8_t>> patterns_;  // recorded, after the constraints
  DiscreteSampler pattern_sampler_;
  int max_dropped_ = 0;
};

template <class Accept>
int OcclusionSampler::draw_counts(Rng& rng, uint8_t* visible, Accept&& accept) const {
  FT_ASSERT(!count_values_.empty(), "draw_counts without counts (mode ", to_string(options_.mode),
            ")");
  const int M = layout_.num_markers();
  const int D = int(droppable_.size());
  int pick[runtime::kMaxObjectSpaceMarkers];
  int k = 0;
  for (int attempt = 0; attempt < options_.max_attempts + max_dropped_; ++attempt) {
    // After max_attempts draws of the configured count, fall back to fewer markers.
    if (attempt < options_.max_attempts) {
      k = count_values_[size_t(count_sampler_.sample(rng))];
    } else if (k > 0) {
      --k;
    }
    if (k == 0) break;
    for (int i = 0; i < D; ++i) pick[i] = droppable_[size_t(i)];
    for (int i = 0; i < k; ++i)
      std::swap(pick[i], pick[i + int(uniform_index(rng, uint64_t(D - i)))]);
    for (int m = 0; m < M; ++m) visible[m] = 1;
    for (int i = 0; i < k; ++i) visible[pick[i]] = 0;
    if (accept(visible)) return k;
  }
  for (int m = 0; m < M; ++m) visible[m] = 1;
  return 0;
}

// A whole augmented set: `copies` samples per frame of `split`, drawn from a generator
// seeded with `seed` (the validation set: the same every epoch and every run).
struct MarkerSampleSet {
  int64_t samples = 0;
  int input_size = 0, output_size = 0, num_markers = 0;
  std::vector<float> inputs;      // [samples, input_size]
  std::vector<float> targets;     // [samples, 3M]
  std::vector<uint8_t> visible;   // [samples, M]
};
MarkerSampleSet make_marker_sample_set(const MarkerSampleLayout& layout,
                                       const OcclusionSampler* sampler, const SplitData& split,
                                       int copies, uint64_t seed);

// Hand-shape augmentation of the joint predictor's inputs (ShapeAugmentOptions has the
// geometry). Torch-free, no allocation per sample.
struct ShapeAugmentLayout {
  Eigen::Matrix3Xf template_H;            // 3 x M, for the re-alignment
  std::vector<int> alignment_markers;
  Eigen::Vector3f length_axis = -Eigen::Vector3f::UnitY();  // unit, wrist -> fingers
  Eigen::Vector3f width_axis = Eigen::Vector3f::UnitZ();    // unit, across the palm
  std::vector<int> finger;                // per marker: 0..4 (thumb..pinky), -1 on the palm
  Eigen::Matrix3Xf root_H;                // per marker: its finger's root joint (palm: 0)
  int num_markers() const { return int(template_H.cols()); }
};
// From the dataset's hand model (hand_model_text; markers matched by name): axes, finger
// of each marker and its finger's root joint at rest. Without a hand model text every
// marker counts as a palm marker (length / width scaling only).
ShapeAugmentLayout make_shape_layout(const TrainingSet& ds);

struct ShapeFactors {
  double length = 1.0, width = 1.0;
  double finger[5] = {1.0, 1.0, 1.0, 1.0, 1.0};  // thumb, index, middle, ring, pinky
};

class ShapeAugmenter {
 public:
  ShapeAugmenter(const ShapeAugmentOptions& options, ShapeAugmentLayout layout);
  // 1 + sd * N(0, 1) truncated at 3 sd, for length, width, then the 5 fingers (always 7
  // normal draws, so the stream does not depend on which sds are 0).
  ShapeFactors draw(Rng& rng) const;
  // The frame p (3M floats, object space) with the proportions `f` applied about the
  // wrist (the object-space origin), not re-aligned.
  void scale(const ShapeFactors& f, const float* p, float* out) const;
  // scale() then re-aligned on the alignment markers into `out` (3M floats).
  void apply(const ShapeFactors& f, const float* p, float* out) const;
  // apply(draw(rng)).
  void sample(const float* p, Rng& rng, float* out) const { apply(draw(rng), p, out); }
  const ShapeAugmentLayout& layout() const { return layout_; }

 private:
  ShapeAugmentOptions options_;
  ShapeAugmentLayout layout_;
};

}  // namespace fingertrack::learn
