#pragma once
// Sequences for the recurrent marker predictor: contiguous windows of frames, including
// frames with real occlusions (a marker's target counts only where it was truly seen), with
// temporal occlusion augmentation drawn by the same mask generators as evaluate's scenarios
// (fingertrack/occlusion/scenario.h). Torch-free, no allocation per window.
//
// Per frame t of a window, the sampler builds what the runtime's marker net sees:
//   visible_t = seen_t & !augmented_t
//   X_t       = rigid alignment of the visible markers to the template (on all visible
//               markers, or on the visible alignment markers: layout.inputs.align_on_all_visible)
//   input_t   = [ X_t^-1 p_t for visible markers, 0 for hidden (3M)
//               | visible mask (M)                        if layout.inputs.marker_input_mask
//               | time since each marker was last visible (M) if layout.inputs.time_since_seen_inputs
//                 (0 while visible, min(elapsed, cap) while hidden, the cap when not visible
//                 since the window start) ]
//   target_t  = X_t^-1 p_t for every seen marker (3M; 0 where not seen)
//   weight_t  = per marker: 1 where seen (target known), 0 otherwise; 0 on burn-in frames
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/learn/augmentation.h"
#include "fingertrack/learn/dataset.h"

namespace fingertrack {

// Every frame of a split's sessions (not only the complete ones), world frame.
struct SequenceSplit {
  std::string name;                  // "train" / "val"
  int num_markers = 0;
  int64_t frames = 0;
  std::vector<float> p_W;            // [frames, 3M] metres; NaN where not seen
  std::vector<uint8_t> seen;         // [frames, M] recorded visible with finite coordinates
  std::vector<double> time;          // [frames] seconds (session time)
  // Contiguous runs [begin, end) of frames of one session without a time gap above
  // SequenceOptions::max_gap_s and with a valid alignment on the seen markers in every frame.
  std::vector<int64_t> run_begin, run_end;
  std::vector<int32_t> run_session;  // index into Dataset::sessions
};

enum class SequenceOcclusion {
  kTemporal,  // "temporal": per-marker events, visible gaps exponential (mean mean_visible_s),
              //             occlusions U(0, max_duration_s) s (evaluate's temporal scenario)
  kRecorded,  // "recorded": a recorded visibility run of the training sessions, replayed
  kPerFrame,  // "per-frame": k markers per frame drawn from OcclusionOptions::counts
  kNone,      // "none": only the real occlusions of the data
};
const char* to_string(SequenceOcclusion k);
SequenceOcclusion parse_sequence_occlusion(const std::string& text, const std::string& where);

// SequenceOptions: train_options.h (config keys marker.sequence.*).

// Builds the sequence splits of a dataset (the sessions the dataset was loaded from, read
// again with every frame). Throws InputError naming the session when a split has no run of
// at least options.length frames.
SequenceSplit load_sequence_split(const Dataset& dataset, const std::string& split,
                                  const SequenceOptions& options);

class SequenceSampler {
 public:
  // `droppable` marker rules come from occlusion (protected / droppable names).
  SequenceSampler(const SequenceSplit& split, const MarkerSampleLayout& layout,
                  const SequenceOptions& options, const OcclusionOptions& occlusion,
                  const std::vector<std::string>& marker_names, const std::string& where);
  int input_size() const { return layout_.input_size(); }
  int output_size() const { return 3 * num_markers_; }
  int num_markers() const { return num_markers_; }
  int length() const { return options_.length; }
  // Windows available (start positions over all runs).
  int64_t num_windows() const;
  // One window drawn from `rng`: x [T, input_size], y [T, 3M], w [T, M].
  void sample(Rng& rng, float* x, float* y, float* w) const;
  // The window starting at `start` (an index of the window positions, < num_windows())
  // with augmentation drawn from rng (the validation set: fixed starts, seeded rng).
  void window(int64_t start, Rng& rng, float* x, float* y, float* w) const;

 private:
  const SequenceSplit* split_;
  MarkerSampleLayout layout_;
  SequenceOptions options_;
  int num_markers_ = 0;
  std::vector<int> droppable_;
  std::vector<int64_t> window_starts_;
};

}  // namespace fingertrack
