// Occlusion statistics on hand-made visibility masks.
#include <gmock/gmock.h>

#include "fingertrack/core/error.h"
#include "fingertrack/io/session_stats.h"
#include "session_fixture.h"

namespace fingertrack::io {
namespace {

// A session whose mask is given as one string per marker, '1' = visible, '0' = hidden.
Session mask_session(const std::vector<std::string>& rows, double fps = 10.0) {
  Session s;
  s.subject = "S";
  s.session = "mask";
  s.fps = fps;
  for (size_t m = 0; m < rows.size(); ++m) s.marker_names.push_back("m" + std::to_string(m));
  s.resize(int64_t(rows.at(0).size()));
  const int64_t M = int64_t(rows.size());
  for (int64_t m = 0; m < M; ++m) {
    for (int64_t t = 0; t < s.num_frames; ++t) {
      if (rows[m][t] != '1') continue;
      s.markers_visible[t * M + m] = 1;
      for (int k = 0; k < 3; ++k) s.markers_p_W[(t * M + m) * 3 + k] = 0.0f;
    }
  }
  return s;
}

TEST(Percentile, MatchesNumpyLinearInterpolation) {
  // numpy.percentile([1, 2, 3, 4], [0, 50, 90, 99, 100]) = 1, 2.5, 3.7, 3.97, 4
  const std::vector<double> v = {4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(percentile(v, 0), 1.0);
  EXPECT_DOUBLE_EQ(percentile(v, 50), 2.5);
  EXPECT_NEAR(percentile(v, 90), 3.7, 1e-12);
  EXPECT_NEAR(percentile(v, 99), 3.97, 1e-12);
  EXPECT_DOUBLE_EQ(percentile(v, 100), 4.0);
  EXPECT_DOUBLE_EQ(percentile({7.0}, 90), 7.0);
  EXPECT_DOUBLE_EQ(percentile({}, 50), 0.0);
}

TEST(OcclusionEvents, MaximalRunsPerMarker) {
  //                          frame: 0123456789
  const Session s = mask_session({"0011000110",    // runs [0,2) [4,7) [9,10)
                                  "1111111111",    // none
                                  "1101111100"});  // runs [2,3) [8,10)
  const auto ev = find_occlusion_events(s);
  ASSERT_EQ(ev.size(), 5u);
  EXPECT_EQ(ev[0].marker, 0);
  EXPECT_EQ(ev[0].first_frame, 0);
  EXPECT_EQ(ev[0].num_frames, 2);
  EXPECT_TRUE(ev[0].censored);
  EXPECT_EQ(ev[1].first_frame, 4);
  EXPECT_EQ(ev[1].num_frames, 3);
  EXPECT_DOUBLE_EQ(ev[1].duration_s, 0.3);
  EXPECT_FALSE(ev[1].censored);
  EXPECT_EQ(ev[2].first_frame, 9);
  EXPECT_TRUE(ev[2].censored);
  EXPECT_EQ(ev[3].marker, 2);
  EXPECT_EQ(ev[3].first_frame, 2);
  EXPECT_EQ(ev[3].num_frames, 1);
  EXPECT_EQ(ev[4].num_frames, 2);
}

TEST(OcclusionStats, HandComputedCase) {
  const Session s = mask_session({"0011000110", "1111111111", "1101111100"});
  OcclusionStatsOptions opt;
  opt.short_threshold_s = 0.25;
  const OcclusionStats st = compute_occlusion_stats(s, opt);
  EXPECT_EQ(st.num_frames, 10);
  ASSERT_EQ(st.markers.size(), 3u);
  EXPECT_EQ(st.markers[0].missing_frames, 6);
  EXPECT_DOUBLE_EQ(st.markers[0].missing_percent, 60.0);
  EXPECT_EQ(st.markers[0].num_events, 3);
  EXPECT_DOUBLE_EQ(st.markers[0].longest_s, 0.3);
  EXPECT_EQ(st.markers[1].missing_frames, 0);
  EXPECT_EQ(st.markers[2].missing_frames, 3);
  EXPECT_EQ(st.missing_marker_frames, 9);
  EXPECT_DOUBLE_EQ(st.missing_percent, 30.0);
  // Durations 0.2 0.3 0.1 0.1 0.2 -> sorted 0.1 0.1 0.2 0.2 0.3.
  EXPECT_EQ(st.durations.count, 5);
  EXPECT_NEAR(st.durations.p50_s, 0.2, 1e-12);
  EXPECT_NEAR(st.durations.p90_s, 0.26, 1e-12);  // 0.2 + 0.6 * 0.1
  EXPECT_NEAR(st.durations.p99_s, 0.296, 1e-12);
  EXPECT_NEAR(st.durations.mean_s, 0.18, 1e-12);
  EXPECT_NEAR(st.durations.max_s, 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(st.durations.short_fraction, 0.8);  // all but the 0.3 s one
  // Hidden per frame: 1 1 1 0 1 1 1 0 1 2 ... frame by frame:
  // f0: m0   f1: m0   f2: m2   f3: -   f4: m0   f5: m0   f6: m0   f7: -   f8: m2   f9: m0 m2
  EXPECT_EQ(st.occluded_at_once, (std::vector<int64_t>{2, 7, 1, 0}));
  EXPECT_EQ(st.fully_visible_frames, 2);
  EXPECT_DOUBLE_EQ(st.fully_visible_percent, 20.0);
  EXPECT_EQ(st.events.size(), 5u);
  EXPECT_EQ(st.event_durations_s.size(), 5u);

  opt.keep_events = false;
  EXPECT_TRUE(compute_occlusion_stats(s, opt).events.empty());
  EXPECT_EQ(compute_occlusion_stats(s, opt).durations.count, 5);
}

TEST(OcclusionStats, NoOcclusionsAndEmptySession) {
  const OcclusionStats full = compute_occlusion_stats(mask_session({"111", "111"}));
  EXPECT_EQ(full.durations.count, 0);
  EXPECT_EQ(full.durations.p50_s, 0.0);
  EXPECT_EQ(full.fully_visible_frames, 3);
  EXPECT_EQ(full.missing_percent, 0.0);

  Session empty = mask_session({"1"});
  empty.resize(0);
  const OcclusionStats e = compute_occlusion_stats(empty);
  EXPECT_EQ(e.num_frames, 0);
  EXPECT_EQ(e.missing_percent, 0.0);
  EXPECT_EQ(e.occluded_at_once, (std::vector<int64_t>{0, 0}));
}

TEST(OcclusionStats, UsesTheMaskNotNaN) {
  // A mask-less session (read without markers) is refused rather than guessed from NaN.
  Session s = mask_session({"1010"});
  s.markers_visible.clear();
  EXPECT_THROW(compute_occlusion_stats(s), core::InputError);
}

TEST(OcclusionStats, FixtureRunsHaveTheirBuiltInLength) {
  // Marker m of the fixture is hidden in runs of 7 + 5 m frames (marker 0: also 0..2).
  testing::FixtureOptions o;
  o.frames = 600;
  const OcclusionStats st = compute_occlusion_stats(testing::make_fixture_session(o));
  for (const auto& e : st.events) {
    if (e.censored || (e.marker == 0 && e.first_frame == 0)) continue;
    EXPECT_EQ(e.num_frames, 7 + 5 * e.marker) << "marker " << e.marker << " at " << e.first_frame;
  }
}

TEST(OcclusionStatsOptions, ValidateNamesTheField) {
  OcclusionStatsOptions o;
  o.short_threshold_s = -1;
  try {
    o.validate();
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("short_threshold_s is -1"));
  }
}

TEST(SummarizeDurations, ShortIsStrict) {
  const DurationSummary d = summarize_durations({0.36, 0.35, 1.0, 0.1}, 0.36);
  EXPECT_EQ(d.count, 4);
  EXPECT_DOUBLE_EQ(d.short_fraction, 0.5);
  EXPECT_DOUBLE_EQ(d.max_s, 1.0);
}

}  // namespace
}  // namespace fingertrack::io
