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
// Rule: a scenario never hides a marker when that would leave fewer than `min_visible`
// visible alignment-capable markers (counting the scenario's own occlusions only): a per-frame
// draw skips such a marker, a temporal event that would break it is not started (it is
// counted in events_suppressed and the marker draws a new gap). Only `recorded` ignores the
// rule: it replays what a real capture did.
#include <cstdint>
#include <string>
#include <vector>

namespace fingertrack::eval {

enum class ScenarioKind { kPerFrame, kReferenceMix, kTemporal, kRecorded };

struct ScenarioSpec {
  std::string name;
  ScenarioKind kind = ScenarioKind::kPerFrame;
  int k = 0;                    // kPerFrame: markers hidden per frame
  double max_duration_s = 0.0;  // kTemporal: occlusion durations U(0, max_duration_s)
  bool temporal() const { return kind == ScenarioKind::kTemporal || kind == ScenarioKind::kRecorded; }
};

// Every valid scenario name, in a stable order.
std::vector<std::string> scenario_names();
// Throws InputError(where, ...) listing the valid names for an unknown one.
ScenarioSpec parse_scenario(const std::string& name, const std::string& where = "--scenario");

struct ScenarioOptions {
  uint64_t seed = 1;               // masks are a pure function of (scenario, seed, stream id)
  int min_visible = 3;             // alignment-capable markers that always stay visible (>= 0)
  double temporal_mean_visible_s = 3.0;  // mean visible gap between occlusions of a marker
  // kRecorded: the circular shift is drawn in [min, max] fraction of the session length.
  double recorded_min_shift = 0.25, recorded_max_shift = 0.75;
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
  bool is_occluded(int64_t t, int m) const { return occluded[size_t(t) * num_markers + m] != 0; }
};

// Throws InputError when the scenario cannot be met by the layout (e.g. per-frame-k4 with
// only 5 markers and min_visible 3 of them alignment-capable) or lacks its input.
OcclusionMask make_occlusion_mask(const ScenarioSpec& spec, const ScenarioOptions& options,
                                  const MaskContext& context);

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

}  // namespace fingertrack::eval
