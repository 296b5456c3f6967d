// The Tracker with a recurrent (gru) marker net: one step per tracked frame with the time
// since seen, the offsets' re-run from the state before last frame's step, restarts on reset
// and on long gaps, and held frames that do not step. Expected values are computed here with
// marker_net_step on inputs built by hand (the frames are the template under a rigid pose, so
// the object-space inputs are the template itself).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fingertrack/runtime/tracker.h"
#include "runtime_test_util.h"

namespace fingertrack::runtime {
namespace {

constexpr int kTip = 5;  // LMIF

struct GruFixture {
  ModelBundle b = testing::with_random_gru(testing::template_predictor_bundle(), {16}, 31);
  int M = b.num_markers();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  std::vector<float> p;
  std::vector<uint8_t> vis;

  GruFixture() {
    X.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 1).normalized()).toRotationMatrix();
    X.translation() = Eigen::Vector3d(-0.2, 1.1, 0.3);
  }
  // The template at pose X with `hidden` markers missing (NaN, not visible).
  void frame(const std::vector<int>& hidden) {
    p.assign(3 * M, 0.0f);
    vis.assign(M, 1);
    for (int m = 0; m < M; ++m) {
      const Eigen::Vector3d w = X * b.template_H.col(m).cast<double>();
      for (int k = 0; k < 3; ++k) p[3 * m + k] = float(w[k]);
    }
    for (int h : hidden) {
      vis[h] = 0;
      for (int k = 0; k < 3; ++k) p[3 * h + k] = std::numeric_limits<float>::quiet_NaN();
    }
  }
  const TrackerFrame& feed(Tracker& tr, double t, const std::vector<int>& hidden) {
    frame(hidden);
    return tr.update(t, p.data(), vis.data(), M);
  }
  // The marker net's input for the template with `hidden` markers and their seconds.
  Eigen::VectorXf input(const std::vector<int>& hidden, float seconds) const {
    Eigen::VectorXf x(5 * M);
    x.head(3 * M) = Eigen::Map<const Eigen::VectorXf>(b.template_H.data(), 3 * M);
    x.segment(3 * M, M).setOnes();
    x.tail(M).setZero();
    for (int h : hidden) {
      x.segment(3 * h, 3).setZero();
      x[3 * M + h] = 0.0f;
      x[4 * M + h] = seconds;
    }
    return x;
  }
  // One step: output (object space), state updated in place.
  Eigen::VectorXf step(const Eigen::VectorXf& x, Eigen::VectorXf* state) const {
    Eigen::VectorXf y(3 * M);
    std::vector<float> scratch(marker_net_scratch_size(b));
    marker_net_step(b, x.data(), state->data(), y.data(), state->data(), scratch.data());
    return y;
  }
  Eigen::Vector3f world(const Eigen::Vector3f& o) const { return (X * o.cast<double>()).cast<float>(); }
};

Eigen::Vector3f marker(const TrackerFrame& f, int m) {
  return Eigen::Vector3f(f.p_W[3 * m], f.p_W[3 * m + 1], f.p_W[3 * m + 2]);
}

TEST(TrackerGru, StepsOnEveryTrackedFrameWithTheTimeSinceSeen) {
  GruFixture g;
  TrackerOptions opt;
  opt.use_offsets = false;  // the estimate of a hidden marker is the net's prediction
  Tracker tr(g.b, opt);
  ASSERT_EQ(g.b.marker_state_size(), 16);
  // Frame 0 all visible (a stateless net would not even run), 1-2 the tip hidden, 3 all
  // visible, 4 hidden again.
  const std::vector<std::vector<int>> hidden = {{}, {kTip}, {kTip}, {}, {kTip}};
  const std::vector<float> seconds = {0.0f, 0.01f, 0.02f, 0.0f, 0.01f};
  Eigen::VectorXf state = Eigen::VectorXf::Zero(16);
  float state_effect = 0.0f;
  for (int i = 0; i < 5; ++i) {
    const double t = 0.01 * i;
    const TrackerFrame& f = g.feed(tr, t, hidden[i]);
    ASSERT_EQ(f.status, TrackStatus::kTracked) << i;
    Eigen::VectorXf fresh = Eigen::VectorXf::Zero(16);
    const Eigen::VectorXf x = g.input(hidden[i], float(t - (i == 4 ? 0.01 * 3 : 0.0)));
    ASSERT_NEAR(x[4 * g.M + kTip], hidden[i].empty() ? 0.0f : seconds[i], 1e-7f);
    const Eigen::VectorXf y = g.step(x, &state);
    if (hidden[i].empty()) continue;
    const Eigen::Vector3f expect = g.world(y.segment<3>(3 * kTip));
    EXPECT_LT((marker(f, kTip) - expect).norm(), 1e-5f) << "frame " << i;
    state_effect = std::max(state_effect,
                            (g.step(x, &fresh) - y).segment<3>(3 * kTip).norm());
  }
  // The carried state changes the predictions (else this test could not tell).
  EXPECT_GT(state_effect, 1e-3f);
}

TEST(TrackerGru, OffsetsRerunLastFrameFromThisFramesState) {
  GruFixture g;
  TrackerOptions opt;
  opt.hidden_offset_time_constant_s = 0.0;  // held offsets: frame 2 is exact too
  opt.hidden_offset_motion_scale_m = 0.0;
  Tracker tr(g.b, opt);
  g.feed(tr, 0.0, {});
  const TrackerFrame& f1 = g.feed(tr, 0.01, {kTip});
  ASSERT_EQ(f1.status, TrackStatus::kTracked);
  EXPECT_EQ(f1.num_offsets_active, 1);
  // The hand did not move: the re-run of frame 0 through frame 1's set has frame 1's inputs
  // exactly and starts from frame 1's state (after frame 0's step), so it equals frame 1's
  // prediction and the tip stays exactly where it was last seen.
  const Eigen::VectorXf x1 = g.input({kTip}, 0.01f);
  Eigen::VectorXf s0 = Eigen::VectorXf::Zero(16), s1 = Eigen::VectorXf::Zero(16);
  g.step(g.input({}, 0.0f), &s1);
  Eigen::VectorXf s2 = s1;
  const Eigen::Vector3f pred1 = g.step(x1, &s2).segment<3>(3 * kTip);
  const Eigen::Vector3f offset = g.b.template_H.col(kTip) - pred1;
  EXPECT_LT((marker(f1, kTip) - g.world(g.b.template_H.col(kTip))).norm(), 1e-5f);
  // Re-running from the state before frame 0's step (zeros) would not: the two differ here
  // by 20 times the tolerance, so this test tells which state the re-run used.
  const Eigen::Vector3f from_zero = g.step(x1, &s0).segment<3>(3 * kTip);
  EXPECT_GT((pred1 - from_zero).norm(), 2e-4f);
  // Still hidden, no change of set: the same offset on this frame's prediction.
  const TrackerFrame& f2 = g.feed(tr, 0.02, {kTip});
  const Eigen::Vector3f pred2 = g.step(g.input({kTip}, 0.02f), &s2).segment<3>(3 * kTip);
  EXPECT_LT((marker(f2, kTip) - g.world(pred2 + offset)).norm(), 1e-5f);
}

// Frames 0..4 at 100 Hz, the tip hidden from frame 2.
void warm_up(GruFixture& g, Tracker& tr) {
  for (int i = 0; i < 5; ++i) {
    const std::vector<int> hidden = i >= 2 ? std::vector<int>{kTip} : std::vector<int>{};
    ASSERT_EQ(g.feed(tr, 0.01 * i, hidden).status, TrackStatus::kTracked);
  }
}

TEST(TrackerGru, LongGapsAndResetRestartTheState) {
  GruFixture g;
  TrackerOptions opt;
  opt.max_gap_s = 0.5;
  const double t_late = 0.04 + 0.6;
  Tracker fresh(g.b, opt);
  const std::vector<float> start = g.feed(fresh, t_late, {kTip, 7}).p_W;
  // After a gap longer than max_gap_s: the same frame as a fresh tracker's first.
  Tracker gap(g.b, opt);
  warm_up(g, gap);
  EXPECT_EQ(g.feed(gap, t_late, {kTip, 7}).p_W, start);
  // After reset(): the same.
  Tracker reset(g.b, opt);
  warm_up(g, reset);
  reset.reset();
  EXPECT_EQ(g.feed(reset, t_late, {kTip, 7}).p_W, start);
  // Control: a short gap carries the state (and the offsets), and the frame differs.
  Tracker carry(g.b, opt);
  warm_up(g, carry);
  const TrackerFrame& c = g.feed(carry, 0.05, {kTip, 7});
  Eigen::Map<const Eigen::VectorXf> a(c.p_W.data(), 3 * g.M), s(start.data(), 3 * g.M);
  EXPECT_GT((a - s).cwiseAbs().maxCoeff(), 1e-4f);
}

// A held frame (too few markers to align) does not step the net and changes no temporal
// state: the next frame is what it would have been without the held one.
TEST(TrackerGru, HeldFramesDoNotStep) {
  GruFixture g;
  Tracker with_hold(g.b), without(g.b);
  warm_up(g, with_hold);
  warm_up(g, without);
  std::vector<int> most;
  for (int m = 0; m < g.M; ++m)
    if (m != 0 && m != 1) most.push_back(m);
  EXPECT_EQ(g.feed(with_hold, 0.05, most).status, TrackStatus::kHeld);
  const std::vector<float> a = g.feed(with_hold, 0.06, {kTip}).p_W;
  EXPECT_EQ(g.feed(without, 0.06, {kTip}).p_W, a);
}

TEST(TrackerGru, OffsetsOnAndOffBothTrackWithoutNaN) {
  GruFixture g;
  for (bool offsets : {true, false}) {
    TrackerOptions opt;
    opt.use_offsets = offsets;
    Tracker tr(g.b, opt);
    int tracked = 0;
    for (int i = 0; i < 300; ++i) {
      std::vector<int> hidden;
      if (i % 7 < 3) hidden.push_back(kTip);
      if (i % 11 < 5) hidden.push_back(3 + i % 5);
      if (i % 50 == 49) hidden = {2, 3, 4, 5, 6, 7, 8};  // held
      const TrackerFrame& f = g.feed(tr, 0.01 * i + (i >= 150 ? 2.0 : 0.0), hidden);
      tracked += f.status == TrackStatus::kTracked;
      for (float v : f.p_W) ASSERT_TRUE(std::isfinite(v)) << "frame " << i;
      for (float v : f.angles) ASSERT_TRUE(std::isfinite(v)) << "frame " << i;
    }
    EXPECT_GT(tracked, 280) << "offsets " << offsets;
  }
}

// The same tracker path with a tcn marker net (the state: each layer's recent inputs).
struct TcnFixture : GruFixture {
  TcnFixture() { b = testing::with_random_tcn(testing::template_predictor_bundle(), {16, 16, 16}, 41); }
};

TEST(TrackerTcn, StepsOnEveryTrackedFrameWithTheTimeSinceSeen) {
  TcnFixture g;
  TrackerOptions opt;
  opt.use_offsets = false;
  Tracker tr(g.b, opt);
  const int S = g.b.marker_state_size();
  ASSERT_EQ(S, 5 * g.M + 2 * 16 + 4 * 16);
  Eigen::VectorXf state = Eigen::VectorXf::Zero(S);
  float state_effect = 0.0f;
  double last_seen = 0.0;
  // The tip visible on frames 0-2 and 6, hidden otherwise: more frames than the receptive
  // field (8).
  for (int i = 0; i < 12; ++i) {
    const double t = 0.01 * i;
    const bool hide = !(i <= 2 || i == 6);
    const std::vector<int> hidden = hide ? std::vector<int>{kTip} : std::vector<int>{};
    const TrackerFrame& f = g.feed(tr, t, hidden);
    ASSERT_EQ(f.status, TrackStatus::kTracked) << i;
    const Eigen::VectorXf x = g.input(hidden, float(t - last_seen));
    if (!hide) last_seen = t;
    const Eigen::VectorXf y = g.step(x, &state);
    if (!hide) continue;
    EXPECT_LT((marker(f, kTip) - g.world(y.segment<3>(3 * kTip))).norm(), 1e-5f) << "frame " << i;
    Eigen::VectorXf fresh = Eigen::VectorXf::Zero(S);
    state_effect = std::max(state_effect, (g.step(x, &fresh) - y).segment<3>(3 * kTip).norm());
  }
  EXPECT_GT(state_effect, 1e-3f);
}

TEST(TrackerTcn, LongGapsAndResetRestartTheState) {
  TcnFixture g;
  TrackerOptions opt;
  opt.max_gap_s = 0.5;
  const double t_late = 0.04 + 0.6;
  Tracker fresh(g.b, opt);
  const std::vector<float> start = g.feed(fresh, t_late, {kTip, 7}).p_W;
  Tracker gap(g.b, opt);
  warm_up(g, gap);
  EXPECT_EQ(g.feed(gap, t_late, {kTip, 7}).p_W, start);
  Tracker reset(g.b, opt);
  warm_up(g, reset);
  reset.reset();
  EXPECT_EQ(g.feed(reset, t_late, {kTip, 7}).p_W, start);
  Tracker carry(g.b, opt);
  warm_up(g, carry);
  const TrackerFrame& c = g.feed(carry, 0.05, {kTip, 7});
  Eigen::Map<const Eigen::VectorXf> a(c.p_W.data(), 3 * g.M), s(start.data(), 3 * g.M);
  EXPECT_GT((a - s).cwiseAbs().maxCoeff(), 1e-4f);
}

}  // namespace
}  // namespace fingertrack::runtime
