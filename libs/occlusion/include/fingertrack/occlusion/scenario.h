#pragma once
// Occlusion scenarios: seeded, reproducible masks of markers to hide from a method, applied
// on top of a session's recorded visibility. Errors are then scored on the session's
// complete frames (where the truth of every marker is known).
//
// Scenarios (by name):
//   none, per-frame-k0 .. per-frame-k4   every frame independently: exactly k markers
//                                        hidden, drawn uniformly among the occludable ones
//   reference-mix                        every frame: k drawn from {1: 0.70, 2: 0.17,
//                                        3: 0.08, 4: 0.05} (the reference's augmentation)
//   temporal-0-1s, temporal-0-3s         the pessimistic temporal scenario: each marker runs
//                                        its own event process through time, visible gaps
//                                        exponential (mean `temporal_mean_visible_s`), then
//                                        an occlusion lasting U(0, max) seconds
//   recorded                             the session's own recorded visibility, replayed
//                                        with a seeded circular time shift so that the hidden
//                                        samples fall on frames whose truth is known
//                                        (recorded_shifts replays, scores pooled)
//   ghosts                               nothing hidden, but garbage shown as visible: frames
//                                        whose markers are all scattered over metres, two
//                                        markers with swapped labels, single markers spiking
//                                        away (ScenarioOptions::ghost_*). A ghost sample counts
//                                        as hidden in the scores: its truth is the recorded
//                                        position, which the method must estimate.
// Rule: a scenario never hides a marker when that would leave fewer than `min_visible`
// visible alignment-capable markers (counting the scenario's own occlusions only): a per-frame
// draw skips such a marker, a temporal event that would break it is not started (it is
// counted in events_suppressed and the marker draws a new gap). Only `recorded` ignores the
// rule: it replays what a real capture did.
#include <cstdint>
#include <string>
#include <vector>

namespace fingertrack::occlusion {

enum class ScenarioFamily { kPerFrame, kReferenceMix, kTemporal, kRecorded, kGhosts };

struct ScenarioSpec {
  std::string name;
  ScenarioFamily family = ScenarioFamily::kPerFrame;
  int k = 0;                    // kPerFrame: markers hidden per frame
  double max_duration_s = 0.0;  // kTemporal: occlusion durations U(0, max_duration_s)
  bool temporal() const { return family == ScenarioFamily::kTemporal || family == ScenarioFamily::kRecorded; }
};

// Every valid scenario name, in a stable order.
std::vector<std::string> scenario_names();
// Throws InputError(where, ...) listing the valid names for an unknown one.
ScenarioSpec parse_scenario(const std::string& name, const std::string& where = "--scenario");

struct ScenarioOptions;

// What a scenario does, for people: the report's "Scenarios" section and docs/scenarios.md's table
// come from here, with the numbers of the options it runs with.
struct ScenarioDefinition {
  std::string name;
  std::string hidden;    // what is hidden
  std::string duration;  // for how long
  std::string process;   // by what process
};
ScenarioDefinition define_scenario(const ScenarioSpec& spec, const ScenarioOptions& options);
// "| scenario | what is hidden | for how long | process |" and one row per name.
std::string scenario_table_markdown(const std::vector<std::string>& names, const ScenarioOptions& options);

struct ScenarioOptions {
  uint64_t seed = 1;               // masks are a pure function of (scenario, seed, stream id)
  int min_visible = 3;             // alignment-capable markers that always stay visible (>= 0)
  double temporal_mean_visible_s = 3.0;  // mean visible gap between occlusions of a marker
  // kRecorded: the circular shift is drawn in [min, max] fraction of the session length.
  double recorded_min_shift = 0.25, recorded_max_shift = 0.75;
  // kRecorded: how many times each session is replayed, each replay with its own shift
  // (MaskContext::repeat picks one): one random draw in [min, max], the others spaced evenly
  // from it, circularly. Replay 0 is the same whatever this is. A short take has few gaps, and
  // one placement of them is a noisy score.
  int recorded_shifts = 1;
  // ghosts: fraction of frames with every marker scattered uniformly over a cube of
  // ghost_scatter_m around its position, of frames with two labels swapped, and of frames
  // with one marker moved by a length drawn log-uniformly in [0.05, ghost_spike_max_m] m.
  double ghost_scatter_frames = 0.05, ghost_swap_frames = 0.05, ghost_spike_frames = 0.1;
  double ghost_scatter_m = 4.0, ghost_spike_max_m = 2.0;
  // Throws InputError("scenario options", ...) naming the field, its value and the rule.
  void validate() const;
};

// What a scenario needs to know about one stream (one session).
struct MaskContext {
  int64_t num_frames = 0;
  int num_markers = 0;
  const double* time = nullptr;             // [T] seconds (temporal scenarios)
  std::vector<uint8_t> alignment_capable;   // [M] 1 = counts for min_visible; empty = all
  const uint8_t* recorded_visible = nullptr;  // [T, M] (kRecorded)
  uint64_t stream_id = 0;                   // mixes into the seed: sessions differ
  int repeat = 0;  // kRecorded: which of ScenarioOptions::recorded_shifts replays (0-based)
};

struct OcclusionEvent {
  int marker = 0;
  int64_t first_frame = 0;
  double start_s = 0.0;
  double duration_s = 0.0;   // as drawn (the mask holds the frames in [start, start + duration))
  bool truncated = false;    // the stream ended before the event did
};

struct OcclusionMask {
  int64_t num_frames = 0;
  int num_markers = 0;
  std::vector<uint8_t> occluded;          // [T, M] 1 = hidden by the scenario
  // [T, M] seconds since the current hidden run of that marker began (0 on its first
  // frame), NaN where the marker is not hidden. Defined from the mask alone, the same way
  // for every scenario.
  std::vector<float> time_since_occlusion;
  std::vector<OcclusionEvent> events;     // kTemporal only
  int64_t events_suppressed = 0;          // kTemporal: starts refused by the min_visible rule
  int64_t draws_short = 0;                // kPerFrame / mix: frames where fewer than k could be hidden
  // kGhosts (empty otherwise), [T, M]: the method sees marker ghost_from's recorded position
  // plus ghost_offset ([T, M, 3], metres) as visible in place of this marker; -1 = no ghost.
  // Ghost samples are also set in `occluded` (scored as hidden). See ghost_position().
  std::vector<int8_t> ghost_from;
  std::vector<float> ghost_offset;
  bool is_occluded(int64_t t, int m) const { return occluded[size_t(t) * num_markers + m] != 0; }
};

// Throws InputError when the scenario cannot be met by the layout (e.g. per-frame-k4 with
// only 5 markers and min_visible 3 of them alignment-capable) or lacks its input.
OcclusionMask make_occlusion_mask(const ScenarioSpec& spec, const ScenarioOptions& options,
                                  const MaskContext& context);

// The position shown for marker m in frame t when the mask puts a ghost there and its source
// marker is recorded in that frame (frame_p_W: 3M, frame_visible: M of the recording); false
// otherwise (then the sample is hidden like any occluded one).
template <typename Real>
bool ghost_position(const OcclusionMask& mask, int64_t t, int m, const Real* frame_p_W,
                    const uint8_t* frame_visible, Real* out) {
  if (mask.ghost_from.empty()) return false;
  const size_t i = size_t(t) * size_t(mask.num_markers) + size_t(m);
  const int src = mask.ghost_from[i];
  if (src < 0 || !frame_visible[src]) return false;
  for (int k = 0; k < 3; ++k) out[k] = frame_p_W[3 * src + k] + Real(mask.ghost_offset[3 * i + k]);
  return true;
}

class ScenarioRng;

// The temporal scenario's event process with its state allocated once, for callers that
// draw many masks of one layout (the training windows of learn/sequence.h): make_occlusion_mask
// runs kTemporal through it, so the same generator state gives the same mask.
class TemporalMaskGenerator {
 public:
  TemporalMaskGenerator() = default;
  // alignment_capable: [M] 1 = counts for min_visible, empty = all (MaskContext's rule).
  // occludable: [M] 1 = may be hidden, empty = all; a marker that may not be hidden draws no
  // events and never counts as hidden. Throws InputError for invalid options or a negative
  // max_duration_s.
  TemporalMaskGenerator(int num_markers, double max_duration_s, const ScenarioOptions& options,
                        std::vector<uint8_t> alignment_capable = {},
                        std::vector<uint8_t> occludable = {});
  // Overwrites occluded [T, M] for the frames at `time` [T] (seconds, non-decreasing),
  // drawing from `rng`; appends the events to `events` when given. Returns the number of
  // starts refused by the min_visible rule. No allocation when `events` is null.
  int64_t generate(const double* time, int64_t num_frames, ScenarioRng& rng, uint8_t* occluded,
                   std::vector<OcclusionEvent>* events = nullptr);
  int num_markers() const { return num_markers_; }

 private:
  int num_markers_ = 0;
  double max_duration_s_ = 0.0, mean_visible_s_ = 1.0;
  int min_visible_ = 0, num_capable_ = 0;
  std::vector<uint8_t> capable_, occludable_;
  // Per marker, reset by generate().
  std::vector<double> next_start_, end_;
  std::vector<uint8_t> active_;
  std::vector<int64_t> event_of_;  // index into *events of the running event, -1 = none
};

// Recomputes time_since_occlusion from `occluded` (exposed for tests and custom masks).
void compute_time_since_occlusion(const double* time, OcclusionMask* mask);

// Small deterministic generator (splitmix64 seeding + xoshiro256**), so masks are identical
// on every platform and standard library.
class ScenarioRng {
 public:
  explicit ScenarioRng(uint64_t seed);
  uint64_t next();
  double uniform();                 // [0, 1)
  int below(int n);                 // uniform integer in [0, n)
  double exponential(double mean);  // mean > 0

 private:
  uint64_t s_[4];
};

}  // namespace fingertrack::occlusion
