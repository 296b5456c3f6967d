// Temporal offsets on constructed sequences: continuity when a marker disappears, blending on
// re-entry, decay rate and cap.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "fingertrack/core/units.h"
#include "fingertrack/runtime/tracker.h"
#include "runtime_test_util.h"

namespace fingertrack::runtime {
namespace {

constexpr double kDt = 1.0 / 100.0;
constexpr int kTip = 5;  // LMIF, index fingertip

// Frames built from the template under a rigid pose, with per-marker displacements in object
// space (a flexed finger) and a visibility pattern.
struct Sequence {
  Eigen::Matrix3Xf tmpl;
  std::vector<float> p;
  std::vector<uint8_t> vis;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();

  explicit Sequence(const Eigen::Matrix3Xf& t) : tmpl(t) {
    X.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    X.translation() = Eigen::Vector3d(0.3, 1.2, -0.5);
  }
  int M() const { return int(tmpl.cols()); }
  // Object-space positions with marker `m` displaced by d.
  void frame(const std::vector<std::pair<int, Eigen::Vector3f>>& displaced,
             const std::vector<int>& hidden) {
    p.assign(3 * M(), 0.0f);
    vis.assign(M(), 1);
    for (int m = 0; m < M(); ++m) {
      Eigen::Vector3f o = tmpl.col(m);
      for (const auto& [dm, d] : displaced)
        if (dm == m) o += d;
      const Eigen::Vector3d w = X * o.cast<double>();
      for (int k = 0; k < 3; ++k) p[3 * m + k] = float(w[k]);
    }
    for (int h : hidden) {
      vis[h] = 0;
      for (int k = 0; k < 3; ++k) p[3 * h + k] = std::numeric_limits<float>::quiet_NaN();
    }
  }
  Eigen::Vector3f world(int m, const Eigen::Vector3f& d) const {
    return (X * (tmpl.col(m) + d).cast<double>()).cast<float>();
  }
};

// The reference's behaviour: the offset of a marker that stays hidden is held.
TrackerOptions held_offsets() {
  TrackerOptions o;
  o.hidden_offset_time_constant_s = 0.0;
  o.hidden_offset_motion_scale_m = 0.0;
  return o;
}

Eigen::Vector3f marker(const TrackerFrame& f, int m) {
  return Eigen::Vector3f(f.p_W[3 * m], f.p_W[3 * m + 1], f.p_W[3 * m + 2]);
}

TEST(TrackerTemporal, OccludedMarkerContinuesFromItsLastPosition) {
  Tracker tr(testing::template_predictor_bundle(), held_offsets());
  Sequence s(tr.bundle().template_H);
  const Eigen::Vector3f d(0.0f, 0.02f, -0.015f);  // finger flexed away from the template
  double t = 0.0;
  for (int i = 0; i < 5; ++i, t += kDt) {
    s.frame({{kTip, d}}, {});
    tr.update(t, s.p.data(), s.vis.data(), s.M());
  }
  const Eigen::Vector3f last = marker(tr.last(), kTip);
  EXPECT_LT((last - s.world(kTip, d)).norm(), 1e-6f);
  // Disappears: continues where it was (the bare prediction would be the template, 2.5 cm off).
  s.frame({{kTip, d}}, {kTip});
  const TrackerFrame& f = tr.update(t, s.p.data(), s.vis.data(), s.M());
  t += kDt;
  EXPECT_EQ(f.status, TrackStatus::kTracked);
  EXPECT_EQ(f.predicted[kTip], 1);
  EXPECT_EQ(f.num_offsets_active, 1);
  EXPECT_LT((marker(f, kTip) - last).norm(), 1e-5f);
  // The hand moves rigidly while the marker stays hidden: the marker rides along with the
  // same object-space offset (the reference keeps it constant while occluded).
  for (int i = 0; i < 50; ++i, t += kDt) {
    s.X.translation() += Eigen::Vector3d(0.002, -0.001, 0.0005);
    s.X.linear() = s.X.linear() * Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitZ());
    s.frame({{kTip, d}}, {kTip});
    const TrackerFrame& g = tr.update(t, s.p.data(), s.vis.data(), s.M());
    ASSERT_EQ(g.status, TrackStatus::kTracked);
    EXPECT_LT((marker(g, kTip) - s.world(kTip, d)).norm(), 2e-5f) << "frame " << i;
  }
}

// The tip seen flexed by d_hidden in one frame, then hidden for 10 frames (shown there
// meanwhile, the template predictor predicting it unflexed). Returns the last frame's time.
double hide_tip_flexed(Tracker& tr, Sequence& s, const Eigen::Vector3f& d_hidden) {
  double t = 0.0;
  s.frame({{kTip, d_hidden}}, {});
  tr.update(t, s.p.data(), s.vis.data(), s.M());
  for (int i = 0; i < 10; ++i) {
    t += kDt;
    s.frame({}, {kTip});
    tr.update(t, s.p.data(), s.vis.data(), s.M());
  }
  return t;
}

TEST(TrackerTemporal, ReentryBlendsBackAtTheDecayRate) {
  TrackerOptions opt = held_offsets();
  Tracker tr(testing::template_predictor_bundle(), opt);
  Sequence s(tr.bundle().template_H);
  const Eigen::Vector3f d_hidden(0.0f, 0.029f, 0.0f), d_back(0.0f, 0.0f, 0.0f);
  double t = hide_tip_flexed(tr, s, d_hidden);
  const Eigen::Vector3f shown = marker(tr.last(), kTip);  // still at the flexed position
  EXPECT_LT((shown - s.world(kTip, d_hidden)).norm(), 1e-5f);
  // Reappears 2.9 cm away from where it was shown: no jump, it walks to the observation at
  // 0.25 m/s (2.5 mm per 10 ms frame).
  const Eigen::Vector3f observed = s.world(kTip, d_back);
  const float gap0 = (shown - observed).norm();
  ASSERT_NEAR(gap0, 0.029f, 1e-5f);
  Eigen::Vector3f prev = shown;
  int frames_to_converge = -1;
  for (int i = 1; i <= 20; ++i) {
    t += kDt;
    s.frame({}, {});
    const TrackerFrame& f = tr.update(t, s.p.data(), s.vis.data(), s.M());
    const Eigen::Vector3f now = marker(f, kTip);
    EXPECT_EQ(f.predicted[kTip], 0);
    EXPECT_LE((now - prev).norm(), float(opt.offset_decay_m_per_s * kDt) + 1e-5f) << i;
    const float expect_gap = std::max(0.0f, gap0 - float(opt.offset_decay_m_per_s * kDt) * i);
    EXPECT_NEAR((now - observed).norm(), expect_gap, 2e-5f) << i;
    if (frames_to_converge < 0 && f.num_offsets_active == 0) frames_to_converge = i;
    prev = now;
  }
  EXPECT_EQ(frames_to_converge, 12);  // 2.9 cm / 2.5 mm = 11.6 frames
  // Converged: the raw observation exactly.
  for (int k = 0; k < 3; ++k) EXPECT_EQ(tr.last().p_W[3 * kTip + k], s.p[3 * kTip + k]);
}

TEST(TrackerTemporal, AMarkerHiddenAgainReportsItsEstimate) {
  // The tip reappears 2.9 cm from where it was shown (its re-entry blend starts at 2.9 cm)
  // and is hidden again two frames later, while the blend still runs.
  auto run = [](bool keep, Eigen::Vector3f* estimate, Eigen::Vector3f* reported) {
    TrackerOptions opt = held_offsets();
    opt.reentry_blend_while_hidden = keep;
    Tracker tr(testing::template_predictor_bundle(), opt);
    Sequence s(tr.bundle().template_H);
    double t = hide_tip_flexed(tr, s, Eigen::Vector3f(0.0f, 0.029f, 0.0f));
    for (int i = 0; i < 2; ++i) {
      t += kDt;
      s.frame({}, {});
      tr.update(t, s.p.data(), s.vis.data(), s.M());
    }
    t += kDt;
    s.frame({}, {kTip});
    const TrackerFrame& f = tr.update(t, s.p.data(), s.vis.data(), s.M());
    EXPECT_EQ(f.predicted[kTip], 1);
    *estimate = s.world(kTip, Eigen::Vector3f::Zero());  // continues from the observation
    *reported = marker(f, kTip);
  };
  Eigen::Vector3f est, dropped, kept;
  run(false, &est, &dropped);
  EXPECT_LT((dropped - est).norm(), 1e-5f);  // the estimate (the template hand did not move)
  run(true, &est, &kept);
  // Kept: still 2.9 cm - 3 frames x 2.5 mm = 2.15 cm away, trailing the estimate.
  EXPECT_NEAR((kept - est).norm(), 0.0215f, 2e-4f);
}

TEST(TrackerTemporal, OffsetsAreCapped) {
  TrackerOptions opt = held_offsets();
  Tracker tr(testing::template_predictor_bundle(), opt);
  Sequence s(tr.bundle().template_H);
  const Eigen::Vector3f far(0.0f, 0.25f, 0.0f);  // 25 cm: a mislabelled marker
  s.frame({{kTip, far}}, {});
  tr.update(0.0, s.p.data(), s.vis.data(), s.M());
  s.frame({}, {kTip});
  const TrackerFrame& f = tr.update(kDt, s.p.data(), s.vis.data(), s.M());
  // The prediction is the template; the offset toward the last position is capped at 10 cm.
  const float dist = (marker(f, kTip) - s.world(kTip, Eigen::Vector3f::Zero())).norm();
  EXPECT_NEAR(dist, float(opt.offset_cap_m), 1e-5f);
  // Re-entry of a marker 25 cm from where it was shown: within the cap of its observation.
  s.frame({{kTip, -far}}, {});
  const TrackerFrame& g = tr.update(2 * kDt, s.p.data(), s.vis.data(), s.M());
  EXPECT_LE((marker(g, kTip) - s.world(kTip, -far)).norm(), float(opt.offset_cap_m) + 1e-5f);
}

TEST(TrackerTemporal, OptionsSwitchTheReferenceBehaviours) {
  Sequence s(testing::template_predictor_bundle().template_H);
  const Eigen::Vector3f d(0.0f, 0.02f, 0.0f);
  auto run = [&](const TrackerOptions& opt, int hidden_frames, bool reappear) {
    Tracker tr(testing::template_predictor_bundle(), opt);
    double t = 0.0;
    s.frame({{kTip, d}}, {});
    tr.update(t, s.p.data(), s.vis.data(), s.M());
    for (int i = 0; i < hidden_frames; ++i) {
      t += kDt;
      s.frame({}, {kTip});
      tr.update(t, s.p.data(), s.vis.data(), s.M());
    }
    if (reappear) {
      t += kDt;
      s.frame({}, {});
      tr.update(t, s.p.data(), s.vis.data(), s.M());
    }
    return (marker(tr.last(), kTip) - s.world(kTip, Eigen::Vector3f::Zero())).norm();
  };
  TrackerOptions off = held_offsets();
  off.use_offsets = false;
  EXPECT_LT(run(off, 3, false), 1e-5f);  // bare prediction: the template
  TrackerOptions decay = held_offsets();
  decay.decay_while_occluded = true;
  EXPECT_NEAR(run(decay, 4, false), 0.02f - 4 * 0.25f * kDt, 2e-5f);
  TrackerOptions no_smooth = held_offsets();
  no_smooth.smooth_reentry = false;
  EXPECT_LT(run(no_smooth, 3, true), 1e-5f);  // jumps to the observation at once
  EXPECT_NEAR(run(held_offsets(), 3, true), 0.02f - 0.25f * kDt, 2e-5f);
  // Fading: the offset of a marker hidden for n frames after the first is e^(-n dt / tau).
  TrackerOptions fade = held_offsets();
  fade.hidden_offset_time_constant_s = 0.5;
  EXPECT_NEAR(run(fade, 31, false), 0.02f * std::exp(-30 * kDt / 0.5f), 2e-5f);
  // After a gap longer than max_gap_s the last position is stale: no offset.
  TrackerOptions gap = held_offsets();
  gap.max_gap_s = 0.005;
  EXPECT_LT(run(gap, 1, false), 1e-5f);
}

// The motion fade: a hidden marker's offset fades by exp(-d / scale) with d the largest
// distance the network's prediction has moved from the one the offset was based on; while
// the prediction holds (a still hand), so does the offset.
TEST(TrackerTemporal, HiddenOffsetFadesWithThePredictionsMotion) {
  ModelBundle b = testing::random_bundle(21);
  b.marker_options.align_on_all_visible = false;  // the pose rests on A0-A2 alone
  TrackerOptions opt = held_offsets();
  opt.offset_cap_m = 10.0;
  opt.hidden_offset_motion_scale_m = 0.05;
  TrackerOptions bare = opt;
  bare.use_offsets = false;
  Tracker tr(b, opt), ref(b, bare);
  Sequence s(b.template_H);
  double t = 0.0;
  auto step = [&](float x4, bool hide3) {
    s.frame({{4, Eigen::Vector3f(x4, 0.0f, 0.0f)}}, hide3 ? std::vector<int>{3} : std::vector<int>{});
    tr.update(t, s.p.data(), s.vis.data(), s.M());
    ref.update(t, s.p.data(), s.vis.data(), s.M());
    t += kDt;
  };
  step(0.0f, false);
  const Eigen::Vector3f seen = marker(tr.last(), 3);
  step(0.0f, true);  // hidden: continues from where it was seen
  const Eigen::Vector3f off0 = seen - marker(ref.last(), 3), base = marker(ref.last(), 3);
  ASSERT_GT(off0.norm(), 0.01f);
  for (int i = 0; i < 20; ++i) step(0.0f, true);  // the hand holds: so does the offset
  EXPECT_LT((marker(tr.last(), 3) - seen).norm(), 1e-5f);
  // T1 moves away and back: the prediction of T0 moves with it, the offset fades by the
  // largest distance reached and does not grow back.
  float largest = 0.0f;
  for (int i = 1; i <= 30; ++i) {
    step(0.002f * float(i <= 15 ? i : 30 - i), true);
    largest = std::max(largest, (marker(ref.last(), 3) - base).norm());
    const Eigen::Vector3f off = marker(tr.last(), 3) - marker(ref.last(), 3);
    EXPECT_LT((off - off0 * std::exp(-largest / 0.05f)).norm(), 2e-5f) << "frame " << i;
  }
  EXPECT_GT(largest, 0.002f);  // the prediction did move
}

// With a real (random) network the prediction depends on which markers are visible: a marker
// that stays hidden must not jump when another marker disappears.
TEST(TrackerTemporal, StillHiddenMarkerStaysContinuousWhenTheSetChanges) {
  ModelBundle b = testing::random_bundle(21);
  // The random network predicts far from the template; lift the cap so that only the
  // continuity logic is under test here (held offsets: fading moves it on purpose).
  TrackerOptions opt = held_offsets();
  opt.offset_cap_m = 10.0;
  Tracker tr(b, opt);
  Sequence s(b.template_H);
  const std::vector<std::pair<int, Eigen::Vector3f>> pose = {
      {3, Eigen::Vector3f(0.01f, 0.01f, 0.0f)}, {4, Eigen::Vector3f(-0.01f, 0.0f, 0.02f)},
      {1, Eigen::Vector3f(0.002f, 0.0f, 0.0f)}};  // alignment slightly off the template too
  double t = 0.0;
  s.frame(pose, {});
  tr.update(t, s.p.data(), s.vis.data(), s.M());
  const Eigen::Vector3f p3 = marker(tr.last(), 3), p4 = marker(tr.last(), 4);
  s.frame(pose, {3});
  tr.update(t += kDt, s.p.data(), s.vis.data(), s.M());
  EXPECT_LT((marker(tr.last(), 3) - p3).norm(), 1e-5f);
  s.frame(pose, {3, 4});
  tr.update(t += kDt, s.p.data(), s.vis.data(), s.M());
  EXPECT_LT((marker(tr.last(), 3) - p3).norm(), 1e-5f);
  EXPECT_LT((marker(tr.last(), 4) - p4).norm(), 1e-5f);
  EXPECT_EQ(tr.last().num_predicted, 2);
}

// A visible set that changes every frame (the per-frame-k scenarios): the fingertip is
// hidden on every other frame while the finger moves in object space faster than the decay
// rate, and the hand moves rigidly. The reported tip must stay within a few frames of motion
// of the truth: when every change of set added a frame of lag (the reference fed its
// blended, lagging positions back; later, the blend carried through every re-entry), the
// error grew to centimetres.
TEST(TrackerTemporal, FlickeringVisibleSetDoesNotDrift) {
  Tracker tr(testing::template_predictor_bundle());
  Sequence s(tr.bundle().template_H);
  constexpr double kPeriod_s = 0.4;
  constexpr float kAmp_m = 0.03f;  // peak speed 2 pi A / T = 0.47 m/s > 0.25 m/s decay
  auto flex = [&](double t) {
    const float a = float(2.0 * core::kPi * t / kPeriod_s);
    return Eigen::Vector3f(0.0f, kAmp_m * std::sin(a), 0.5f * kAmp_m * (1.0f - std::cos(a)));
  };
  float max_step = 0.0f;  // largest motion of the tip in one frame
  for (int i = 1; i < 400; ++i)
    max_step = std::max(max_step, (flex(i * kDt) - flex((i - 1) * kDt)).norm());
  float worst_hidden = 0.0f, worst_shown = 0.0f;
  for (int i = 0; i < 400; ++i) {
    const double t = i * kDt;
    s.X.translation() += Eigen::Vector3d(0.001, 0.0005, -0.001);
    s.X.linear() = s.X.linear() * Eigen::AngleAxisd(0.005, Eigen::Vector3d::UnitX());
    const bool hidden = i % 2 == 1;
    s.frame({{kTip, flex(t)}}, hidden ? std::vector<int>{kTip} : std::vector<int>{});
    const TrackerFrame& f = tr.update(t, s.p.data(), s.vis.data(), s.M());
    ASSERT_EQ(f.status, TrackStatus::kTracked);
    const float err = (marker(f, kTip) - s.world(kTip, flex(t))).norm();
    if (i < 40) continue;  // let any start-up transient pass
    (hidden ? worst_hidden : worst_shown) = std::max(hidden ? worst_hidden : worst_shown, err);
  }
  // Bounded by frames of motion, not growing: a shown tip re-enters with a blend no longer
  // than the estimate's jump (last seen two frames ago: <= 2 steps), and a hidden one is its
  // one-frame-old observation plus that blend (<= 3 steps). Without the bound the blend grew
  // by a frame of motion at every re-entry (3.2 cm here).
  EXPECT_LE(worst_hidden, 3 * max_step + 1e-4f);
  EXPECT_LE(worst_shown, 2 * max_step + 1e-4f);
}

// The same flicker with a real (random) network, whose prediction depends on the visible
// set: a marker that stays hidden while another one flickers every frame must stay where it
// was last seen (in object space) while the hand moves rigidly.
TEST(TrackerTemporal, StillHiddenMarkerDoesNotDriftWhileAnotherFlickers) {
  ModelBundle b = testing::random_bundle(33);
  TrackerOptions opt = held_offsets();  // fading would move it toward the prediction on purpose
  opt.offset_cap_m = 10.0;  // the random network predicts far from the template
  Tracker tr(b, opt);
  Sequence s(b.template_H);
  const std::vector<std::pair<int, Eigen::Vector3f>> pose = {
      {3, Eigen::Vector3f(0.01f, 0.01f, 0.0f)}, {4, Eigen::Vector3f(-0.01f, 0.0f, 0.02f)}};
  s.frame(pose, {});
  tr.update(0.0, s.p.data(), s.vis.data(), s.M());
  float worst = 0.0f;
  for (int i = 1; i <= 300; ++i) {
    s.X.translation() += Eigen::Vector3d(0.001, -0.002, 0.0005);
    s.X.linear() = s.X.linear() * Eigen::AngleAxisd(0.01, Eigen::Vector3d(0, 1, 1).normalized());
    s.frame(pose, i % 2 ? std::vector<int>{3, 4} : std::vector<int>{3});
    const TrackerFrame& f = tr.update(i * kDt, s.p.data(), s.vis.data(), s.M());
    ASSERT_EQ(f.status, TrackStatus::kTracked);
    worst = std::max(worst, (marker(f, 3) - s.world(3, pose[0].second)).norm());
  }
  EXPECT_LT(worst, 1e-4f);
}

}  // namespace
}  // namespace fingertrack::runtime
