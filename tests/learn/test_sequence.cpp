// Sequence windows for the recurrent marker predictor: every frame kept with its recorded
// visibility, runs split at time gaps and unalignable frames, inputs / targets / weights of
// a window, time since seen, the augmentation kinds and their rules, determinism.
#include "fingertrack/learn/sequence.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <new>
#include <string>
#include <vector>

#include "fingertrack/core/files.h"
#include "learn_fixture.h"

// Counts the plain operator new calls of the thread that asks (sample() must make none), as
// tests/hand/test_hand_model.cpp does.
namespace {
thread_local bool g_count_allocations = false;
thread_local int64_t g_allocations = 0;
}  // namespace
void* operator new(std::size_t n) {
  if (g_count_allocations) ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// GCC cannot see that these pair with the operator new above.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace fingertrack::learn {
namespace {

using testing::error_of;
using testing::TempDir;

constexpr int M = 9;  // the reference glove: markers 0-2 are the alignment markers

using Hidden = std::function<bool(int64_t, int)>;

// A session of the reference hand: rest pose (all angles 0) carried by a moving wrist, so
// every marker's aligned position is its template position.
io::Session rest_pose_session(const std::string& name, int64_t frames, const Hidden& hidden) {
  testing::KinematicSessionOptions o;
  o.subject = name.substr(0, 2);
  o.name = name;
  o.frames = frames;
  const hand::HandModel& model = testing::reference_hand();
  return testing::make_kinematic_session(
      model, o, [&](double, double* q) { std::fill(q, q + model.num_dofs(), 0.0); },
      [](double time) {
        Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
        X.linear() = Eigen::AngleAxisd(0.7 * std::sin(0.9 * time),
                                       Eigen::Vector3d(0.3, 1.0, -0.2).normalized())
                         .toRotationMatrix();
        X.translation() = Eigen::Vector3d(0.1 * std::sin(time), 0.2, 1.0 + 0.05 * time);
        return X;
      },
      hidden);
}

io::Session clean_session(const std::string& name, int64_t frames) {
  return rest_pose_session(name, frames, [](int64_t, int) { return false; });
}

// Writes train / val sessions and a manifest, loads the dataset (markers only).
TrainingSet write_dataset(const TempDir& dir, const std::vector<io::Session>& train, const io::Session& val) {
  std::string text = "name = \"sequences\"\n";
  auto add = [&](const io::Session& s, const char* split) {
    io::write_session(dir.file(s.session + ".h5"), s);
    text += "\n[[sessions]]\nfile = \"" + s.session + ".h5\"\nsubject = \"" + s.subject +
            "\"\nsplit = \"" + split + "\"\n";
  };
  for (const io::Session& s : train) add(s, "train");
  add(val, "val");
  core::write_text_file_atomic(dir.file("manifest.toml"), text);
  DataOptions d;
  d.targets = TargetSource::kNone;
  return load_training_set(dir.path(), d);
}

MarkerSampleLayout layout_of(const TrainingSet& ds, bool mask, bool time) {
  MarkerSampleLayout l;
  l.template_H = ds.template_H;
  l.alignment_markers = ds.alignment_markers;
  l.inputs.marker_input_mask = mask;
  l.inputs.time_since_seen_inputs = time;
  l.inputs.time_since_seen_cap_s = 0.25f;
  return l;
}

SequenceOptions only(SequenceOcclusion kind) {
  SequenceOptions o;
  o.temporal_weight = kind == SequenceOcclusion::kTemporal;
  o.recorded_weight = kind == SequenceOcclusion::kRecorded;
  o.per_frame_weight = kind == SequenceOcclusion::kPerFrame;
  o.none_weight = kind == SequenceOcclusion::kNone;
  return o;
}

struct Window {
  int T = 0, I = 0;
  std::vector<float> x, y, w;
  Window(const SequenceSampler& s)
      : T(s.length()),
        I(s.input_size()),
        x(size_t(T) * I),
        y(size_t(T) * s.output_size()),
        w(size_t(T) * s.num_markers()) {}
  float mask(int t, int m) const { return x[size_t(t) * I + 3 * M + m]; }
  float since(int t, int m) const { return x[size_t(t) * I + 4 * M + m]; }
  const float* in(int t, int m) const { return &x[size_t(t) * I + 3 * m]; }
  const float* out(int t, int m) const { return &y[size_t(t) * 3 * M + 3 * m]; }
  float weight(int t, int m) const { return w[size_t(t) * M + m]; }
};

// One session with the real occlusions and the time gap most tests use: marker 4 hidden in
// frames 50-79, all markers but 3 and 4 hidden in frames 120-121 (too few to align), and
// 2 s without frames before frame 200.
bool train_hidden(int64_t t, int m) {
  return (m == 4 && t >= 50 && t < 80) || (m != 3 && m != 4 && t >= 120 && t < 122);
}
io::Session train_session() {
  io::Session s = rest_pose_session("S1_01", 300, train_hidden);
  for (int64_t t = 200; t < 300; ++t) s.time[size_t(t)] += 2.0;
  return s;
}

TEST(Sequence, LoadKeepsEveryFrameAndSplitsRuns) {
  TempDir dir;
  const TrainingSet ds =
      write_dataset(dir, {train_session()}, clean_session("S2_01", 100));
  SequenceOptions o;
  o.length = 40;
  const SequenceSplit split = load_sequence_split(ds, "train", o);
  EXPECT_EQ(split.name, "train");
  ASSERT_EQ(split.frames, 300);  // the frames with missing markers too
  EXPECT_EQ(ds.train.frames, 300 - 30 - 2);  // the per-frame dataset keeps complete ones only
  for (int64_t t = 0; t < 300; ++t)
    for (int m = 0; m < M; ++m) {
      const bool hidden = train_hidden(t, m);
      ASSERT_EQ(split.seen[size_t(t) * M + m], hidden ? 0 : 1) << t << " " << m;
      ASSERT_EQ(std::isnan(split.p_W[(size_t(t) * M + m) * 3]), hidden);
    }
  EXPECT_DOUBLE_EQ(split.time[200], 200.0 / 60 + 2.0);
  // Runs: broken by the frames 120-121 (2 markers seen) and by the gap before frame 200.
  EXPECT_EQ(split.run_begin, (std::vector<int64_t>{0, 122, 200}));
  EXPECT_EQ(split.run_end, (std::vector<int64_t>{120, 200, 300}));
  EXPECT_EQ(split.run_session, (std::vector<int32_t>{0, 0, 0}));
  // A gap the options allow joins the last two runs.
  o.max_gap_s = 3.0;
  EXPECT_EQ(load_sequence_split(ds, "train", o).run_end, (std::vector<int64_t>{120, 300}));

  const SequenceSplit val = load_sequence_split(ds, "val", o);
  EXPECT_EQ(val.frames, 100);
  EXPECT_EQ(val.run_session, (std::vector<int32_t>{1}));

  o.length = 101;
  const std::string e = error_of([&] { load_sequence_split(ds, "val", o); });
  EXPECT_NE(e.find("no run of at least length = 101"), std::string::npos) << e;
  EXPECT_NE(e.find("S2_01: 100 frames, longest run 100"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { load_sequence_split(ds, "test", o); }).find("no test session"),
            std::string::npos);
}

TEST(Sequence, InputsAreTheAlignedPositionsZeroWhereHidden) {
  TempDir dir;
  const TrainingSet ds =
      write_dataset(dir, {train_session()}, clean_session("S2_01", 100));
  SequenceOptions o = only(SequenceOcclusion::kNone);
  o.length = 60;
  o.burn_in = 5;
  const SequenceSplit split = load_sequence_split(ds, "train", o);
  for (bool all_visible : {true, false}) {
    MarkerSampleLayout layout = layout_of(ds, true, true);
    layout.inputs.align_on_all_visible = all_visible;
    const SequenceSampler sampler(split, layout, o, OcclusionOptions{}, ds.marker_names, "test");
    EXPECT_EQ(sampler.input_size(), 5 * M);
    // Starts: 0..60 in [0, 120), 122..140 in [122, 200), 200..240 in [200, 300).
    ASSERT_EQ(sampler.num_windows(), 61 + 19 + 41);
    Window win(sampler);
    Rng rng(1);
    sampler.window(40, rng, win.x.data(), win.y.data(), win.w.data());  // frames 40-99
    for (int t = 0; t < win.T; ++t) {
      const int64_t frame = 40 + t;
      for (int m = 0; m < M; ++m) {
        const bool hidden = m == 4 && frame >= 50 && frame < 80;
        // Rest pose: the aligned position of every marker is its template position.
        for (int k = 0; k < 3; ++k) {
          if (hidden) {
            EXPECT_EQ(win.in(t, m)[k], 0.0f);
            EXPECT_EQ(win.out(t, m)[k], 0.0f);
          } else {
            EXPECT_NEAR(win.out(t, m)[k], ds.template_H(k, m), 2e-5) << t << " " << m;
            EXPECT_FLOAT_EQ(win.in(t, m)[k], win.out(t, m)[k]);
          }
        }
        EXPECT_EQ(win.mask(t, m), hidden ? 0.0f : 1.0f);
        EXPECT_EQ(win.weight(t, m), (hidden || t < 5) ? 0.0f : 1.0f) << t << " " << m;
      }
    }
  }
}

TEST(Sequence, TimeSinceSeenOnAHandMadePattern) {
  // Marker 4 hidden in frames 10-39, marker 6 hidden from the start to frame 19, marker 7
  // hidden in frames 30-31 only.
  TempDir dir;
  const TrainingSet ds = write_dataset(
      dir,
      {rest_pose_session("S1_01", 64,
                         [](int64_t t, int m) {
                           return (m == 4 && t >= 10 && t < 40) || (m == 6 && t < 20) ||
                                  (m == 7 && t >= 30 && t < 32);
                         })},
      clean_session("S2_01", 64));
  SequenceOptions o = only(SequenceOcclusion::kNone);
  o.length = 64;
  o.burn_in = 3;
  const SequenceSplit split = load_sequence_split(ds, "train", o);
  const SequenceSampler sampler(split, layout_of(ds, true, true), o, OcclusionOptions{},
                                ds.marker_names, "test");
  ASSERT_EQ(sampler.num_windows(), 1);
  Window win(sampler);
  Rng rng(3);
  sampler.window(0, rng, win.x.data(), win.y.data(), win.w.data());
  const float dt = float(1.0 / 60), cap = 0.25f;
  for (int t = 0; t < 64; ++t) {
    const float m4 = (t >= 10 && t < 40) ? std::min(float(t - 9) * dt, cap) : 0.0f;
    EXPECT_NEAR(win.since(t, 4), m4, 1e-6) << t;
    EXPECT_EQ(win.since(t, 6), t < 20 ? cap : 0.0f) << t;  // not seen since the start
    EXPECT_NEAR(win.since(t, 7), (t == 30 ? dt : t == 31 ? 2 * dt : 0.0f), 1e-6) << t;
    EXPECT_EQ(win.since(t, 0), 0.0f);
    // Weights: 0 on burn-in and where the marker was truly unseen.
    EXPECT_EQ(win.weight(t, 6), (t < 3 || t < 20) ? 0.0f : 1.0f) << t;
    EXPECT_EQ(win.weight(t, 4), (t < 3 || (t >= 10 && t < 40)) ? 0.0f : 1.0f) << t;
    EXPECT_EQ(win.weight(t, 0), t < 3 ? 0.0f : 1.0f) << t;
  }
}

// hold_hidden_inputs: a hidden marker's coordinates are its aligned position of the last
// frame it was seen (rest pose: its template position), 0 when not seen since the start.
TEST(Sequence, HeldInputsAreTheLastSeenPosition) {
  TempDir dir;
  const TrainingSet ds = write_dataset(
      dir,
      {rest_pose_session("S1_01", 64,
                         [](int64_t t, int m) { return (m == 4 && t >= 10 && t < 40) || (m == 6 && t < 20); })},
      clean_session("S2_01", 64));
  SequenceOptions o = only(SequenceOcclusion::kNone);
  o.length = 64;
  o.burn_in = 3;
  const SequenceSplit split = load_sequence_split(ds, "train", o);
  MarkerSampleLayout layout = layout_of(ds, true, true);
  layout.inputs.hold_hidden_inputs = true;
  const SequenceSampler sampler(split, layout, o, OcclusionOptions{}, ds.marker_names, "test");
  Window win(sampler);
  Rng rng(3);
  sampler.window(0, rng, win.x.data(), win.y.data(), win.w.data());
  for (int t = 0; t < 64; ++t) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(win.in(t, 4)[k], ds.template_H(k, 4), 2e-5) << t;  // seen in frames 0-9
      if (t < 20)
        EXPECT_EQ(win.in(t, 6)[k], 0.0f) << t;
      else
        EXPECT_NEAR(win.in(t, 6)[k], ds.template_H(k, 6), 2e-5) << t;
    }
    EXPECT_EQ(win.mask(t, 4), (t >= 10 && t < 40) ? 0.0f : 1.0f);
  }
}

// Many windows of one sampler, checked frame by frame against the split's recorded
// visibility: a real occlusion is never shown and has weight 0; an augmented one has input
// 0, a known target and weight 1 after burn-in; at least min(min_visible, seen) of the
// `capable` markers stay visible. Returns the number of augmented samples per marker and
// the histogram of augmented markers per frame.
struct Tally {
  int64_t frames = 0, augmented = 0;
  std::vector<int64_t> per_marker = std::vector<int64_t>(M, 0);
  std::vector<int64_t> per_frame = std::vector<int64_t>(M + 1, 0);
};

Tally check_windows(const SequenceSampler& sampler, const SequenceSplit& split,
                    const Eigen::Matrix3Xf& template_H, const SequenceOptions& o,
                    const std::vector<int>& capable, uint64_t seed, int n) {
  Tally r;
  Window win(sampler);
  Rng rng(seed);
  for (int i = 0; i < n; ++i) {
    const int64_t start = int64_t(uniform_index(rng, uint64_t(sampler.num_windows())));
    sampler.window(start, rng, win.x.data(), win.y.data(), win.w.data());
    const int64_t first = sampler.window_first_frame(start);
    for (int t = 0; t < win.T; ++t) {
      const uint8_t* seen = &split.seen[size_t(first + t) * M];
      int hidden = 0;
      for (int m = 0; m < M; ++m) {
        const bool shown = win.mask(t, m) == 1.0f;
        if (!seen[m]) {
          EXPECT_FALSE(shown) << "a real occlusion shown: frame " << first + t << " marker " << m;
          EXPECT_EQ(win.weight(t, m), 0.0f);
        } else if (!shown) {
          ++hidden;
          ++r.per_marker[size_t(m)];
          EXPECT_EQ(win.in(t, m)[0], 0.0f);
          for (int k = 0; k < 3; ++k)  // the target is known (rest pose: the template)
            EXPECT_NEAR(win.out(t, m)[k], template_H(k, m), 1e-4) << "marker " << m;
          EXPECT_EQ(win.weight(t, m), t >= o.burn_in ? 1.0f : 0.0f);
        }
      }
      int capable_shown = 0, capable_seen = 0;
      for (int c : capable) {
        capable_shown += win.mask(t, c) == 1.0f;
        capable_seen += seen[c];
      }
      EXPECT_GE(capable_shown, std::min(o.min_visible, capable_seen))
          << "frame " << first + t << " of window " << start;
      r.augmented += hidden;
      ++r.per_frame[size_t(hidden)];
      ++r.frames;
    }
  }
  return r;
}

// A train session with real occlusions of one fingertip (marker 5) and, briefly, of two
// alignment markers, so that real and augmented occlusions meet.
io::Session occluded_session() {
  return rest_pose_session("S1_01", 600, [](int64_t t, int m) {
    return (m == 5 && (t / 40) % 3 == 1) || ((m == 0 || m == 1) && t >= 300 && t < 330);
  });
}

TEST(Sequence, TemporalKeepsRealOcclusionsAndMinVisible) {
  TempDir dir;
  const TrainingSet ds = write_dataset(dir, {occluded_session()},
                                   clean_session("S2_01", 100));
  SequenceOptions o = only(SequenceOcclusion::kTemporal);
  o.length = 90;
  o.mean_visible_s = 0.3;  // frequent events: the rule binds
  o.min_visible = 2;
  const SequenceSplit split = load_sequence_split(ds, "train", o);
  // Capable = the alignment markers (the model aligns on them only).
  MarkerSampleLayout layout = layout_of(ds, true, true);
  layout.inputs.align_on_all_visible = false;
  const SequenceSampler sampler(split, layout, o, OcclusionOptions{}, ds.marker_names, "test");
  const Tally r = check_windows(sampler, split, ds.template_H, o, {0, 1, 2}, 5, 200);
  EXPECT_GT(double(r.augmented) / double(r.frames * M), 0.2);  // temporal events do hide
  // Two alignment markers do not align: a frame whose event hides one gets it back.
  for (int m = 0; m < 3; ++m) EXPECT_EQ(r.per_marker[size_t(m)], 0) << m;
  for (int m = 3; m < M; ++m) EXPECT_GT(r.per_marker[size_t(m)], 0) << m;
  // Frames 300-329 (alignment markers 0 and 1 really hidden) do not align on the alignment
  // markers: no window of this layout covers them.
  ASSERT_EQ(split.run_begin.size(), 1u);
  EXPECT_EQ(sampler.num_windows(), (300 - 90 + 1) + (600 - 330 - 90 + 1));
  for (int64_t i = 0; i < sampler.num_windows(); ++i) {
    const int64_t f = sampler.window_first_frame(i);
    ASSERT_TRUE(f + 90 <= 300 || f >= 330) << f;
  }
  // Capable = every marker: at least 6 of 9 stay visible.
  o.min_visible = 6;
  layout.inputs.align_on_all_visible = true;
  const SequenceSampler all(split, layout, o, OcclusionOptions{}, ds.marker_names, "test");
  EXPECT_EQ(all.num_windows(), 600 - 90 + 1);
  const Tally a = check_windows(all, split, ds.template_H, o, {0, 1, 2, 3, 4, 5, 6, 7, 8}, 6, 300);
  EXPECT_GT(a.augmented, 0);
  for (int k = 4; k <= M; ++k) EXPECT_EQ(a.per_frame[size_t(k)], 0) << k;
}

TEST(Sequence, PerFrameCountsAndDroppableMarkers) {
  TempDir dir;
  const TrainingSet ds = write_dataset(dir, {clean_session("S1_01", 300)},
                                   clean_session("S2_01", 100));
  SequenceOptions o = only(SequenceOcclusion::kPerFrame);
  o.length = 50;
  const SequenceSplit split = load_sequence_split(ds, "train", o);
  OcclusionOptions occ;
  occ.counts = {{1, 0.5}, {2, 0.5}};
  occ.protected_markers = {"LTHF"};  // marker 8
  const SequenceSampler sampler(split, layout_of(ds, true, false), o, occ, ds.marker_names, "t");
  const std::vector<int> every = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  const Tally r = check_windows(sampler, split, ds.template_H, o, every, 7, 100);
  EXPECT_EQ(r.per_frame[0], 0);
  EXPECT_NEAR(double(r.per_frame[1]) / double(r.frames), 0.5, 0.03);
  EXPECT_NEAR(double(r.per_frame[2]) / double(r.frames), 0.5, 0.03);
  EXPECT_EQ(r.per_marker[8], 0);  // protected
  for (int m = 0; m < 8; ++m) EXPECT_GT(r.per_marker[size_t(m)], 0) << m;
  // A count the layout cannot honour is the per-frame sampler's input error.
  occ.counts = {{9, 1.0}};
  EXPECT_NE(error_of([&] {
              SequenceSampler(split, layout_of(ds, true, false), o, occ, ds.marker_names, "cfg");
            }).find("cfg: marker.occlusion.counts asks for 9"),
            std::string::npos);
}

TEST(Sequence, RecordedReplaysTheSplitsOcclusions) {
  TempDir dir;
  const TrainingSet ds = write_dataset(dir, {occluded_session()},
                                   clean_session("S2_01", 100));
  SequenceOptions o = only(SequenceOcclusion::kRecorded);
  o.length = 80;
  o.min_visible = 0;
  const SequenceSplit split = load_sequence_split(ds, "train", o);
  MarkerSampleLayout layout = layout_of(ds, true, false);
  const SequenceSampler sampler(split, layout, o, OcclusionOptions{}, ds.marker_names, "test");
  const Tally r = check_windows(sampler, split, ds.template_H, o, {}, 8, 300);
  // Only markers the recording occludes (5, and 0-1) can be hidden by a replay.
  EXPECT_GT(r.per_marker[5], 0);
  EXPECT_GT(r.per_marker[0] + r.per_marker[1], 0);
  for (int m : {2, 3, 4, 6, 7, 8}) EXPECT_EQ(r.per_marker[size_t(m)], 0) << m;
  // Nothing to replay in the val split itself; the train split's visibility replays there.
  const SequenceSplit val = load_sequence_split(ds, "val", o);
  EXPECT_NE(error_of([&] {
              SequenceSampler(val, layout, o, OcclusionOptions{}, ds.marker_names, "cfg");
            }).find("cfg: recorded_weight = 1: the val split has no recorded occlusion"),
            std::string::npos);
  const SequenceSampler on_val(val, layout, o, OcclusionOptions{}, ds.marker_names, "cfg", &split);
  const Tally v = check_windows(on_val, val, ds.template_H, o, {}, 9, 100);
  EXPECT_GT(v.per_marker[5], 0);
  for (int m : {2, 3, 4, 6, 7, 8}) EXPECT_EQ(v.per_marker[size_t(m)], 0) << m;
}

TEST(Sequence, SameSeedSameWindowsWithoutAllocating) {
  TempDir dir;
  const TrainingSet ds = write_dataset(dir, {occluded_session()},
                                   clean_session("S2_01", 100));
  SequenceOptions o;  // the default mixture
  const SequenceSplit split = load_sequence_split(ds, "train", o);
  const SequenceSampler sampler(split, layout_of(ds, true, true), o, OcclusionOptions{},
                                ds.marker_names, "test");
  Window a(sampler), b(sampler), c(sampler);
  Rng r1(42), r2(42), r3(43);
  int differ = 0;
  for (int i = 0; i < 20; ++i) {
    g_count_allocations = true;
    sampler.sample(r1, a.x.data(), a.y.data(), a.w.data());
    g_count_allocations = false;
    sampler.sample(r2, b.x.data(), b.y.data(), b.w.data());
    sampler.sample(r3, c.x.data(), c.y.data(), c.w.data());
    ASSERT_EQ(a.x, b.x);
    ASSERT_EQ(a.y, b.y);
    ASSERT_EQ(a.w, b.w);
    differ += a.x != c.x;
  }
  EXPECT_EQ(g_allocations, 0);
  EXPECT_GE(differ, 19);
}


// Windows in seconds: converted with the sessions' frame rate, gru.toml's 3.2 s giving the
// 192 frames it was measured with at 60 Hz; sessions of two rates refuse seconds.
TEST(Sequence, SecondsAreConvertedWithTheFrameRate) {
  auto at_rate = [](const std::string& name, int64_t frames, double fps) {
    testing::KinematicSessionOptions o;
    o.subject = name.substr(0, 2);
    o.name = name;
    o.frames = frames;
    o.fps = fps;
    const hand::HandModel& model = testing::reference_hand();
    return testing::make_kinematic_session(
        model, o, [&](double, double* q) { std::fill(q, q + model.num_dofs(), 0.0); },
        [](double time) {
          Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
          X.translation() = Eigen::Vector3d(0.1 * std::sin(time), 0.2, 1.0);
          return X;
        },
        [](int64_t, int) { return false; });
  };
  const SequenceOptions gru = load_train_options(testing::config_path("train/gru.toml")).marker.sequence;
  EXPECT_EQ(gru.length, 0);
  EXPECT_DOUBLE_EQ(gru.length_s, 3.2);
  for (const double fps : {60.0, 100.0, 120.0}) {
    TempDir dir;
    const TrainingSet ds = write_dataset(dir, {at_rate("S1_01", 400, fps)}, at_rate("S2_01", 400, fps));
    const SequenceOptions f = sequence_options_in_frames(gru, ds);
    SCOPED_TRACE(fps);
    EXPECT_EQ(f.length, fps == 60.0 ? 192 : fps == 100.0 ? 320 : 384);
    EXPECT_EQ(f.burn_in, fps == 60.0 ? 8 : fps == 100.0 ? 13 : 16);
    EXPECT_EQ(f.length_s, 0.0);
    EXPECT_EQ(f.burn_in_s, 0.0);
    // Everything else as configured; frames given as frames stay.
    SequenceOptions back = f;
    back.length = 0;
    back.burn_in = 0;
    back.length_s = gru.length_s;
    back.burn_in_s = gru.burn_in_s;
    TrainOptions a, b;
    a.marker.sequence = back;
    b.marker.sequence = gru;
    EXPECT_EQ(to_toml(a), to_toml(b));
    SequenceOptions frames;
    frames.length = 50;
    frames.burn_in = 4;
    EXPECT_EQ(sequence_options_in_frames(frames, ds).length, 50);
    EXPECT_EQ(sequence_options_in_frames(frames, ds).burn_in, 4);
  }
  TempDir dir;
  const TrainingSet mixed = write_dataset(dir, {at_rate("S1_01", 400, 60.0)}, at_rate("S2_01", 400, 120.0));
  const std::string e = error_of([&] { sequence_options_in_frames(gru, mixed); });
  EXPECT_NE(e.find("need one frame rate"), std::string::npos) << e;
  TempDir dir60;
  const TrainingSet ds60 = write_dataset(dir60, {at_rate("S1_01", 400, 60.0)}, at_rate("S2_01", 400, 60.0));
  SequenceOptions tiny;
  tiny.length = 0;
  tiny.length_s = 0.01;
  tiny.burn_in = 0;
  EXPECT_NE(error_of([&] { sequence_options_in_frames(tiny, ds60); }).find("a window needs at least 2"),
            std::string::npos);
  tiny.length_s = 0.1;  // 6 frames, and a burn-in of 8 frames
  tiny.burn_in = 8;
  EXPECT_NE(error_of([&] { sequence_options_in_frames(tiny, ds60); })
                .find("burn-in of 8 frames is not shorter than the window of 6 frames"),
            std::string::npos);
}

// A val piece shorter than one window gives none: named in the split (and so in the training
// summary) instead of silently dropped.
TEST(Sequence, PiecesWithoutAWindowAreNamed) {
  TempDir dir;
  std::string text = "name = \"sequences\"\n";
  const std::vector<std::pair<io::Session, const char*>> sessions = {
      {clean_session("S1_01", 300), "train"}, {clean_session("S2_01", 200), "val"},
      {clean_session("S3_01", 90), "val"}};
  for (const auto& [s, split] : sessions) {
    io::write_session(dir.file(s.session + ".h5"), s);
    text += "\n[[sessions]]\nfile = \"" + s.session + ".h5\"\nsubject = \"" + s.subject +
            "\"\nsplit = \"" + split + "\"\n";
  }
  core::write_text_file_atomic(dir.file("manifest.toml"), text);
  DataOptions d;
  d.targets = TargetSource::kNone;
  const TrainingSet ds = load_training_set(dir.path(), d);
  SequenceOptions o;
  o.length = 120;
  const SequenceSplit train = load_sequence_split(ds, "train", o);
  EXPECT_TRUE(train.left_out.empty());
  EXPECT_EQ(train.left_out_note(), "");
  const SequenceSplit val = load_sequence_split(ds, "val", o);
  EXPECT_EQ(val.pieces, 2);
  ASSERT_EQ(val.left_out.size(), 1u);
  EXPECT_EQ(val.left_out[0], "S3_01: 90 frames, 1.50 s");
  EXPECT_EQ(val.frames_in_no_window, 90);
  EXPECT_EQ(val.left_out_note(),
            "; val: 1 of 2 pieces give no window of 120 frames (S3_01: 90 frames, 1.50 s); 90 of 290 frames "
            "in no window");
  o.length = 80;
  EXPECT_TRUE(load_sequence_split(ds, "val", o).left_out.empty());
}

TEST(Sequence, BadOptionsNameTheField) {
  SequenceOptions o;
  o.burn_in = 64;
  EXPECT_NE(error_of([&] { o.validate("cfg"); })
                .find("cfg: marker.sequence.burn_in = 64: must be in [0, length)"),
            std::string::npos);
  o = SequenceOptions();
  o.temporal_weight = o.per_frame_weight = o.none_weight = 0.0;
  EXPECT_NE(error_of([&] { o.validate("cfg"); }).find("weights sum to 0"), std::string::npos);
  EXPECT_EQ(parse_sequence_occlusion("per-frame", "k"), SequenceOcclusion::kPerFrame);
  EXPECT_STREQ(to_string(SequenceOcclusion::kRecorded), "recorded");
  EXPECT_NE(error_of([&] { parse_sequence_occlusion("sometimes", "k"); }).find("\"sometimes\""),
            std::string::npos);
  // Frames or seconds, not both; the burn-in shorter than the window in either unit.
  o = SequenceOptions();
  o.length_s = 2.0;
  EXPECT_NE(error_of([&] { o.validate("cfg"); }).find("length = 64 and marker.sequence.length_s = 2 are both set"),
            std::string::npos);
  o.length = 0;
  EXPECT_NO_THROW(o.validate("cfg"));
  o.burn_in_s = 0.5;
  EXPECT_NE(error_of([&] { o.validate("cfg"); }).find("burn_in = 8 and marker.sequence.burn_in_s = 0.5 are both set"),
            std::string::npos);
  o.burn_in = 0;
  o.burn_in_s = 2.0;
  EXPECT_NE(error_of([&] { o.validate("cfg"); }).find("burn_in_s = 2: must be in [0, length_s)"), std::string::npos);
  o.length_s = 0.0;
  EXPECT_NE(error_of([&] { o.validate("cfg"); }).find("length = 0: must be in [2, 100000] frames (or give length_s"),
            std::string::npos);
}

}  // namespace
}  // namespace fingertrack::learn
