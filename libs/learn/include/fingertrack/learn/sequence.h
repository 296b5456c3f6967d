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
//   input_t   = [ X_t^-1 p_t for visible markers, 0 for hidden (3M; with
//                 layout.inputs.hold_hidden_inputs a hidden marker holds its X^-1 p of the last
//                 window frame it was visible in, 0 when not since the window start)
//               | visible mask (M)                        if layout.inputs.marker_input_mask
//               | time since each marker was last visible (M)
//                                                          if layout.inputs.time_since_seen_inputs
//                 (0 while visible, min(elapsed, cap) while hidden, the cap when not visible
//                 since the window start; cap = layout.inputs.time_since_seen_cap_s) ]
//   target_t  = X_t^-1 p_t for every seen marker (3M; 0 where not seen)
//   weight_t  = per marker: 1 where seen (target known), 0 otherwise; 0 on burn-in frames
// Augmentation never hides a marker that would leave fewer than min_visible seen
// alignment-capable markers visible in a frame (alignment-capable as evaluate counts them: every
// marker when layout.inputs.align_on_all_visible, else the alignment markers); a frame where
// real and augmented occlusions together break the rule gets augmented capable markers back
// (lowest index first); a frame that still does not align gets all of them back, then (a
// per-frame draw refused max_attempts times) is used as recorded.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fingertrack/core/alignment.h"
#include "fingertrack/learn/augmentation.h"
#include "fingertrack/learn/dataset.h"
#include "fingertrack/occlusion/scenario.h"

namespace fingertrack::learn {

// Every frame of a split's sessions (not only the complete ones), world frame.
struct SequenceSplit {
  std::string name;                  // "train" / "val"
  int num_markers = 0;
  int64_t frames = 0;
  std::vector<float> p_W;            // [frames, 3M] metres; NaN where not seen
  std::vector<uint8_t> seen;         // [frames, M] recorded visible with finite coordinates
  std::vector<double> time;          // [frames] seconds (session time)
  // Contiguous runs [begin, end) of frames of one session without a time gap above
  // SequenceOptions::max_gap_s and with a valid alignment on the seen markers in every frame
  // (on all of them; see SequenceSampler::num_windows for the alignment markers).
  std::vector<int64_t> run_begin, run_end;
  std::vector<int32_t> run_session;  // index into TrainingSet::sessions
  // What gives no window: the split's sessions (manifest entries) without a run of `length`
  // frames ("S2_01 [36, 42) s: 90 frames, 1.50 s"), and every frame outside such runs.
  int pieces = 0;                    // sessions of the split
  std::vector<std::string> left_out;
  int64_t frames_in_no_window = 0;
  int length = 0;                    // the window length (frames) it was loaded for
  // "" when every piece gives windows, else "; val: 1 of 3 pieces give no window of 192
  // frames (S2_01 [36, 42) s: 90 frames, 1.50 s); 310 of 2400 frames in no window".
  std::string left_out_note() const;
};

enum class SequenceOcclusion {
  kTemporal,  // "temporal": per-marker events, visible gaps exponential (mean mean_visible_s),
              //             occlusions U(0, max_duration_s) s (evaluate's temporal scenario)
  kRecorded,  // "recorded": the recorded visibility of a window of the training split (or
              //             of the split itself), replayed
  kPerFrame,  // "per-frame": k markers per frame drawn from OcclusionOptions::counts
  kNone,      // "none": only the real occlusions of the data
};
const char* to_string(SequenceOcclusion k);
SequenceOcclusion parse_sequence_occlusion(const std::string& text, const std::string& where);

// SequenceOptions: train_options.h (config keys marker.sequence.*).

// `options` with the window length and burn-in in frames: length_s / burn_in_s converted with
// the frame rate of the dataset's train and val sessions (round(s * fps)), the frame keys kept.
// Logs the conversion. Throws InputError when seconds are given and the sessions have
// different rates (naming two), or the converted window is shorter than 2 frames or not longer
// than its burn-in.
SequenceOptions sequence_options_in_frames(const SequenceOptions& options, const TrainingSet& dataset);

// Builds the sequence splits of a dataset (the sessions the dataset was loaded from, read
// again with every frame; the manifest has no per-session time range, so every frame of a
// session counts). options.length is in frames (sequence_options_in_frames). Sessions
// without a run of options.length frames give no window: a warning names them (and
// SequenceSplit::left_out). Throws InputError naming the sessions when a split has no run of
// at least options.length frames, and naming the file when a session changed since the dataset was
// loaded (other markers or frame count) or no session has that split. The sessions must be
// files (load_training_set; a make_training_set TrainingSet has no paths to re-read).
SequenceSplit load_sequence_split(const TrainingSet& dataset, const std::string& split,
                                  const SequenceOptions& options);

// Keeps a pointer to `split` (which must outlive it). sample() and window() write into
// mutable scratch preallocated by the constructor: no allocation per window, but one sampler
// per thread.
class SequenceSampler {
 public:
  // `droppable` marker rules come from occlusion (protected / droppable names), and so do the
  // per-frame counts (OcclusionOptions::counts, max_attempts). Throws InputError(where, ...)
  // for invalid options, a split without a window, min_visible above the number of
  // alignment-capable markers, or recorded_weight > 0 with no recorded occlusion to replay.
  // `recorded_from`: the split whose recorded visibility "recorded" windows replay (the
  // training split, for a validation sampler); null = `split` itself. Kept as a pointer too.
  SequenceSampler(const SequenceSplit& split, const MarkerSampleLayout& layout,
                  const SequenceOptions& options, const OcclusionOptions& occlusion,
                  const std::vector<std::string>& marker_names, const std::string& where,
                  const SequenceSplit* recorded_from = nullptr);
  int input_size() const { return layout_.input_size(); }
  int output_size() const { return 3 * num_markers_; }
  int num_markers() const { return num_markers_; }
  int length() const { return options_.length; }
  // Windows available (start positions over all runs, in order; with
  // layout.inputs.align_on_all_visible = false, only windows whose every frame also aligns
  // on its seen alignment markers).
  int64_t num_windows() const;
  // The split frame where window `start` (< num_windows()) begins.
  int64_t window_first_frame(int64_t start) const;
  // One window drawn from `rng`: x [T, input_size], y [T, 3M], w [T, M].
  void sample(Rng& rng, float* x, float* y, float* w) const;
  // The window starting at `start` (an index of the window positions, < num_windows())
  // with augmentation drawn from rng (the validation set: fixed starts, seeded rng).
  void window(int64_t start, Rng& rng, float* x, float* y, float* w) const;

 private:
  bool align_frame(int64_t row, const uint8_t* visible, float* x, core::Alignment* X_WO) const;
  bool keeps_min_visible(const uint8_t* visible, const uint8_t* seen) const;

  mutable std::vector<float> held_;  // hold_hidden_inputs: last seen object-space positions
  const SequenceSplit* split_;
  MarkerSampleLayout layout_;
  SequenceOptions options_;
  int num_markers_ = 0;
  std::vector<int> droppable_;
  std::vector<int64_t> window_starts_;
  const SequenceSplit* recorded_ = nullptr;    // visibility source of "recorded" windows
  std::vector<int64_t> recorded_starts_;       // window starts in *recorded_
  std::vector<uint8_t> may_drop_;              // [M] 1 = droppable
  std::vector<uint8_t> capable_;               // [M] 1 = counts for min_visible
  DiscreteSampler kind_sampler_;               // over SequenceOcclusion
  std::optional<OcclusionSampler> per_frame_;  // the count draws (mode counts / none)
  // Scratch.
  mutable occlusion::TemporalMaskGenerator temporal_;
  mutable std::vector<uint8_t> augmented_;     // [T, M]
  mutable std::vector<double> last_seen_;      // [M] seconds, NaN = not since the start
};

}  // namespace fingertrack::learn
