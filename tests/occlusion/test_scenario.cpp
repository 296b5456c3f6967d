// Occlusion scenarios: every scenario's mask properties, determinism per seed and stream id,
// exact k, the reference mixture, uniform 0-3 s durations, the min-visible rule, the
// recorded shift, time since occlusion, and bad names.
#include "fingertrack/occlusion/scenario.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/hash.h"
#include "test_support.h"

namespace fingertrack::occlusion {
namespace {

std::vector<double> times(int64_t T, double fps) {
  std::vector<double> t(T);
  for (int64_t i = 0; i < T; ++i) t[i] = double(i) / fps;
  return t;
}

MaskContext context(int64_t T, int M, const std::vector<double>& t, uint64_t stream = 0) {
  MaskContext c;
  c.num_frames = T;
  c.num_markers = M;
  c.time = t.data();
  c.stream_id = stream;
  return c;
}

int hidden_in_frame(const OcclusionMask& m, int64_t t) {
  int n = 0;
  for (int i = 0; i < m.num_markers; ++i) n += m.is_occluded(t, i);
  return n;
}

TEST(Scenario, NamesParseAndUnknownListsValid) {
  for (const auto& n : scenario_names()) EXPECT_EQ(parse_scenario(n).name, n);
  EXPECT_EQ(parse_scenario("per-frame-k2").k, 2);
  EXPECT_EQ(parse_scenario("temporal-0-3s").max_duration_s, 3.0);
  const std::string msg = fingertrack::testing::error_of([] { parse_scenario("sometimes"); });
  EXPECT_NE(msg.find("unknown scenario 'sometimes'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("reference-mix"), std::string::npos) << msg;
  EXPECT_NE(msg.find("temporal-0-3s"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--scenario"), std::string::npos) << msg;
}

// Every scenario is defined for people from the same list the code parses, with the numbers
// of the options; docs/scenarios.md's table is that text for the default options.
TEST(Scenario, EveryScenarioIsDefinedAndTheReadmeSaysTheSame) {
  ScenarioOptions o;
  for (const auto& n : scenario_names()) {
    const ScenarioDefinition d = define_scenario(parse_scenario(n), o);
    EXPECT_EQ(d.name, n);
    EXPECT_FALSE(d.hidden.empty() || d.duration.empty() || d.process.empty()) << n;
  }
  EXPECT_NE(define_scenario(parse_scenario("temporal-0-3s"), o).duration.find("U(0, 3) s"), std::string::npos);
  EXPECT_NE(define_scenario(parse_scenario("recorded"), o).process.find("U(25 %, 75 %)"), std::string::npos);
  o.temporal_mean_visible_s = 1.5;
  EXPECT_NE(define_scenario(parse_scenario("temporal-0-1s"), o).process.find("mean 1.5 s"), std::string::npos);
  const std::string table = scenario_table_markdown(scenario_names(), ScenarioOptions{});
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), int(scenario_names().size()) + 2);
  std::ifstream in(std::string(FT_SOURCE_DIR) + "/docs/scenarios.md");
  std::stringstream readme;
  readme << in.rdbuf();
  EXPECT_NE(readme.str().find(table), std::string::npos)
      << "docs/scenarios.md should hold the scenario table exactly as the code defines it:\n" << table;
}

// A [T, M] recorded visibility with gaps of every marker, 4 of 9 markers alignment-capable.
struct Layout {
  static constexpr int64_t T = 1200;
  static constexpr int M = 9;
  std::vector<double> t = times(T, 60);
  std::vector<uint8_t> vis = std::vector<uint8_t>(size_t(T) * M, 1);
  Layout() {
    for (int64_t f = 0; f < T; ++f)
      for (int i = 0; i < M; ++i) vis[size_t(f) * M + i] = (f / (7 + 5 * i)) % 6 != 5;
  }
  MaskContext context(uint64_t stream = 0) const {
    MaskContext c = occlusion::context(T, M, t, stream);
    c.recorded_visible = vis.data();
    c.alignment_capable = {1, 1, 1, 1, 0, 0, 0, 0, 0};
    return c;
  }
};

bool same_floats(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!(a[i] == b[i] || (std::isnan(a[i]) && std::isnan(b[i])))) return false;
  return true;
}

// What every scenario's mask guarantees: its shape, 0/1 entries, the min-visible rule (all
// but recorded, which replays a capture, and ghosts, whose scattered frames show every
// marker as garbage), events only for the temporal kind, ghosts only for ghosts, and a
// time_since_occlusion equal to the one recomputed from the mask alone.
TEST(Scenario, EveryMaskHasTheGuaranteedProperties) {
  const Layout L;
  const MaskContext c = L.context();
  ScenarioOptions o;
  o.temporal_mean_visible_s = 1.0;
  for (const std::string& name : scenario_names()) {
    SCOPED_TRACE(name);
    const ScenarioSpec spec = parse_scenario(name);
    const OcclusionMask m = make_occlusion_mask(spec, o, c);
    ASSERT_EQ(m.num_frames, L.T);
    ASSERT_EQ(m.num_markers, L.M);
    ASSERT_EQ(m.occluded.size(), size_t(L.T) * L.M);
    ASSERT_EQ(m.time_since_occlusion.size(), size_t(L.T) * L.M);
    int64_t hidden = 0;
    for (int64_t f = 0; f < L.T; ++f) {
      int capable_visible = 0;
      for (int i = 0; i < L.M; ++i) {
        const uint8_t v = m.occluded[size_t(f) * L.M + i];
        ASSERT_LE(v, 1);
        hidden += v;
        if (i < 4) capable_visible += !v;
      }
      if (spec.family != ScenarioFamily::kRecorded && spec.family != ScenarioFamily::kGhosts) {
        ASSERT_GE(capable_visible, o.min_visible) << "frame " << f;
      }
    }
    if (name == "none" || name == "per-frame-k0") EXPECT_EQ(hidden, 0);
    else EXPECT_GT(hidden, 0);
    EXPECT_EQ(!m.events.empty(), spec.family == ScenarioFamily::kTemporal);
    EXPECT_EQ(!m.ghost_from.empty(), spec.family == ScenarioFamily::kGhosts);
    for (size_t s = 0; s < m.ghost_from.size(); ++s)
      if (m.ghost_from[s] >= 0) {
        EXPECT_TRUE(m.occluded[s]);
      }
    for (const OcclusionEvent& e : m.events) {
      EXPECT_GE(e.duration_s, 0.0);
      EXPECT_LT(e.duration_s, spec.max_duration_s);
      if (e.start_s + e.duration_s > L.t[size_t(e.first_frame)]) {
        EXPECT_TRUE(m.is_occluded(e.first_frame, e.marker));
      }
    }
    OcclusionMask again = m;
    again.time_since_occlusion.clear();
    compute_time_since_occlusion(L.t.data(), &again);
    EXPECT_TRUE(same_floats(again.time_since_occlusion, m.time_since_occlusion));
  }
}

// A mask is a pure function of (scenario, seed, stream id): each of the three changes it,
// repeating them does not, and a stream's mask does not depend on the other streams drawn.
TEST(Scenario, DeterministicPerSeedAndStreamId) {
  const Layout L;
  for (const std::string& name : scenario_names()) {
    if (name == "none" || name == "per-frame-k0") continue;
    SCOPED_TRACE(name);
    const ScenarioSpec spec = parse_scenario(name);
    ScenarioOptions o;
    o.seed = 5;
    const OcclusionMask a = make_occlusion_mask(spec, o, L.context(2));
    (void)make_occlusion_mask(spec, o, L.context(3));
    const OcclusionMask b = make_occlusion_mask(spec, o, L.context(2));
    EXPECT_EQ(a.occluded, b.occluded);
    EXPECT_EQ(a.ghost_from, b.ghost_from);
    EXPECT_TRUE(same_floats(a.ghost_offset, b.ghost_offset));
    EXPECT_NE(a.occluded, make_occlusion_mask(spec, o, L.context(4)).occluded) << "stream id";
    o.seed = 6;
    EXPECT_NE(a.occluded, make_occlusion_mask(spec, o, L.context(2)).occluded) << "seed";
  }
}

// The recorded scenario replays the recording's own gaps shifted by a fraction of the
// length drawn in [recorded_min_shift, recorded_max_shift], ignoring min_visible.
TEST(Scenario, RecordedShiftFollowsTheOptions) {
  const int64_t T = 200;
  const auto t = times(T, 60);
  std::vector<uint8_t> vis(size_t(T), 1);
  for (int64_t f = 40; f < 45; ++f) vis[size_t(f)] = 0;  // one marker, hidden 5 frames
  MaskContext c = context(T, 1, t);
  c.recorded_visible = vis.data();
  auto shift_of = [&](const ScenarioOptions& o) {
    const OcclusionMask m = make_occlusion_mask(parse_scenario("recorded"), o, c);
    int64_t first = -1, hidden = 0;
    for (int64_t f = 0; f < T; ++f) {
      if (m.is_occluded(f, 0) && first < 0 && !m.is_occluded((f + T - 1) % T, 0)) first = f;
      hidden += m.is_occluded(f, 0);
    }
    EXPECT_EQ(hidden, 5);  // the single marker is hidden although min_visible is 3
    return (40 - first + T) % T;
  };
  ScenarioOptions o;
  o.recorded_min_shift = o.recorded_max_shift = 0.5;
  EXPECT_EQ(shift_of(o), 100);
  o.recorded_min_shift = o.recorded_max_shift = 0.1;
  EXPECT_EQ(shift_of(o), 20);
  o = ScenarioOptions();
  std::vector<int64_t> shifts;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    o.seed = seed;
    shifts.push_back(shift_of(o));
    EXPECT_GE(shifts.back(), 50);
    EXPECT_LE(shifts.back(), 150);
  }
  std::sort(shifts.begin(), shifts.end());
  EXPECT_GT(std::unique(shifts.begin(), shifts.end()) - shifts.begin(), 10) << "the shift is drawn";
  o.recorded_min_shift = 0.8;
  o.recorded_max_shift = 0.7;
  EXPECT_THROW(o.validate(), core::InputError);
  o = ScenarioOptions();
  for (int bad : {0, -1, 1001}) {
    o.recorded_shifts = bad;
    EXPECT_THROW(o.validate(), core::InputError) << bad;
  }

  // Several replays: one draw per stream, the replays evenly spaced from it over [min, max]
  // (circularly); replay 0 is the single draw above.
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    ScenarioOptions one;
    one.seed = seed;
    c.repeat = 0;
    const int64_t single = shift_of(one);
    ScenarioOptions four = one;
    four.recorded_shifts = 4;
    std::vector<int64_t> s4;
    for (int r = 0; r < 4; ++r) {
      c.repeat = r;
      s4.push_back(shift_of(four));
      EXPECT_GE(s4.back(), 50) << "seed " << seed << " replay " << r;
      EXPECT_LE(s4.back(), 150) << "seed " << seed << " replay " << r;
    }
    EXPECT_EQ(s4[0], single) << "seed " << seed;
    std::sort(s4.begin(), s4.end());
    for (int r = 1; r < 4; ++r) EXPECT_NEAR(double(s4[r] - s4[r - 1]), 25.0, 1.0) << "seed " << seed;
  }
  c.repeat = 0;
  ScenarioOptions three;
  three.recorded_shifts = 3;
  EXPECT_NE(define_scenario(parse_scenario("recorded"), three).process.find("replayed 3 times"), std::string::npos);
}

TEST(Scenario, SameSeedSameMaskOtherSeedOtherMask) {
  const auto t = times(2000, 60);
  for (const std::string name : {"per-frame-k2", "reference-mix", "temporal-0-3s"}) {
    ScenarioOptions o;
    o.seed = 7;
    const auto a = make_occlusion_mask(parse_scenario(name), o, context(2000, 9, t));
    const auto b = make_occlusion_mask(parse_scenario(name), o, context(2000, 9, t));
    EXPECT_EQ(a.occluded, b.occluded) << name;
    o.seed = 8;
    const auto c = make_occlusion_mask(parse_scenario(name), o, context(2000, 9, t));
    EXPECT_NE(a.occluded, c.occluded) << name;
    o.seed = 7;
    const auto d = make_occlusion_mask(parse_scenario(name), o, context(2000, 9, t, 1));
    EXPECT_NE(a.occluded, d.occluded) << name << ": streams must differ";
  }
}

TEST(Scenario, PerFrameKIsExact) {
  const auto t = times(3000, 60);
  for (int k = 0; k <= 4; ++k) {
    const auto m = make_occlusion_mask(parse_scenario("per-frame-k" + std::to_string(k)), {},
                                       context(3000, 9, t));
    for (int64_t f = 0; f < 3000; ++f) ASSERT_EQ(hidden_in_frame(m, f), k) << "frame " << f;
    EXPECT_EQ(m.draws_short, 0);
  }
  // Every marker gets hidden about equally often (uniform draw): 3000 * 2 / 9 = 667 each.
  const auto m = make_occlusion_mask(parse_scenario("per-frame-k2"), {}, context(3000, 9, t));
  for (int i = 0; i < 9; ++i) {
    int n = 0;
    for (int64_t f = 0; f < 3000; ++f) n += m.is_occluded(f, i);
    EXPECT_NEAR(n, 667, 90) << "marker " << i;
  }
}

TEST(Scenario, ReferenceMixFrequencies) {
  const int64_t T = 20000;
  const auto t = times(T, 60);
  const auto m = make_occlusion_mask(parse_scenario("reference-mix"), {}, context(T, 9, t));
  int count[5] = {0, 0, 0, 0, 0};
  for (int64_t f = 0; f < T; ++f) ++count[hidden_in_frame(m, f)];
  EXPECT_EQ(count[0], 0);
  EXPECT_NEAR(count[1] / double(T), 0.70, 0.015);
  EXPECT_NEAR(count[2] / double(T), 0.17, 0.012);
  EXPECT_NEAR(count[3] / double(T), 0.08, 0.008);
  EXPECT_NEAR(count[4] / double(T), 0.05, 0.007);
}

TEST(Scenario, PerFrameRespectsAlignmentCapableMinimum) {
  const auto t = times(500, 60);
  MaskContext c = context(500, 6, t);
  c.alignment_capable = {1, 1, 1, 1, 0, 0};  // 4 capable, 3 must stay: 1 + 2 hideable
  const auto m = make_occlusion_mask(parse_scenario("per-frame-k3"), {}, c);
  for (int64_t f = 0; f < 500; ++f) {
    ASSERT_EQ(hidden_in_frame(m, f), 3);
    int capable_visible = 0;
    for (int i = 0; i < 4; ++i) capable_visible += !m.is_occluded(f, i);
    ASSERT_GE(capable_visible, 3);
  }
  EXPECT_THROW(make_occlusion_mask(parse_scenario("per-frame-k4"), {}, c), core::InputError);
  ScenarioOptions none;
  none.min_visible = 0;
  EXPECT_NO_THROW(make_occlusion_mask(parse_scenario("per-frame-k4"), none, c));
}

TEST(Scenario, TemporalDurationsUniformZeroToThree) {
  const int64_t T = 60 * 60 * 20;  // 20 minutes at 60 fps
  const auto t = times(T, 60);
  ScenarioOptions o;
  o.min_visible = 0;  // no suppression: the raw event process
  const auto m = make_occlusion_mask(parse_scenario("temporal-0-3s"), o, context(T, 9, t));
  ASSERT_GT(m.events.size(), 1500u);
  std::vector<int> hist(6, 0);
  double sum = 0, sum_sq = 0;
  for (const auto& e : m.events) {
    ASSERT_GE(e.duration_s, 0.0);
    ASSERT_LT(e.duration_s, 3.0);
    sum += e.duration_s;
    sum_sq += e.duration_s * e.duration_s;
    ++hist[std::min(5, int(e.duration_s / 0.5))];
  }
  const double n = double(m.events.size());
  EXPECT_NEAR(sum / n, 1.5, 0.06);
  EXPECT_NEAR(sum_sq / n - (sum / n) * (sum / n), 0.75, 0.05);
  // Chi-square over six equal bins, 5 degrees of freedom: 20.5 is the 0.999 quantile.
  double chi2 = 0;
  for (int c : hist) chi2 += (c - n / 6) * (c - n / 6) / (n / 6);
  EXPECT_LT(chi2, 20.5);
  EXPECT_EQ(m.events_suppressed, 0);
  // An event hides its marker from the first frame at or after its start while
  // t < start + duration.
  for (const auto& e : m.events) {
    const int64_t f = e.first_frame;
    ASSERT_GE(t[f], e.start_s - 1e-9);
    if (e.start_s + e.duration_s > t[f]) {
      ASSERT_TRUE(m.is_occluded(f, e.marker));
    }
    if (f + 1 < T && e.start_s + e.duration_s > t[f + 1]) {
      ASSERT_TRUE(m.is_occluded(f + 1, e.marker));
    }
  }
}

TEST(Scenario, TemporalKeepsMinVisible) {
  const int64_t T = 20000;
  const auto t = times(T, 60);
  ScenarioOptions o;
  o.temporal_mean_visible_s = 0.3;  // very frequent occlusions: the rule must bind
  MaskContext c = context(T, 9, t);
  c.alignment_capable = {1, 1, 1, 1, 1, 0, 0, 0, 0};
  const auto m = make_occlusion_mask(parse_scenario("temporal-0-3s"), o, c);
  EXPECT_GT(m.events_suppressed, 0);
  for (int64_t f = 0; f < T; ++f) {
    int capable_visible = 0;
    for (int i = 0; i < 5; ++i) capable_visible += !m.is_occluded(f, i);
    ASSERT_GE(capable_visible, 3) << "frame " << f;
  }
}

TEST(Scenario, TimeSinceOcclusionFromMask) {
  OcclusionMask m;
  m.num_frames = 5;
  m.num_markers = 1;
  m.occluded = {0, 1, 1, 0, 1};
  const std::vector<double> t = {0.0, 0.1, 0.25, 0.3, 0.4};
  compute_time_since_occlusion(t.data(), &m);
  EXPECT_TRUE(std::isnan(m.time_since_occlusion[0]));
  EXPECT_FLOAT_EQ(m.time_since_occlusion[1], 0.0f);
  EXPECT_FLOAT_EQ(m.time_since_occlusion[2], 0.15f);
  EXPECT_TRUE(std::isnan(m.time_since_occlusion[3]));
  EXPECT_FLOAT_EQ(m.time_since_occlusion[4], 0.0f);
}

TEST(Scenario, RecordedReplaysShiftedVisibility) {
  const int64_t T = 100;
  const auto t = times(T, 60);
  std::vector<uint8_t> vis(T * 2, 1);
  for (int64_t f = 10; f < 20; ++f) vis[f * 2 + 1] = 0;  // marker 1 hidden for 10 frames
  MaskContext c = context(T, 2, t);
  c.recorded_visible = vis.data();
  const auto m = make_occlusion_mask(parse_scenario("recorded"), {}, c);
  int hidden = 0;
  int64_t first = -1;
  for (int64_t f = 0; f < T; ++f) {
    EXPECT_FALSE(m.is_occluded(f, 0));
    if (m.is_occluded(f, 1) && first < 0) first = f;
    hidden += m.is_occluded(f, 1);
  }
  EXPECT_EQ(hidden, 10);
  // Shifted by 25..75 % of the length: never onto the recorded gap itself.
  const int64_t shift = (10 - first + T) % T;
  EXPECT_GE(shift, 25);
  EXPECT_LE(shift, 75);
  EXPECT_FLOAT_EQ(m.time_since_occlusion[size_t(first + 3) * 2 + 1], float(3.0 / 60));
}

TEST(Scenario, GhostsShowGarbageWhereTheTruthIsKnown) {
  const int64_t T = 4000;
  const int M = 9;
  const auto t = times(T, 60);
  ScenarioOptions o;
  const OcclusionMask m = make_occlusion_mask(parse_scenario("ghosts"), o, context(T, M, t));
  ASSERT_EQ(m.ghost_from.size(), size_t(T) * M);
  int64_t scattered = 0, swapped = 0, spiked = 0;
  std::vector<double> p(3 * M);
  std::iota(p.begin(), p.end(), 0.0);
  const std::vector<uint8_t> rv(M, 1);
  for (int64_t f = 0; f < T; ++f) {
    int ghosts = 0, moved = 0;
    for (int i = 0; i < M; ++i) {
      const size_t s = size_t(f) * M + i;
      if (m.ghost_from[s] < 0) continue;
      ++ghosts;
      EXPECT_TRUE(m.occluded[s]);  // scored as hidden
      double q[3];
      ASSERT_TRUE(ghost_position(m, f, i, p.data(), rv.data(), q));
      moved += m.ghost_from[s] == i;
      if (m.ghost_from[s] != i) {
        EXPECT_EQ(q[0], p[3 * m.ghost_from[s]]);  // a swap, no offset
      }
    }
    EXPECT_EQ(ghosts, hidden_in_frame(m, f));
    scattered += ghosts == M;
    swapped += ghosts == 2 && moved == 0;
    spiked += ghosts == 1;
  }
  // 5 % scattered, 5 % swapped, 10 % spiked frames.
  EXPECT_NEAR(double(scattered) / T, 0.05, 0.015);
  EXPECT_NEAR(double(swapped) / T, 0.05, 0.015);
  EXPECT_NEAR(double(spiked) / T, 0.10, 0.02);
  // A ghost whose source is not recorded is no ghost (the sample is simply hidden).
  std::vector<uint8_t> none(M, 0);
  for (int64_t f = 0; f < T; ++f)
    for (int i = 0; i < M; ++i) {
      double q[3];
      EXPECT_FALSE(ghost_position(m, f, i, p.data(), none.data(), q));
    }
  // Other scenarios have no ghosts.
  EXPECT_TRUE(make_occlusion_mask(parse_scenario("per-frame-k1"), o, context(T, M, t)).ghost_from.empty());
  o.ghost_swap_frames = 0.99;
  EXPECT_THROW(o.validate(), core::InputError);
}

// Pins every scenario's mask (FNV-1a over the mask arrays) to the values the generators gave
// when they moved from eval to the occlusion library: training windows and evaluate share
// these generators, so a change of the streams must be deliberate.
uint64_t fnv1a(uint64_t h, const void* data, size_t n) { return core::fnv1a64_bytes(data, n, h); }

uint64_t mask_hash(const OcclusionMask& m) {
  uint64_t h = core::kFnv1aOffset;
  h = fnv1a(h, m.occluded.data(), m.occluded.size());
  h = fnv1a(h, m.ghost_from.data(), m.ghost_from.size());
  h = fnv1a(h, m.ghost_offset.data(), m.ghost_offset.size() * sizeof(float));
  for (const OcclusionEvent& e : m.events) {
    h = fnv1a(h, &e.marker, sizeof e.marker);
    h = fnv1a(h, &e.first_frame, sizeof e.first_frame);
    h = fnv1a(h, &e.start_s, sizeof e.start_s);
    h = fnv1a(h, &e.duration_s, sizeof e.duration_s);
    h = fnv1a(h, &e.truncated, sizeof e.truncated);
  }
  h = fnv1a(h, &m.events_suppressed, sizeof m.events_suppressed);
  h = fnv1a(h, &m.draws_short, sizeof m.draws_short);
  return h;
}

TEST(Scenario, MasksArePinned) {
  const int64_t T = 3000;
  const int M = 9;
  std::vector<double> t = times(T, 60);
  for (int64_t f = 0; f < T; ++f) t[f] += 0.002 * double(f % 3);  // uneven frame times
  std::vector<uint8_t> vis(size_t(T) * M, 1);
  for (int64_t f = 0; f < T; ++f)
    for (int i = 0; i < M; ++i) vis[size_t(f) * M + i] = (f / (11 + 3 * i)) % 5 != 4;
  MaskContext c = context(T, M, t, 3);
  c.recorded_visible = vis.data();
  c.alignment_capable = {1, 1, 1, 1, 0, 0, 0, 0, 0};
  ScenarioOptions o;
  o.seed = 11;
  o.temporal_mean_visible_s = 1.0;  // the min-visible rule binds
  std::string got;
  for (const std::string& name : scenario_names()) {
    const OcclusionMask m = make_occlusion_mask(parse_scenario(name), o, c);
    got += name + " " + std::to_string(mask_hash(m)) + "\n";
  }
  const std::string expected =
      "none 131654172377774021\n"
      "per-frame-k0 131654172377774021\n"
      "per-frame-k1 165810972162964403\n"
      "per-frame-k2 7419667465423214831\n"
      "per-frame-k3 2852705954456854115\n"
      "per-frame-k4 12206631041446603469\n"
      "reference-mix 16975114137251675526\n"
      "temporal-0-1s 17411388800022037373\n"
      "temporal-0-3s 1471071842563793099\n"
      "recorded 1875129174023375511\n"
      "ghosts 6969579238308510658\n";
  EXPECT_EQ(got, expected);
}

TEST(Scenario, TemporalGeneratorIsReusable) {
  // The generator learn's training windows reuse: its state resets on every call, and a
  // marker that may not be hidden never is (nor counts as hidden for the rule).
  const int64_t T = 3000;
  const auto t = times(T, 60);
  ScenarioOptions o;
  o.temporal_mean_visible_s = 0.5;
  std::vector<uint8_t> occludable(9, 1);
  occludable[8] = 0;
  TemporalMaskGenerator reused(9, 3.0, o, {1, 1, 1, 1, 0, 0, 0, 0, 0}, occludable);
  std::vector<uint8_t> a(size_t(T) * 9), b(size_t(T) * 9, 7), c(size_t(T) * 9);
  ScenarioRng r1(5), r2(5), r3(5);
  reused.generate(t.data(), T, r1, a.data());
  ScenarioRng other(6);
  reused.generate(t.data(), 100, other, c.data());  // a shorter mask in between
  const int64_t suppressed = reused.generate(t.data(), T, r2, b.data());
  EXPECT_EQ(a, b);
  TemporalMaskGenerator fresh(9, 3.0, o, {1, 1, 1, 1, 0, 0, 0, 0, 0}, occludable);
  EXPECT_EQ(fresh.generate(t.data(), T, r3, c.data()), suppressed);
  EXPECT_EQ(a, c);
  EXPECT_GT(suppressed, 0);
  int64_t hidden = 0;
  for (int64_t f = 0; f < T; ++f) {
    ASSERT_EQ(a[size_t(f) * 9 + 8], 0);
    int capable_visible = 0;
    for (int i = 0; i < 4; ++i) capable_visible += !a[size_t(f) * 9 + i];
    ASSERT_GE(capable_visible, 3);
    for (int i = 0; i < 9; ++i) hidden += a[size_t(f) * 9 + i];
  }
  EXPECT_GT(hidden, T);
}

TEST(Scenario, BadOptionsNameTheField) {
  ScenarioOptions o;
  o.temporal_mean_visible_s = -1;
  const std::string msg = fingertrack::testing::error_of([&] { o.validate(); });
  EXPECT_NE(msg.find("temporal_mean_visible_s = -1"), std::string::npos) << msg;
}

}  // namespace
}  // namespace fingertrack::occlusion
