#include "fingertrack/occlusion/scenario.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <utility>

#include <Eigen/Core>

#include "fingertrack/core/error.h"
#include "fingertrack/core/hash.h"
#include "fingertrack/core/strings.h"

namespace fingertrack::occlusion {

namespace {

constexpr int kMaxPerFrameK = 4;
// Reference augmentation: P(k) for k = 1..4.
constexpr double kReferenceMix[4] = {0.70, 0.17, 0.08, 0.05};

uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

// Number of alignment-capable markers and of others.
struct Capability {
  std::vector<uint8_t> capable;  // [M]
  int num_capable = 0;
};

Capability capability(const MaskContext& c) {
  Capability cap;
  if (c.alignment_capable.empty()) {
    cap.capable.assign(c.num_markers, 1);
  } else {
    cap.capable = c.alignment_capable;
  }
  cap.num_capable = int(std::count(cap.capable.begin(), cap.capable.end(), uint8_t(1)));
  return cap;
}

// Hides k markers of one frame: a random order, skipping a capable marker when hiding it
// would leave fewer than min_visible capable ones. Returns how many were hidden.
int hide_k(int k, const Capability& cap, int min_visible, ScenarioRng& rng, int* order,
           uint8_t* frame_occluded) {
  const int M = int(cap.capable.size());
  std::iota(order, order + M, 0);
  for (int i = M - 1; i > 0; --i) std::swap(order[i], order[rng.below(i + 1)]);
  int hidden = 0, capable_visible = cap.num_capable;
  for (int i = 0; i < M && hidden < k; ++i) {
    const int m = order[i];
    if (cap.capable[m]) {
      if (capable_visible - 1 < min_visible) continue;
      --capable_visible;
    }
    frame_occluded[m] = 1;
    ++hidden;
  }
  return hidden;
}

void make_per_frame(const ScenarioSpec& spec, const ScenarioOptions& opt, const MaskContext& c,
                    ScenarioRng& rng, OcclusionMask* mask) {
  const Capability cap = capability(c);
  const int M = c.num_markers;
  const int occludable = (M - cap.num_capable) + std::max(0, cap.num_capable - opt.min_visible);
  const int max_k = spec.family == ScenarioFamily::kReferenceMix ? 4 : spec.k;
  FT_CHECK_INPUT(max_k <= occludable, "scenario " + spec.name,
                 "needs up to ", max_k, " hidden markers per frame, but the layout has ", M,
                 " markers of which ", cap.num_capable, " are alignment-capable and ",
                 opt.min_visible, " of those must stay visible (at most ", occludable,
                 " can be hidden)");
  std::vector<int> order(M);
  for (int64_t t = 0; t < c.num_frames; ++t) {
    int k = spec.k;
    if (spec.family == ScenarioFamily::kReferenceMix) {
      const double u = rng.uniform();
      double acc = 0.0;
      k = 4;
      for (int i = 0; i < 4; ++i) {
        acc += kReferenceMix[i];
        if (u < acc) {
          k = i + 1;
          break;
        }
      }
    }
    const int hidden = hide_k(k, cap, opt.min_visible, rng, order.data(),
                              mask->occluded.data() + size_t(t) * M);
    if (hidden < k) ++mask->draws_short;
  }
}

void make_temporal(const ScenarioSpec& spec, const ScenarioOptions& opt, const MaskContext& c,
                   ScenarioRng& rng, OcclusionMask* mask) {
  FT_CHECK_INPUT(c.time != nullptr || c.num_frames == 0, "scenario " + spec.name,
                 "needs the frame times");
  TemporalMaskGenerator generator(c.num_markers, spec.max_duration_s, opt, c.alignment_capable);
  mask->events_suppressed +=
      generator.generate(c.time, c.num_frames, rng, mask->occluded.data(), &mask->events);
}

void make_recorded(const ScenarioSpec& spec, const ScenarioOptions& opt, const MaskContext& c,
                   ScenarioRng& rng, OcclusionMask* mask) {
  FT_CHECK_INPUT(c.recorded_visible != nullptr || c.num_frames == 0, "scenario " + spec.name,
                 "needs the recorded visibility");
  const int64_t T = c.num_frames;
  const int M = c.num_markers;
  if (T == 0) return;
  FT_ASSERT(c.repeat >= 0 && c.repeat < opt.recorded_shifts, "recorded replay ", c.repeat, " of ",
            opt.recorded_shifts);
  // One draw per stream, the replays evenly spaced from it (circularly in [min, max]): replay 0
  // is the single draw whatever the number of replays.
  double v = rng.uniform() + double(c.repeat) / double(opt.recorded_shifts);
  v -= std::floor(v);
  const double u = opt.recorded_min_shift + v * (opt.recorded_max_shift - opt.recorded_min_shift);
  const int64_t shift = std::min<int64_t>(T - 1, int64_t(std::floor(u * double(T))));
  for (int64_t t = 0; t < T; ++t) {
    const int64_t src = (t + shift) % T;
    for (int m = 0; m < M; ++m)
      mask->occluded[size_t(t) * M + m] = c.recorded_visible[size_t(src) * M + m] ? 0 : 1;
  }
}

void make_ghosts(const ScenarioOptions& opt, const MaskContext& c, ScenarioRng& rng,
                 OcclusionMask* mask) {
  const int64_t T = c.num_frames;
  const int M = c.num_markers;
  mask->ghost_from.assign(size_t(T) * M, int8_t(-1));
  mask->ghost_offset.assign(size_t(T) * M * 3, 0.0f);
  FT_CHECK_INPUT(M <= 127, "scenario ghosts", M, " markers; at most 127 supported");
  const double a = opt.ghost_scatter_frames, b = a + opt.ghost_swap_frames,
               c3 = b + opt.ghost_spike_frames;
  for (int64_t t = 0; t < T && M > 0; ++t) {
    const double u = rng.uniform();
    const size_t row = size_t(t) * M;
    auto ghost = [&](int m, int from, const Eigen::Vector3d& offset) {
      mask->ghost_from[row + m] = int8_t(from);
      mask->occluded[row + m] = 1;
      for (int k = 0; k < 3; ++k) mask->ghost_offset[3 * (row + m) + k] = float(offset[k]);
    };
    if (u < a) {
      for (int m = 0; m < M; ++m) {
        Eigen::Vector3d o;
        for (int k = 0; k < 3; ++k) o[k] = (rng.uniform() - 0.5) * opt.ghost_scatter_m;
        ghost(m, m, o);
      }
    } else if (u < b && M >= 2) {
      const int i = rng.below(M);
      const int j = (i + 1 + rng.below(M - 1)) % M;
      ghost(i, j, Eigen::Vector3d::Zero());
      ghost(j, i, Eigen::Vector3d::Zero());
    } else if (u < c3) {
      Eigen::Vector3d d;
      for (int k = 0; k < 3; ++k) d[k] = rng.uniform() - 0.5;
      if (d.norm() < 1e-6) d = Eigen::Vector3d::UnitX();
      const double len = 0.05 * std::pow(opt.ghost_spike_max_m / 0.05, rng.uniform());
      const int m = rng.below(M);
      ghost(m, m, d.normalized() * len);
    }
  }
}

}  // namespace

ScenarioRng::ScenarioRng(uint64_t seed) {
  uint64_t x = seed;
  for (auto& s : s_) s = core::splitmix64(x);
}

uint64_t ScenarioRng::next() {
  const uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double ScenarioRng::uniform() { return double(next() >> 11) * 0x1.0p-53; }

int ScenarioRng::below(int n) {
  FT_ASSERT(n > 0, "below(", n, ")");
  return int(uniform() * double(n));
}

double ScenarioRng::exponential(double mean) {
  FT_ASSERT(mean > 0, "exponential mean ", mean);
  return -mean * std::log1p(-uniform());
}

TemporalMaskGenerator::TemporalMaskGenerator(int num_markers, double max_duration_s,
                                             const ScenarioOptions& options,
                                             std::vector<uint8_t> alignment_capable,
                                             std::vector<uint8_t> occludable)
    : num_markers_(num_markers),
      max_duration_s_(max_duration_s),
      mean_visible_s_(options.temporal_mean_visible_s),
      min_visible_(options.min_visible),
      capable_(std::move(alignment_capable)),
      occludable_(std::move(occludable)) {
  options.validate();
  FT_CHECK_INPUT(std::isfinite(max_duration_s) && max_duration_s >= 0.0, "scenario options",
                 "temporal max_duration_s = ", max_duration_s, ": must be finite and >= 0");
  FT_ASSERT(num_markers >= 0, "temporal mask for ", num_markers, " markers");
  if (capable_.empty()) capable_.assign(size_t(num_markers), 1);
  if (occludable_.empty()) occludable_.assign(size_t(num_markers), 1);
  FT_ASSERT(int(capable_.size()) == num_markers && int(occludable_.size()) == num_markers,
            "temporal mask: ", capable_.size(), " capability and ", occludable_.size(),
            " occludable flags for ", num_markers, " markers");
  num_capable_ = int(std::count(capable_.begin(), capable_.end(), uint8_t(1)));
  next_start_.assign(size_t(num_markers), 0.0);
  end_.assign(size_t(num_markers), 0.0);
  active_.assign(size_t(num_markers), 0);
  event_of_.assign(size_t(num_markers), -1);
}

int64_t TemporalMaskGenerator::generate(const double* time, int64_t num_frames, ScenarioRng& rng,
                                        uint8_t* occluded, std::vector<OcclusionEvent>* events) {
  const int M = num_markers_;
  std::fill(occluded, occluded + size_t(num_frames) * size_t(M), uint8_t(0));
  if (num_frames == 0) return 0;
  int64_t suppressed = 0;
  const double t0 = time[0];
  for (int m = 0; m < M; ++m) {
    active_[m] = 0;
    end_[m] = 0.0;
    event_of_[m] = -1;
    if (occludable_[m]) next_start_[m] = t0 + rng.exponential(mean_visible_s_);
  }
  int capable_visible = num_capable_;
  for (int64_t f = 0; f < num_frames; ++f) {
    const double t = time[f];
    for (int m = 0; m < M; ++m) {  // events that ended
      if (active_[m] && t >= end_[m]) {
        active_[m] = 0;
        event_of_[m] = -1;
        if (capable_[m]) ++capable_visible;
        next_start_[m] = end_[m] + rng.exponential(mean_visible_s_);
      }
    }
    for (int m = 0; m < M; ++m) {  // events that start
      if (!occludable_[m]) continue;
      while (!active_[m] && t >= next_start_[m]) {
        if (capable_[m] && capable_visible - 1 < min_visible_) {
          ++suppressed;
          next_start_[m] = t + rng.exponential(mean_visible_s_);
          continue;
        }
        const double duration = rng.uniform() * max_duration_s_;
        const double start = next_start_[m];
        if (start + duration <= t) {
          // Shorter than the time to this frame: it fell between two frames and hid nothing.
          if (events) events->push_back({m, f, start, duration, false});
          next_start_[m] = start + duration + rng.exponential(mean_visible_s_);
          continue;
        }
        if (events) {
          event_of_[m] = int64_t(events->size());
          events->push_back({m, f, start, duration, false});
        }
        active_[m] = 1;
        end_[m] = start + duration;
        if (capable_[m]) --capable_visible;
      }
      if (active_[m]) occluded[size_t(f) * M + m] = 1;
    }
  }
  for (int m = 0; m < M; ++m)
    if (active_[m] && event_of_[m] >= 0) (*events)[size_t(event_of_[m])].truncated = true;
  return suppressed;
}

namespace {

// Every scenario: the one list scenario_names(), parse_scenario() and the definitions read.
std::vector<ScenarioSpec> scenario_table() {
  std::vector<ScenarioSpec> t;
  auto add = [&](std::string name, ScenarioFamily family, int k = 0, double max_s = 0.0) {
    ScenarioSpec s;
    s.name = std::move(name);
    s.family = family;
    s.k = k;
    s.max_duration_s = max_s;
    t.push_back(s);
  };
  add("none", ScenarioFamily::kPerFrame, 0);
  for (int k = 0; k <= kMaxPerFrameK; ++k) add("per-frame-k" + std::to_string(k), ScenarioFamily::kPerFrame, k);
  add("reference-mix", ScenarioFamily::kReferenceMix);
  add("temporal-0-1s", ScenarioFamily::kTemporal, 0, 1.0);
  add("temporal-0-3s", ScenarioFamily::kTemporal, 0, 3.0);
  add("recorded", ScenarioFamily::kRecorded);
  add("ghosts", ScenarioFamily::kGhosts);
  return t;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string percent(double fraction) { return num(fraction * 100.0) + " %"; }

}  // namespace

std::vector<std::string> scenario_names() {
  std::vector<std::string> names;
  for (const ScenarioSpec& s : scenario_table()) names.push_back(s.name);
  return names;
}

ScenarioSpec parse_scenario(const std::string& name, const std::string& where) {
  for (const ScenarioSpec& s : scenario_table())
    if (s.name == name) return s;
  throw core::InputError(where, "unknown scenario '" + name + "'; valid: " + core::join(scenario_names()));
}

ScenarioDefinition define_scenario(const ScenarioSpec& spec, const ScenarioOptions& o) {
  ScenarioDefinition d;
  d.name = spec.name;
  const std::string rule = "never below " + std::to_string(o.min_visible) + " visible alignment-capable markers";
  switch (spec.family) {
    case ScenarioFamily::kPerFrame:
      if (spec.k == 0) {
        d.hidden = "nothing (the recording's own gaps only; no hidden sample is scored)";
        d.duration = "-";
        d.process = "the markers as recorded";
        break;
      }
      d.hidden = "exactly " + std::to_string(spec.k) + " marker" + (spec.k == 1 ? "" : "s") + " in every frame";
      d.duration = "one frame";
      d.process = "drawn anew each frame, uniformly among the markers that may be hidden (" + rule + ")";
      break;
    case ScenarioFamily::kReferenceMix: {
      std::string mix;
      for (int i = 0; i < 4; ++i) mix += (i ? ", " : "") + std::to_string(i + 1) + ": " + percent(kReferenceMix[i]);
      d.hidden = "1 to 4 markers in every frame (" + mix + " of the frames)";
      d.duration = "one frame";
      d.process = "the reference's training augmentation: k drawn per frame, then k markers as in per-frame-k (" +
                  rule + ")";
      break;
    }
    case ScenarioFamily::kTemporal:
      d.hidden = "each marker on its own, several at once";
      d.duration = "U(0, " + num(spec.max_duration_s) + ") s per occlusion";
      d.process = "per marker, visible for an exponential time (mean " + num(o.temporal_mean_visible_s) +
                  " s), then hidden; an occlusion that would leave fewer than " + std::to_string(o.min_visible) +
                  " alignment-capable markers visible is not started (the pessimistic scenario of the paper)";
      break;
    case ScenarioFamily::kRecorded:
      d.hidden = "the markers the capture itself lost, where it lost them";
      d.duration = "as recorded";
      d.process = "the session's own visibility, shifted in time by U(" + percent(o.recorded_min_shift) + ", " +
                  percent(o.recorded_max_shift) +
                  ") of its length (circularly) so its gaps fall on complete frames whose truth is known; "
                  "ignores the visible-marker rule";
      if (o.recorded_shifts > 1)
        d.process += "; each session replayed " + std::to_string(o.recorded_shifts) +
                     " times, the shifts spread evenly over that range, scores pooled";
      break;
    case ScenarioFamily::kGhosts:
      d.hidden = "nothing, but wrong markers shown as visible (scored as hidden)";
      d.duration = "one frame";
      d.process = percent(o.ghost_scatter_frames) + " of the frames with every marker scattered over a " +
                  num(o.ghost_scatter_m) + " m cube, " + percent(o.ghost_swap_frames) + " with two labels swapped, " +
                  percent(o.ghost_spike_frames) + " with one marker moved 0.05 to " + num(o.ghost_spike_max_m) + " m";
      break;
  }
  return d;
}

std::string scenario_table_markdown(const std::vector<std::string>& names, const ScenarioOptions& options) {
  std::string o = "| scenario | what is hidden | for how long | process |\n|---|---|---|---|\n";
  for (const std::string& n : names) {
    const ScenarioDefinition d = define_scenario(parse_scenario(n), options);
    o += "| `" + d.name + "` | " + d.hidden + " | " + d.duration + " | " + d.process + " |\n";
  }
  return o;
}

void ScenarioOptions::validate() const {
  const std::string w = "scenario options";
  FT_CHECK_INPUT(min_visible >= 0, w, "min_visible = ", min_visible, ": must be >= 0");
  FT_CHECK_INPUT(temporal_mean_visible_s > 0 && std::isfinite(temporal_mean_visible_s), w,
                 "temporal_mean_visible_s = ", temporal_mean_visible_s, ": must be > 0");
  FT_CHECK_INPUT(recorded_min_shift >= 0 && recorded_min_shift <= recorded_max_shift &&
                     recorded_max_shift <= 1,
                 w, "recorded_min_shift = ", recorded_min_shift, ", recorded_max_shift = ",
                 recorded_max_shift, ": need 0 <= min <= max <= 1");
  FT_CHECK_INPUT(recorded_shifts >= 1 && recorded_shifts <= 1000, w, "recorded_shifts = ",
                 recorded_shifts, ": must be in [1, 1000]");
  for (auto [field, v] : {std::pair{"ghost_scatter_frames", ghost_scatter_frames},
                          std::pair{"ghost_swap_frames", ghost_swap_frames},
                          std::pair{"ghost_spike_frames", ghost_spike_frames}})
    FT_CHECK_INPUT(v >= 0.0 && v <= 1.0, w, field, " = ", v, ": must be in [0, 1]");
  FT_CHECK_INPUT(ghost_scatter_frames + ghost_swap_frames + ghost_spike_frames <= 1.0, w,
                 "ghost_scatter_frames + ghost_swap_frames + ghost_spike_frames = ",
                 ghost_scatter_frames + ghost_swap_frames + ghost_spike_frames,
                 ": must be <= 1 (fractions of the frames)");
  FT_CHECK_INPUT(std::isfinite(ghost_scatter_m) && ghost_scatter_m >= 0.0, w,
                 "ghost_scatter_m = ", ghost_scatter_m, ": must be finite and >= 0");
  FT_CHECK_INPUT(std::isfinite(ghost_spike_max_m) && ghost_spike_max_m >= 0.05, w,
                 "ghost_spike_max_m = ", ghost_spike_max_m, ": must be finite and >= 0.05");
}

OcclusionMask make_occlusion_mask(const ScenarioSpec& spec, const ScenarioOptions& options,
                                  const MaskContext& context) {
  options.validate();
  FT_ASSERT(context.num_frames >= 0 && context.num_markers >= 0, "bad mask context");
  FT_ASSERT(context.alignment_capable.empty() ||
                int(context.alignment_capable.size()) == context.num_markers,
            "alignment_capable has ", context.alignment_capable.size(), " entries for ",
            context.num_markers, " markers");
  OcclusionMask mask;
  mask.num_frames = context.num_frames;
  mask.num_markers = context.num_markers;
  mask.occluded.assign(size_t(context.num_frames) * context.num_markers, 0);
  // One generator per (seed, stream, scenario family): adding a session leaves the others' masks
  // unchanged.
  uint64_t mix = options.seed;
  const uint64_t a = core::splitmix64(mix);
  uint64_t mix2 = a ^ (context.stream_id * 0xd1b54a32d192ed03ULL) ^ uint64_t(spec.family) << 56 ^
                  uint64_t(spec.k) << 48;
  ScenarioRng rng(core::splitmix64(mix2));
  switch (spec.family) {
    case ScenarioFamily::kPerFrame:
    case ScenarioFamily::kReferenceMix: make_per_frame(spec, options, context, rng, &mask); break;
    case ScenarioFamily::kTemporal: make_temporal(spec, options, context, rng, &mask); break;
    case ScenarioFamily::kRecorded: make_recorded(spec, options, context, rng, &mask); break;
    case ScenarioFamily::kGhosts: make_ghosts(options, context, rng, &mask); break;
  }
  if (context.time) {
    compute_time_since_occlusion(context.time, &mask);
  } else {
    mask.time_since_occlusion.assign(mask.occluded.size(), 0.0f);
    for (size_t i = 0; i < mask.occluded.size(); ++i)
      if (!mask.occluded[i]) mask.time_since_occlusion[i] = std::numeric_limits<float>::quiet_NaN();
  }
  return mask;
}

void compute_time_since_occlusion(const double* time, OcclusionMask* mask) {
  const int M = mask->num_markers;
  mask->time_since_occlusion.assign(mask->occluded.size(), std::numeric_limits<float>::quiet_NaN());
  for (int m = 0; m < M; ++m) {
    double run_start = 0.0;
    bool in_run = false;
    for (int64_t t = 0; t < mask->num_frames; ++t) {
      const size_t i = size_t(t) * M + m;
      if (!mask->occluded[i]) {
        in_run = false;
        continue;
      }
      if (!in_run) {
        in_run = true;
        run_start = time[t];
      }
      mask->time_since_occlusion[i] = float(time[t] - run_start);
    }
  }
}

}  // namespace fingertrack::occlusion
