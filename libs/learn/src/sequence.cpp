#include "fingertrack/learn/sequence.h"

#include "fingertrack/io/manifest.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>
#include <utility>

#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/strings.h"
#include "fingertrack/io/session.h"
#include "fingertrack/runtime/object_space.h"

namespace fingertrack::learn {

namespace {

const std::vector<std::string>& sequence_occlusion_names() {
  static const std::vector<std::string> n = {"temporal", "recorded", "per-frame", "none"};
  return n;
}

bool finite3(const float* p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// "S2_01" or "S2_01 [36, 42) s" (the manifest entry's time range).
std::string piece_label(const std::string& session, const SessionUsage& u) {
  if (std::isnan(u.start_s) && std::isnan(u.end_s)) return session;
  auto end = [](double v, const char* open) { return std::isnan(v) ? std::string(open) : fixed(v, 2); };
  return session + " [" + end(u.start_s, "start") + ", " + end(u.end_s, "end") + ") s";
}

}  // namespace

std::string SequenceSplit::left_out_note() const {
  if (left_out.empty()) return "";
  return "; " + name + ": " + std::to_string(left_out.size()) + " of " + std::to_string(pieces) +
         " pieces give no window of " + std::to_string(length) + " frames (" + core::join(left_out, ", ") +
         "); " + std::to_string(frames_in_no_window) + " of " + std::to_string(frames) +
         " frames in no window";
}

SequenceOptions sequence_options_in_frames(const SequenceOptions& options, const TrainingSet& dataset) {
  options.validate("sequence options");
  SequenceOptions out = options;
  if (options.length_s == 0.0 && options.burn_in_s == 0.0) return out;
  double fps = 0.0;
  std::string first;
  for (const SessionUsage& u : dataset.sessions) {
    if (u.split != "train" && u.split != "val") continue;
    const double f = io::read_session_info(u.path).fps;
    if (first.empty()) {
      fps = f;
      first = u.path;
    }
    FT_CHECK_INPUT(std::abs(f - fps) <= 1e-6 * fps, u.path, "runs at ", f, " Hz and ", first, " at ", fps,
                   " Hz: marker.sequence.length_s / burn_in_s need one frame rate (give length and burn_in in "
                   "frames instead)");
  }
  FT_CHECK_INPUT(fps > 0.0, dataset.manifest_path, "no train or val session to take the frame rate from");
  const std::string p = "marker.sequence.";
  if (options.length_s > 0.0) {
    out.length = int(std::lround(options.length_s * fps));
    out.length_s = 0.0;
    FT_CHECK_INPUT(out.length >= 2, "training config", p, "length_s = ", options.length_s, " s is ", out.length,
                   " frames at ", fps, " Hz: a window needs at least 2");
  }
  if (options.burn_in_s > 0.0) {
    out.burn_in = int(std::lround(options.burn_in_s * fps));
    out.burn_in_s = 0.0;
  }
  FT_CHECK_INPUT(out.burn_in < out.length, "training config", p, "burn-in of ", out.burn_in,
                 " frames is not shorter than the window of ", out.length, " frames at ", fps, " Hz");
  core::log_info("marker.sequence: windows of ", out.length, " frames (", fixed(out.length / fps, 3), " s at ", fps,
           " Hz), the first ", out.burn_in, " (", fixed(out.burn_in / fps, 3), " s) without loss");
  out.validate("sequence options");
  return out;
}

const char* to_string(SequenceOcclusion k) { return sequence_occlusion_names()[size_t(k)].c_str(); }

SequenceOcclusion parse_sequence_occlusion(const std::string& text, const std::string& where) {
  const std::vector<std::string>& names = sequence_occlusion_names();
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == text) return SequenceOcclusion(i);
  throw core::InputError(where, "sequence occlusion \"" + text + "\": expected " + core::join(names));
}

// SequenceOptions::validate: train_options.cpp, with the other config checks.

SequenceSplit load_sequence_split(const TrainingSet& dataset, const std::string& split,
                                  const SequenceOptions& options) {
  options.validate("sequence options");
  FT_ASSERT(options.length_s == 0.0 && options.burn_in_s == 0.0,
            "load_sequence_split needs the window in frames (sequence_options_in_frames)");
  const int M = dataset.num_markers();
  FT_ASSERT(M > 0 && M <= runtime::kMaxObjectSpaceMarkers, "dataset with ", M, " markers");
  SequenceSplit out;
  out.name = split;
  out.num_markers = M;
  out.length = options.length;
  std::vector<float> scratch(size_t(3 * M));
  std::ostringstream why;  // per session, for the error when no run is long enough
  bool any_session = false;
  int64_t longest = 0;
  for (size_t i = 0; i < dataset.sessions.size(); ++i) {
    const SessionUsage& u = dataset.sessions[i];
    if (u.split != split) continue;
    any_session = true;
    io::SessionReadOptions ro;
    ro.imu = ro.truth = ro.fused = ro.pred = false;
    // The same frames as the dataset: the manifest entry's time range.
    io::ManifestEntry entry;
    entry.file = entry.path = u.path;
    entry.subject = u.subject;
    entry.split = u.split;
    entry.start_s = u.start_s;
    entry.end_s = u.end_s;
    const io::Session s = io::read_entry_session(entry, ro);
    FT_CHECK_INPUT(s.marker_names == dataset.marker_names, u.path, "session '", s.session,
                   "' has markers ", core::join(s.marker_names), " but the dataset ", dataset.name,
                   " has ", core::join(dataset.marker_names), " (the file changed since it was loaded)");
    FT_CHECK_INPUT(s.num_frames == u.frames, u.path, "session '", s.session, "' has ",
                   s.num_frames, " frames, the dataset counted ", u.frames,
                   " (the file changed since it was loaded)");
    const int64_t base = out.frames;
    out.frames += s.num_frames;
    out.p_W.insert(out.p_W.end(), s.markers_p_W.begin(), s.markers_p_W.end());
    out.time.insert(out.time.end(), s.time.begin(), s.time.end());
    out.seen.resize(size_t(out.frames) * M);
    int64_t unaligned = 0, gaps = 0, session_longest = 0, in_windows = 0;
    int64_t begin = -1;  // start of the open run, -1 = none
    auto close = [&](int64_t end) {
      if (begin < 0) return;
      out.run_begin.push_back(base + begin);
      out.run_end.push_back(base + end);
      out.run_session.push_back(int32_t(i));
      session_longest = std::max(session_longest, end - begin);
      if (end - begin >= options.length) in_windows += end - begin;
      begin = -1;
    };
    for (int64_t t = 0; t < s.num_frames; ++t) {
      const float* p = &s.markers_p_W[size_t(t) * 3 * M];
      uint8_t* seen = &out.seen[size_t(base + t) * M];
      for (int m = 0; m < M; ++m)
        seen[m] = s.markers_visible[size_t(t) * M + m] != 0 && finite3(p + 3 * m);
      // On all seen markers; a sampler aligning on the alignment markers only also leaves out
      // the windows with a frame that does not align on those.
      const bool aligns = runtime::to_object_space(dataset.template_H, p, seen, false,
                                          dataset.alignment_markers, scratch.data(),
                                          nullptr) == core::AlignStatus::kOk;
      const bool gap = t > 0 && s.time[size_t(t)] - s.time[size_t(t - 1)] > options.max_gap_s;
      gaps += gap;
      if (gap) close(t);
      if (!aligns) {
        ++unaligned;
        close(t);
        continue;
      }
      if (begin < 0) begin = t;
    }
    close(s.num_frames);
    longest = std::max(longest, session_longest);
    ++out.pieces;
    out.frames_in_no_window += s.num_frames - in_windows;
    if (session_longest < options.length)
      out.left_out.push_back(piece_label(s.session, u) + ": " + std::to_string(s.num_frames) + " frames, " +
                             fixed(s.num_frames / s.fps, 2) + " s");
    why << " " << s.session << ": " << s.num_frames << " frames, longest run " << session_longest
        << " (" << unaligned << " frames without an alignment on the seen markers, " << gaps
        << " time gaps > max_gap_s = " << options.max_gap_s << " s);";
  }
  FT_CHECK_INPUT(any_session, dataset.manifest_path, "the dataset has no ", split, " session");
  FT_CHECK_INPUT(longest >= options.length, dataset.manifest_path, "the ", split,
                 " split has no run of at least length = ", options.length,
                 " frames (a run: frames of one session without a time gap, each aligning on "
                 "its seen markers):",
                 why.str());
  if (!out.left_out.empty())
    core::log_warn("sequence windows: the ", split, " split's ", out.left_out.size(), " of ", out.pieces,
             " pieces without a run of ", options.length, " frames give no window: ", core::join(out.left_out, ", "),
             " (", out.frames_in_no_window, " of ", out.frames, " frames in no window)");
  return out;
}

SequenceSampler::SequenceSampler(const SequenceSplit& split, const MarkerSampleLayout& layout,
                                 const SequenceOptions& options,
                                 const OcclusionOptions& occlusion,
                                 const std::vector<std::string>& marker_names,
                                 const std::string& where, const SequenceSplit* recorded_from)
    : split_(&split),
      layout_(layout),
      options_(options),
      num_markers_(layout.num_markers()),
      recorded_(recorded_from ? recorded_from : &split) {
  options.validate(where);
  const int M = num_markers_;
  FT_ASSERT(split.num_markers == M && int(marker_names.size()) == M,
            "sequence split, layout and marker names disagree on the number of markers");
  FT_ASSERT(M <= runtime::kMaxObjectSpaceMarkers, "too many markers: ", M);
  // Same count draws and droppable rules as the per-frame sampler (mode "counts").
  OcclusionOptions counts = occlusion;
  counts.mode = options.per_frame_weight > 0.0 ? OcclusionMode::kCounts : OcclusionMode::kNone;
  per_frame_.emplace(counts, layout, marker_names, std::vector<VisibilityPattern>{}, where);
  droppable_ = per_frame_->droppable();
  may_drop_.assign(size_t(M), 0);
  for (int m : droppable_) may_drop_[size_t(m)] = 1;
  // Alignment-capable markers as evaluate's scenarios count them: the markers the model
  // aligns on.
  capable_.assign(size_t(M), layout.inputs.align_on_all_visible ? 1 : 0);
  if (!layout.inputs.align_on_all_visible)
    for (int a : layout.alignment_markers) capable_[size_t(a)] = 1;
  const int num_capable = int(std::count(capable_.begin(), capable_.end(), uint8_t(1)));
  FT_CHECK_INPUT(options.min_visible <= num_capable, where, "min_visible = ", options.min_visible,
                 ": more than the ", num_capable, " alignment-capable markers (",
                 layout.inputs.align_on_all_visible ? "every marker: the model aligns on all "
                                                      "visible markers"
                                                    : "the alignment markers",
                 ")");
  // Windows: every start whose frames all align on their seen markers the way the layout
  // aligns (the split's runs align on all seen markers).
  std::vector<float> scratch(size_t(3 * M));
  for (size_t r = 0; r < split.run_begin.size(); ++r) {
    int64_t ok_from = split.run_begin[r];
    for (int64_t f = split.run_begin[r]; f <= split.run_end[r]; ++f) {
      const bool ok = f < split.run_end[r] &&
                      align_frame(f, &split.seen[size_t(f) * M], scratch.data(), nullptr);
      if (ok) continue;
      for (int64_t s = ok_from; s + options.length <= f; ++s) window_starts_.push_back(s);
      ok_from = f + 1;
    }
  }
  FT_CHECK_INPUT(!window_starts_.empty(), where, "the ", split.name,
                 " split has no run of at least length = ", options.length,
                 " frames that align on their seen ",
                 layout.inputs.align_on_all_visible ? "markers" : "alignment markers");
  kind_sampler_ = DiscreteSampler({options.temporal_weight, options.recorded_weight,
                                   options.per_frame_weight, options.none_weight});
  if (options.recorded_weight > 0.0) {
    const SequenceSplit& r = *recorded_;
    FT_ASSERT(r.num_markers == M, "recorded visibility of ", r.num_markers, " markers for ", M);
    for (size_t k = 0; k < r.run_begin.size(); ++k)
      for (int64_t s = r.run_begin[k]; s + options.length <= r.run_end[k]; ++s)
        recorded_starts_.push_back(s);
    bool any = false;
    for (size_t i = 0; i < r.seen.size() && !any; ++i)
      any = !r.seen[i] && may_drop_[i % size_t(M)];
    FT_CHECK_INPUT(any && !recorded_starts_.empty(), where, "recorded_weight = ",
                   options.recorded_weight, ": the ", r.name, " split has no ",
                   any ? "run of length frames" : "recorded occlusion of a droppable marker",
                   " to replay");
  }
  occlusion::ScenarioOptions so;
  so.min_visible = options.min_visible;
  so.temporal_mean_visible_s = options.mean_visible_s;
  temporal_ = occlusion::TemporalMaskGenerator(M, options.max_duration_s, so, capable_, may_drop_);
  augmented_.assign(size_t(options.length) * M, 0);
  last_seen_.assign(size_t(M), 0.0);
  held_.assign(size_t(3 * M), 0.0f);
}

int64_t SequenceSampler::num_windows() const { return int64_t(window_starts_.size()); }

int64_t SequenceSampler::window_first_frame(int64_t start) const {
  FT_ASSERT(start >= 0 && start < num_windows(), "window ", start, " of ", num_windows());
  return window_starts_[size_t(start)];
}

void SequenceSampler::sample(Rng& rng, float* x, float* y, float* w) const {
  window(int64_t(uniform_index(rng, uint64_t(window_starts_.size()))), rng, x, y, w);
}

bool SequenceSampler::align_frame(int64_t row, const uint8_t* visible, float* x,
                                  core::Alignment* X) const {
  return runtime::to_object_space(layout_.template_H, &split_->p_W[size_t(row) * 3 * num_markers_],
                         visible, !layout_.inputs.align_on_all_visible, layout_.alignment_markers,
                         x, X) == core::AlignStatus::kOk;
}

bool SequenceSampler::keeps_min_visible(const uint8_t* visible, const uint8_t* seen) const {
  int shown = 0, recorded = 0;
  for (int m = 0; m < num_markers_; ++m) {
    if (!capable_[size_t(m)]) continue;
    shown += visible[m] != 0;
    recorded += seen[m] != 0;
  }
  return shown >= std::min(options_.min_visible, recorded);
}

void SequenceSampler::window(int64_t start, Rng& rng, float* x, float* y, float* w) const {
  FT_ASSERT(start >= 0 && start < num_windows(), "window ", start, " of ", num_windows());
  const int M = num_markers_, T = options_.length, I = input_size();
  const int64_t first = window_starts_[size_t(start)];
  const SequenceOcclusion kind = SequenceOcclusion(kind_sampler_.sample(rng));
  std::fill(augmented_.begin(), augmented_.end(), uint8_t(0));
  if (kind == SequenceOcclusion::kTemporal) {
    occlusion::ScenarioRng r(rng());
    temporal_.generate(&split_->time[size_t(first)], T, r, augmented_.data());
  } else if (kind == SequenceOcclusion::kRecorded) {
    // The recorded visibility of a window of the source split, replayed.
    const int64_t src =
        recorded_starts_[size_t(uniform_index(rng, uint64_t(recorded_starts_.size())))];
    for (int64_t i = 0; i < int64_t(T) * M; ++i)
      augmented_[size_t(i)] = !recorded_->seen[size_t(src * M + i)] && may_drop_[size_t(i % M)];
  }
  const float cap = layout_.inputs.time_since_seen_cap_s;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int mask_at = 3 * M, time_at = 3 * M + (layout_.inputs.marker_input_mask ? M : 0);
  uint8_t visible[runtime::kMaxObjectSpaceMarkers];
  std::fill(last_seen_.begin(), last_seen_.end(), double(nan));
  std::fill(held_.begin(), held_.end(), 0.0f);
  for (int t = 0; t < T; ++t) {
    const int64_t row = first + t;
    const uint8_t* seen = &split_->seen[size_t(row) * M];
    const uint8_t* aug = &augmented_[size_t(t) * M];
    float* xt = x + size_t(t) * I;
    core::Alignment X;
    bool aligned = false;
    if (kind == SequenceOcclusion::kPerFrame) {
      // OcclusionSampler's draw (k from `counts`, re-drawn on a refused frame, then fewer).
      const int k = per_frame_->draw_counts(rng, visible, [&](uint8_t* v) {
        for (int m = 0; m < M; ++m) v[m] = v[m] && seen[m];
        return keeps_min_visible(v, seen) && align_frame(row, v, xt, &X);
      });
      aligned = k > 0;
    } else {
      for (int m = 0; m < M; ++m) visible[m] = seen[m] && !aug[m];
      // Real and augmented occlusions together may break the rule: give back augmented
      // alignment-capable markers, lowest index first.
      if (!keeps_min_visible(visible, seen))
        for (int m = 0; m < M && !keeps_min_visible(visible, seen); ++m)
          if (capable_[size_t(m)] && seen[m]) visible[m] = 1;
      aligned = align_frame(row, visible, xt, &X);
    }
    if (!aligned && kind != SequenceOcclusion::kPerFrame) {
      // The augmented alignment-capable markers back, the others stay hidden.
      for (int m = 0; m < M; ++m)
        if (capable_[size_t(m)] && seen[m]) visible[m] = 1;
      aligned = align_frame(row, visible, xt, &X);
    }
    if (!aligned) {  // the frame as recorded (every window frame aligns on its seen markers)
      std::memcpy(visible, seen, size_t(M));
      const bool ok = align_frame(row, visible, xt, &X);
      FT_ASSERT(ok, "frame ", row, " of a sequence window does not align on its seen markers");
    }
    const double now = split_->time[size_t(row)];
    for (int m = 0; m < M; ++m) {
      if (visible[m]) last_seen_[size_t(m)] = now;
      if (layout_.inputs.hold_hidden_inputs) {
        // The runtime's rule: the object-space position of the last frame it was seen.
        float* c = xt + 3 * m;
        float* h = &held_[size_t(3 * m)];
        if (visible[m])
          std::copy(c, c + 3, h);
        else
          std::copy(h, h + 3, c);
      }
      if (layout_.inputs.marker_input_mask) xt[mask_at + m] = visible[m] ? 1.0f : 0.0f;
      if (layout_.inputs.time_since_seen_inputs) {
        const double last = last_seen_[size_t(m)];
        xt[time_at + m] = visible[m]        ? 0.0f
                          : std::isnan(last) ? cap
                                             : std::min(float(now - last), cap);
      }
    }
    const Eigen::Matrix3d R_OW = X.R.transpose();
    const float* p = &split_->p_W[size_t(row) * 3 * M];
    float* yt = y + size_t(t) * 3 * M;
    float* wt = w + size_t(t) * M;
    for (int m = 0; m < M; ++m) {
      wt[m] = (seen[m] && t >= options_.burn_in) ? 1.0f : 0.0f;
      if (!seen[m]) {
        yt[3 * m] = yt[3 * m + 1] = yt[3 * m + 2] = 0.0f;
        continue;
      }
      const Eigen::Vector3d q =
          R_OW * (Eigen::Vector3d(p[3 * m], p[3 * m + 1], p[3 * m + 2]) - X.t);
      for (int k = 0; k < 3; ++k) yt[3 * m + k] = float(q[k]);
    }
  }
}

}  // namespace fingertrack::learn
