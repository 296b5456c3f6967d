#include "fingertrack/io/session_stats.h"

#include <algorithm>
#include <cmath>

#include "fingertrack/core/error.h"

namespace fingertrack::io {
namespace {

void check_mask(const Session& s) {
  const int64_t expected = s.num_frames * s.num_markers();
  FT_CHECK_INPUT(int64_t(s.markers_visible.size()) == expected, s.session,
                 "occlusion statistics need /markers/visible: it holds ", s.markers_visible.size(),
                 " values, expected T x M = ", expected);
  FT_CHECK_INPUT(std::isfinite(s.fps) && s.fps > 0.0, s.session, "occlusion statistics need fps > 0, not ",
                 s.fps);
}

}  // namespace

void OcclusionStatsOptions::validate() const {
  FT_CHECK_INPUT(std::isfinite(short_threshold_s) && short_threshold_s > 0.0, "OcclusionStatsOptions",
                 "short_threshold_s is ", short_threshold_s, ", expected a finite value > 0");
}

namespace {

double sorted_percentile(const std::vector<double>& sorted, double q) {
  FT_ASSERT(q >= 0.0 && q <= 100.0, "percentile q = ", q, " is outside [0, 100]");
  if (sorted.empty()) return 0.0;
  const double pos = q / 100.0 * double(sorted.size() - 1);
  const size_t lo = size_t(std::floor(pos));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double frac = pos - double(lo);
  return sorted[lo] + frac * (sorted[hi] - sorted[lo]);
}

}  // namespace

double percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  return sorted_percentile(values, q);
}

DurationSummary summarize_durations(const std::vector<double>& durations_s, double short_threshold_s) {
  DurationSummary d;
  d.short_threshold_s = short_threshold_s;
  d.count = int64_t(durations_s.size());
  if (durations_s.empty()) return d;
  // One sorted copy for the three percentiles (a dataset summary has ~10^4-10^5 events).
  std::vector<double> sorted = durations_s;
  std::sort(sorted.begin(), sorted.end());
  d.p50_s = sorted_percentile(sorted, 50.0);
  d.p90_s = sorted_percentile(sorted, 90.0);
  d.p99_s = sorted_percentile(sorted, 99.0);
  double sum = 0.0;
  int64_t shorter = 0;
  for (double v : durations_s) {
    sum += v;
    d.max_s = std::max(d.max_s, v);
    if (v < short_threshold_s) ++shorter;
  }
  d.mean_s = sum / double(d.count);
  d.short_fraction = double(shorter) / double(d.count);
  return d;
}

std::vector<OcclusionEvent> find_occlusion_events(const Session& s) {
  check_mask(s);
  const int64_t T = s.num_frames, M = s.num_markers();
  std::vector<OcclusionEvent> events;
  for (int64_t m = 0; m < M; ++m) {
    int64_t t = 0;
    while (t < T) {
      if (s.markers_visible[t * M + m]) {
        ++t;
        continue;
      }
      const int64_t start = t;
      while (t < T && !s.markers_visible[t * M + m]) ++t;
      OcclusionEvent e;
      e.marker = int(m);
      e.first_frame = start;
      e.num_frames = t - start;
      e.duration_s = double(e.num_frames) / s.fps;
      e.censored = start == 0 || t == T;
      events.push_back(e);
    }
  }
  return events;
}

OcclusionStats compute_occlusion_stats(const Session& s, const OcclusionStatsOptions& options) {
  options.validate();
  check_mask(s);
  const int64_t T = s.num_frames, M = s.num_markers();
  OcclusionStats st;
  st.num_frames = T;
  st.num_markers = int(M);
  st.fps = s.fps;
  st.markers.resize(size_t(M));
  for (int64_t m = 0; m < M; ++m) st.markers[m].name = s.marker_names[m];
  st.occluded_at_once.assign(size_t(M + 1), 0);
  for (int64_t t = 0; t < T; ++t) {
    int hidden = 0;
    for (int64_t m = 0; m < M; ++m) {
      if (!s.markers_visible[t * M + m]) {
        ++hidden;
        ++st.markers[m].missing_frames;
      }
    }
    ++st.occluded_at_once[hidden];
    st.missing_marker_frames += hidden;
  }
  for (auto& mm : st.markers) mm.missing_percent = T > 0 ? 100.0 * double(mm.missing_frames) / double(T) : 0.0;
  st.missing_percent = T * M > 0 ? 100.0 * double(st.missing_marker_frames) / double(T * M) : 0.0;
  st.fully_visible_frames = st.occluded_at_once[0];
  st.fully_visible_percent = T > 0 ? 100.0 * double(st.fully_visible_frames) / double(T) : 0.0;

  std::vector<OcclusionEvent> events = find_occlusion_events(s);
  st.event_durations_s.reserve(events.size());
  for (const auto& e : events) {
    MarkerMissing& mm = st.markers[e.marker];
    ++mm.num_events;
    mm.longest_s = std::max(mm.longest_s, e.duration_s);
    st.event_durations_s.push_back(e.duration_s);
  }
  st.durations = summarize_durations(st.event_durations_s, options.short_threshold_s);
  if (options.keep_events) st.events = std::move(events);
  return st;
}

}  // namespace fingertrack::io
