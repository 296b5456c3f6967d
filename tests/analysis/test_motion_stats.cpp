#include "fingertrack/analysis/motion_stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/motion_file.h"
#include "fingertrack/io/session.h"
#include "test_support.h"

namespace fingertrack::analysis {
namespace {

using fingertrack::testing::TempDir;

// index3 = 2/3 index2 (a 0.2 Hz curl), middle2 a 3 Hz oscillation, thumb1.x constant + offset.
MotionSource synthetic(double offset_deg = 0.0, double fps = 60.0, int frames = 1200) {
  MotionSource s;
  s.path = "synthetic";
  s.angles = "truth";
  s.joint_names = {"index2.y", "index3.y", "middle2.y", "thumb1.x"};
  AngleClip c;
  c.name = "c";
  c.fps = fps;
  c.num_frames = frames;
  for (int t = 0; t < frames; ++t) {
    const double time = t / fps;
    const double pip = 0.6 + 0.5 * std::sin(2 * core::kPi * 0.2 * time);
    c.angles.push_back(float(pip));
    c.angles.push_back(float(0.67 * pip));
    c.angles.push_back(float(0.5 + 0.3 * std::sin(2 * core::kPi * 3.0 * time)));
    c.angles.push_back(float((10.0 + offset_deg) * core::kRadPerDeg + 0.01 * std::sin(2 * core::kPi * 0.1 * time)));
  }
  s.clips.push_back(c);
  return s;
}

TEST(MotionStats, DistributionsCorrelationsAndSpectraOfAKnownSource) {
  const MotionStatsOptions o;
  const MotionStats st = motion_stats(synthetic(), o);
  ASSERT_EQ(st.dofs.size(), 4u);
  EXPECT_EQ(st.frames, 1200);
  EXPECT_NEAR(st.duration_s, 20.0, 1e-9);
  // index2.y: 0.6 + 0.5 sin, over whole periods (4): mean 0.6, std 0.5 / sqrt 2.
  EXPECT_NEAR(st.dofs[0].mean, 0.6, 0.01);
  EXPECT_NEAR(st.dofs[0].std, 0.5 / std::sqrt(2.0), 0.01);
  EXPECT_NEAR(st.dofs[0].min, 0.1, 0.01);
  EXPECT_NEAR(st.dofs[0].max, 1.1, 0.01);
  EXPECT_NEAR(st.dofs[0].p50, 0.6, 0.05);
  // Speed of a sine: rms = A w / sqrt 2.
  EXPECT_NEAR(st.dofs[2].speed_rms, 0.3 * 2 * core::kPi * 3.0 / std::sqrt(2.0), 0.05);
  // DIP follows PIP: correlation 1, and the named PIP-DIP pair says so.
  EXPECT_NEAR(st.correlation(0, 1), 1.0, 1e-6);
  bool pip_dip = false;
  for (const NamedCorrelation& p : st.pairs)
    if (p.group == "PIP-DIP" && p.a == "index2.y" && p.b == "index3.y") {
      pip_dip = true;
      EXPECT_NEAR(p.r, 1.0, 1e-6);
    }
  EXPECT_TRUE(pip_dip);
  // The 3 Hz oscillation puts its velocity power in the [2, 4) Hz band.
  EXPECT_GT(st.dofs[2].spectrum[3], 0.9);
  EXPECT_NEAR(st.dofs[2].spectrum_centroid_hz, 3.0, 0.3);
  // The 0.2 Hz curl: below 1 Hz.
  EXPECT_GT(st.dofs[0].spectrum[0] + st.dofs[0].spectrum[1], 0.9);
  double sum = 0.0;
  for (double v : st.dofs[1].spectrum) sum += v;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  // Two independent signals (the curl, the oscillation) carry the pose variance.
  EXPECT_EQ(st.pcs_for_90, 2);
  EXPECT_EQ(int(st.sample.size()), 1200 * 4);  // all frames: fewer than coverage_samples
}

TEST(MotionStats, DistancesAreZeroForTheSameSourceAndSeeAShift) {
  const MotionStatsOptions o;
  const MotionStats a = motion_stats(synthetic(), o);
  MotionComparison same = compare_motion(a, a, o);
  EXPECT_NEAR(same.w1_mean_deg, 0.0, 1e-9);
  EXPECT_NEAR(same.correlation_cmd, 0.0, 1e-9);
  EXPECT_NEAR(same.correlation_fro, 0.0, 1e-9);
  EXPECT_NEAR(same.coverage_a_by_b, 1.0, 1e-12);
  // thumb1.x shifted by 30 deg: its W1 is 30 deg, the others stay at 0; an RMS over 4
  // DoFs of 15 deg > the 10 deg coverage radius: nothing covered.
  const MotionStats b = motion_stats(synthetic(30.0), o);
  const MotionComparison c = compare_motion(a, b, o);
  ASSERT_EQ(c.dofs.size(), 4u);
  EXPECT_NEAR(c.dofs[3].w1_deg, 30.0, 0.01);
  EXPECT_NEAR(c.dofs[3].mean_diff_deg, 30.0, 0.01);
  EXPECT_NEAR(c.dofs[0].w1_deg, 0.0, 1e-6);
  EXPECT_NEAR(c.w1_max_deg, 30.0, 0.01);
  EXPECT_NEAR(c.coverage_a_by_b, 0.0, 1e-12);
  EXPECT_NEAR(c.coverage_b_by_a, 0.0, 1e-12);
  // Another rate, the same motion: the spectra agree (bands are in Hz, not frames).
  const MotionStats d = motion_stats(synthetic(0.0, 100.0, 2000), o);
  const MotionComparison e = compare_motion(a, d, o);
  EXPECT_LT(e.spectrum_tv_mean, 0.05);
  EXPECT_LT(e.w1_mean_deg, 0.5);
}

TEST(MotionStats, SourcesWithoutCommonDoFsAreRefused) {
  const MotionStatsOptions o;
  const MotionStats a = motion_stats(synthetic(), o);
  MotionSource other = synthetic();
  other.path = "other";
  other.joint_names = {"a", "b", "c", "d"};
  const MotionStats b = motion_stats(other, o);
  try {
    compare_motion(a, b, o);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("shares no joint name"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("other"), std::string::npos) << e.what();
  }
}

// A small session: truth = the synthetic source (4 DoFs), fused = truth with an invalid gap.
io::Session session_of(const MotionSource& src, const std::string& name) {
  io::Session s;
  s.subject = "S1";
  s.session = name;
  s.fps = src.clips[0].fps;
  s.marker_names = {"m"};
  s.joint_names = src.joint_names;
  s.resize(src.clips[0].num_frames);
  s.truth_angles = src.clips[0].angles;
  s.truth_X_WH.assign(size_t(s.num_frames * 7), 0.0f);
  for (int64_t t = 0; t < s.num_frames; ++t) s.truth_X_WH[size_t(t * 7 + 3)] = 1.0f;
  s.fused_angles = s.truth_angles;
  s.fused_X_WH = s.truth_X_WH;
  s.fused_valid.assign(size_t(s.num_frames), 1);
  s.fused_residual.assign(size_t(s.num_frames * 2), 0.0f);
  for (int64_t t = 500; t < 520; ++t) s.fused_valid[size_t(t)] = 0;
  return s;
}

TEST(MotionStats, SessionsAndFoldersAreSources) {
  TempDir dir;
  const MotionSource src = synthetic();
  std::filesystem::create_directory(dir.file("set"));
  io::write_session(dir.file("set/a.h5"), session_of(src, "a"));
  io::write_session(dir.file("set/b.h5"), session_of(src, "b"));
  MotionStatsOptions o;
  const MotionSource one = load_motion_source(dir.file("set/a.h5"), o);
  EXPECT_EQ(one.angles, "truth");  // auto: truth when present
  ASSERT_EQ(one.clips.size(), 1u);
  EXPECT_EQ(one.num_frames(), 1200);
  o.angles = "fused";
  const MotionSource fused = load_motion_source(dir.file("set/a.h5"), o);
  ASSERT_EQ(fused.clips.size(), 2u);  // split at the invalid frames
  EXPECT_EQ(fused.num_frames(), 1180);
  EXPECT_EQ(fused.clips[1].name, "a.h5[520:1200]");
  const MotionSource folder = load_motion_source(dir.file("set"), o);
  EXPECT_EQ(folder.clips.size(), 4u);
  o.max_minutes = 0.25;  // 15 s of the 39 s
  const MotionSource capped = load_motion_source(dir.file("set"), o);
  EXPECT_NEAR(capped.duration_s(), 15.0, 0.2);
  EXPECT_EQ(capped.clips.size(), 4u);  // an even spread: every clip keeps its share
}

TEST(MotionStats, MotionFilesAreSources) {
  TempDir dir;
  const MotionSource src = synthetic();
  io::MotionClip clip;
  clip.source = "test";
  clip.fps = 60.0;
  clip.hand = "right";
  clip.joint_names = src.joint_names;
  clip.num_frames = src.clips[0].num_frames;
  clip.angles = src.clips[0].angles;
  io::write_motion_file(dir.file("m.h5"), clip);
  const MotionSource m = load_motion_source(dir.file("m.h5"), MotionStatsOptions{});
  EXPECT_EQ(m.angles, "motion");
  EXPECT_EQ(m.num_frames(), 1200);
  EXPECT_EQ(m.joint_names, src.joint_names);
  // The same angles as a session: distance 0.
  io::write_session(dir.file("s.h5"), session_of(src, "s"));
  const MotionStatsOptions o;
  const MotionComparison c = compare_motion(motion_stats(m, o),
                                            motion_stats(load_motion_source(dir.file("s.h5"), o), o), o);
  EXPECT_NEAR(c.w1_mean_deg, 0.0, 1e-9);
}

TEST(MotionStats, BadSourcesNameTheFileAndTheProblem) {
  TempDir dir;
  const MotionStatsOptions o;
  auto error_of = [&](const std::string& path, const MotionStatsOptions& opt) {
    return fingertrack::testing::error_of([&] { load_motion_source(path, opt); });
  };
  std::string e = error_of(dir.file("missing.h5"), o);
  EXPECT_NE(e.find("missing.h5"), std::string::npos) << e;
  std::filesystem::create_directory(dir.file("empty"));
  e = error_of(dir.file("empty"), o);
  EXPECT_NE(e.find("no manifest.toml and no .h5"), std::string::npos) << e;
  // Two sessions with other joint sets in one folder.
  std::filesystem::create_directory(dir.file("mixed"));
  MotionSource src = synthetic();
  io::write_session(dir.file("mixed/a.h5"), session_of(src, "a"));
  src.joint_names[3] = "thumb9.x";
  io::write_session(dir.file("mixed/b.h5"), session_of(src, "b"));
  e = error_of(dir.file("mixed"), o);
  EXPECT_NE(e.find("b.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("joint names differ"), std::string::npos) << e;
  MotionStatsOptions bad;
  bad.angles = "pred";
  e = error_of(dir.file("mixed/a.h5"), bad);
  EXPECT_NE(e.find("angles = pred"), std::string::npos) << e;
  // A session without the asked angles.
  io::Session s = session_of(synthetic(), "c");
  s.fused_angles.clear();
  s.fused_X_WH.clear();
  s.fused_valid.clear();
  s.fused_residual.clear();
  io::write_session(dir.file("c.h5"), s);
  MotionStatsOptions fused;
  fused.angles = "fused";
  e = error_of(dir.file("c.h5"), fused);
  EXPECT_NE(e.find("has no /fused/angles"), std::string::npos) << e;
}

TEST(MotionStats, RunWritesTablesAndNotesMissingFigures) {
  TempDir dir;
  io::write_session(dir.file("a.h5"), session_of(synthetic(), "a"));
  io::write_session(dir.file("b.h5"), session_of(synthetic(20.0), "b"));
  MotionStatsRun run;
  run.inputs = {dir.file("a.h5"), dir.file("b.h5")};
  run.out_dir = dir.file("out");
  run.python = dir.file("no-python");  // figures fail soft
  const MotionStatsReport r = run_motion_stats(run);
  ASSERT_TRUE(r.compared);
  EXPECT_NEAR(r.comparison.dofs[3].w1_deg, 20.0, 0.01);
  for (const char* f : {"dofs.csv", "quantiles.csv", "correlation_A.csv", "correlation_B.csv", "stats.json"})
    EXPECT_TRUE(core::path_exists(dir.file("out/") + f)) << f;
  ASSERT_EQ(r.notes.size(), 1u);
  EXPECT_NE(r.notes[0].find("figures not drawn"), std::string::npos);
  const std::string json = core::read_text_file(dir.file("out/stats.json"));
  EXPECT_NE(json.find("\"correlation_cmd\""), std::string::npos);
  const std::string text = format_motion_stats(r);
  EXPECT_NE(text.find("thumb1.x"), std::string::npos) << text;
  EXPECT_NE(text.find("coverage of A by B"), std::string::npos) << text;
  // The output folder holds files now: refused unless forced.
  EXPECT_THROW(run_motion_stats(run), core::InputError);
  run.force = true;
  EXPECT_NO_THROW(run_motion_stats(run));
}

}  // namespace
}  // namespace fingertrack::analysis
