#pragma once
// Occlusion statistics of a session, from the visibility mask only (never from NaN):
// how much each marker is missing, how long occlusions last, how many markers are hidden
// at once. Used by `inspect`, the simulator's summary and the tests. Pure functions.
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/io/session.h"

namespace fingertrack::io {

// One occlusion: a maximal run of frames in which a marker is not visible.
struct OcclusionEvent {
  int marker = 0;
  int64_t first_frame = 0;
  int64_t num_frames = 0;
  double duration_s = 0.0;  // num_frames / fps
  // The run touches the first or last frame, so its true length is unknown (it is counted
  // with the length seen).
  bool censored = false;
};

struct OcclusionStatsOptions {
  // Occlusions shorter than this (strictly) count as short (0.36 s is the threshold the
  // reports use; 21.6 frames at 60 fps).
  double short_threshold_s = 0.36;
  // Keep the list of events in the result (they are always counted).
  bool keep_events = true;
  void validate() const;  // throws InputError naming the field
};

// Percentiles and short fraction of a set of occlusion durations.
struct DurationSummary {
  int64_t count = 0;
  double p50_s = 0.0, p90_s = 0.0, p99_s = 0.0;  // 0 when count == 0
  double mean_s = 0.0, max_s = 0.0;
  double short_threshold_s = 0.0;
  double short_fraction = 0.0;  // events with duration < threshold, over count (0 if none)
};

struct MarkerMissing {
  std::string name;
  int64_t missing_frames = 0;
  double missing_percent = 0.0;  // of the session's frames (0 for an empty session)
  int64_t num_events = 0;
  double longest_s = 0.0;
};

struct OcclusionStats {
  int64_t num_frames = 0;
  int num_markers = 0;
  double fps = 0.0;
  std::vector<MarkerMissing> markers;     // in session order
  int64_t missing_marker_frames = 0;      // over all markers and frames
  double missing_percent = 0.0;           // of T * M
  std::vector<OcclusionEvent> events;     // by marker, then frame (if keep_events)
  std::vector<double> event_durations_s;  // same order as events; always filled
  DurationSummary durations;
  // occluded_at_once[k] = number of frames with exactly k markers hidden, k = 0..M.
  std::vector<int64_t> occluded_at_once;
  int64_t fully_visible_frames = 0;       // = occluded_at_once[0]
  double fully_visible_percent = 0.0;
};

// Needs s.markers_visible ([T, M]); throws InputError(s.session, ...) if it is missing.
std::vector<OcclusionEvent> find_occlusion_events(const Session& s);
OcclusionStats compute_occlusion_stats(const Session& s, const OcclusionStatsOptions& options = {});

// Linear interpolation between closest ranks (numpy's default): q in [0, 100].
// `values` need not be sorted; empty -> 0.
double percentile(std::vector<double> values, double q);
DurationSummary summarize_durations(const std::vector<double>& durations_s, double short_threshold_s);

}  // namespace fingertrack::io
