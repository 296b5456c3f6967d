// The runner: what is hidden, what is scored, and the figures on a hand-checkable stream.
#include "fingertrack/eval/runner.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"

namespace fingertrack::eval {
namespace {

// Two markers; marker 0 moves 1 cm per frame along x, marker 1 is static. 5 frames at 10 fps.
EvalSequence tiny_sequence() {
  EvalSequence q;
  q.name = "tiny";
  q.fps = 10;
  q.num_frames = 5;
  q.marker_names = {"A", "B"};
  q.joint_names = {"a.x"};
  for (int t = 0; t < 5; ++t) {
    q.time.push_back(0.1 * t);
    for (double v : {0.01 * t, 0.0, 0.0, 1.0, 1.0, 1.0}) q.p_W.push_back(v);
    q.visible.insert(q.visible.end(), {1, 1});
    q.complete.push_back(1);
    q.angles.push_back(0.1 * t);
    q.angles_valid.push_back(1);
  }
  q.angle_source = "truth";
  // Frame 4 lost marker B in the recording: not complete, not scored for markers.
  q.visible[9] = 0;
  q.complete[4] = 0;
  for (int k = 0; k < 3; ++k) q.p_W[4 * 6 + 3 + k] = std::nan("");
  return q;
}

occlusion::OcclusionMask hide_a_at_2_and_3(const EvalSequence& q) {
  occlusion::OcclusionMask m;
  m.num_frames = 5;
  m.num_markers = 2;
  m.occluded = {0, 0, 0, 0, 1, 0, 1, 0, 0, 0};
  occlusion::compute_time_since_occlusion(q.time.data(), &m);
  return m;
}

TEST(Runner, LastKnownPositionFiguresByHand) {
  const EvalSequence q = tiny_sequence();
  FillerMethod lkp(std::make_unique<LastKnownPosition>(2));
  const MethodResult r = run_method(lkp, {q}, {hide_a_at_2_and_3(q)}, "hand");
  EXPECT_EQ(r.frames, 5);
  EXPECT_EQ(r.scored_frames, 4);
  EXPECT_EQ(r.occluded_frames, 2);
  // Hidden A at frames 2 and 3 held at x = 0.01: errors 1 cm and 2 cm.
  const ErrorStats e = r.occluded.euclidean(core::kCmPerM);
  EXPECT_EQ(e.count, 2);
  EXPECT_NEAR(e.rmse, std::sqrt((1.0 + 4.0) / 2), 1e-9);
  EXPECT_NEAR(e.mae, 1.5, 1e-9);
  // All markers of the 4 scored frames: 8 samples, 6 exact.
  EXPECT_EQ(r.all.count(), 8);
  EXPECT_NEAR(r.all.euclidean(core::kCmPerM).rmse, std::sqrt(5.0 / 8), 1e-9);
  EXPECT_EQ(r.per_marker[0].count(), 2);
  EXPECT_EQ(r.per_marker[1].count(), 0);
  // Time since occlusion: 0 s at frame 2 (bin 0), 0.1 s at frame 3 (bin 1).
  EXPECT_EQ(r.by_time_since_occlusion[0].count(), 1);
  EXPECT_EQ(r.by_time_since_occlusion[1].count(), 1);
  EXPECT_NEAR(r.by_time_since_occlusion[1].euclidean(core::kCmPerM).rmse, 2.0, 1e-6);
  EXPECT_FALSE(r.joints.has_value());
}

// Several masks per sequence (evaluate's replays of `recorded`): the sequence is run once per
// mask and the scores pool every run.
TEST(Runner, SeveralMasksPerSequencePoolTheirRuns) {
  const EvalSequence q = tiny_sequence();
  occlusion::OcclusionMask later = hide_a_at_2_and_3(q);
  later.occluded = {0, 0, 0, 0, 0, 0, 1, 0, 0, 0};  // A hidden at frame 3 only
  occlusion::compute_time_since_occlusion(q.time.data(), &later);
  FillerMethod lkp(std::make_unique<LastKnownPosition>(2));
  const MethodResult r = run_method(lkp, {q}, {hide_a_at_2_and_3(q), later}, "hand");
  EXPECT_EQ(r.frames, 10);
  EXPECT_EQ(r.scored_frames, 8);
  EXPECT_EQ(r.occluded_frames, 3);
  // First run: 1 and 2 cm (held at frame 1); second: frame 3 held at frame 2, 1 cm.
  const ErrorStats e = r.occluded.euclidean(core::kCmPerM);
  EXPECT_EQ(e.count, 3);
  EXPECT_NEAR(e.rmse, std::sqrt((1.0 + 4.0 + 1.0) / 3), 1e-9);
  EXPECT_NEAR(e.mae, 4.0 / 3, 1e-9);
}

// Joints: predicts truth + 0.1 rad, except no estimate on frame 0.
class FakeJoints final : public StreamMethod {
 public:
  std::string name() const override { return "fake"; }
  bool outputs_markers() const override { return false; }
  bool outputs_joints() const override { return true; }
  void reset(const EvalSequence& q) override { q_ = &q, t_ = 0; }
  void step(double, const double*, const uint8_t* visible, double*, double* a) override {
    a[0] = t_ == 0 ? std::nan("") : q_->angles[t_] + 0.1;
    seen_hidden_ += visible[0] == 0;
    ++t_;
  }
  int seen_hidden_ = 0;

 private:
  const EvalSequence* q_ = nullptr;
  int t_ = 0;
};

TEST(Runner, JointsScoredWithUnpredictedCounted) {
  const EvalSequence q = tiny_sequence();
  FakeJoints f;
  const MethodResult r = run_method(f, {q}, {hide_a_at_2_and_3(q)}, "hand");
  EXPECT_EQ(f.seen_hidden_, 2) << "the method must see the hidden marker as not visible";
  ASSERT_TRUE(r.joints.has_value());
  EXPECT_EQ(r.unpredicted_joint_frames, 1);
  EXPECT_EQ(r.joints->count(), 4);
  EXPECT_NEAR(r.joints->breakdown().overall.rmse, 0.1 * core::kDegPerRad, 1e-9);
  EXPECT_EQ(r.joints_occluded_frames->count(), 2);
}

TEST(Runner, HiddenMarkersReachTheMethodAsNaN) {
  struct Probe final : public MarkerFiller {
    std::string name() const override { return "probe"; }
    int num_markers() const override { return 2; }
    void reset() override {}
    void step(double, const double* p, const uint8_t* v, double* out) override {
      if (!v[0]) {
        EXPECT_TRUE(std::isnan(p[0]));
      }
      for (int i = 0; i < 6; ++i) out[i] = std::isnan(p[i]) ? 0.0 : p[i];
    }
  };
  const EvalSequence q = tiny_sequence();
  FillerMethod m(std::make_unique<Probe>());
  run_method(m, {q}, {hide_a_at_2_and_3(q)}, "hand");
}

TEST(Runner, GhostsReachTheMethodAsVisibleAndAreScoredAsHidden) {
  // Frame 2: A and B swapped; frame 3: A spiked by 1 m in y.
  const EvalSequence q = tiny_sequence();
  occlusion::OcclusionMask mask = hide_a_at_2_and_3(q);
  mask.occluded[2 * 2 + 1] = 1;
  mask.ghost_from.assign(10, -1);
  mask.ghost_offset.assign(30, 0.0f);
  mask.ghost_from[2 * 2] = 1;
  mask.ghost_from[2 * 2 + 1] = 0;
  mask.ghost_from[3 * 2] = 0;
  mask.ghost_offset[3 * 2 * 3 + 1] = 1.0f;
  occlusion::compute_time_since_occlusion(q.time.data(), &mask);
  struct Echo final : public MarkerFiller {  // passes its input through
    std::string name() const override { return "echo"; }
    int num_markers() const override { return 2; }
    void reset() override {}
    int frame = 0;
    void step(double, const double* p, const uint8_t* v, double* out) override {
      EXPECT_TRUE(v[0] && (frame == 4 || v[1])) << frame;
      if (frame == 2) {
        EXPECT_EQ(p[0], 1.0);
      }
      if (frame == 3) {
        EXPECT_DOUBLE_EQ(p[1], 1.0);
      }
      for (int i = 0; i < 6; ++i) out[i] = p[i];
      ++frame;
    }
  };
  FillerMethod m(std::make_unique<Echo>());
  const MethodResult r = run_method(m, {q}, {mask}, "ghosts");
  // Echoing the ghosts is wrong by their displacement, on the three ghost samples.
  EXPECT_EQ(r.occluded.count(), 3);
  EXPECT_GT(r.occluded.euclidean().rmse, 0.5);
}

// Methods that leave hidden samples unpredicted: every method is also scored on the samples
// all of them predicted. A hidden from frame 0 (no history) and at frame 3.
TEST(Runner, CommonSamplesAreThoseEveryMethodPredicted) {
  struct Origin final : public MarkerFiller {  // fills every marker at the origin
    std::string name() const override { return "origin"; }
    int num_markers() const override { return 2; }
    void reset() override {}
    void step(double, const double*, const uint8_t*, double* out) override {
      for (int i = 0; i < 6; ++i) out[i] = 0.0;
    }
  };
  const EvalSequence q = tiny_sequence();
  occlusion::OcclusionMask mask;
  mask.num_frames = 5;
  mask.num_markers = 2;
  mask.occluded = {1, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  occlusion::compute_time_since_occlusion(q.time.data(), &mask);
  FillerMethod lkp(std::make_unique<LastKnownPosition>(2)), origin(std::make_unique<Origin>());
  std::vector<MethodResult> rs = {run_method(lkp, {q}, {mask}, "s"), run_method(origin, {q}, {mask}, "s")};
  MethodResult other_scenario = run_method(origin, {q}, {mask}, "t");
  rs.push_back(other_scenario);
  EXPECT_EQ(rs[0].hidden_errors.size(), 3u);
  EXPECT_EQ(rs[0].unpredicted_markers, 2);  // frames 0 and 1: never seen yet
  EXPECT_EQ(rs[1].occluded.count(), 3);
  score_common_samples(&rs);
  for (const MethodResult& r : rs) {
    EXPECT_TRUE(r.hidden_errors.empty());
    EXPECT_EQ(r.common_of, 3);
  }
  // Frame 3 only: last known x = 0.02 (1 cm off), the origin 3 cm off.
  EXPECT_EQ(rs[0].common.count(), 1);
  EXPECT_EQ(rs[1].common.count(), 1);
  EXPECT_NEAR(rs[0].common.stats(core::kCmPerM).rmse, 1.0, 1e-6);
  EXPECT_NEAR(rs[1].common.stats(core::kCmPerM).rmse, 3.0, 1e-6);
  // Alone in its scenario, a method's common set is everything it predicted.
  EXPECT_EQ(rs[2].common.count(), 3);
}

TEST(Runner, BadOptions) {
  RunOptions o;
  o.tso_bin_s = 0;
  EXPECT_THROW(o.validate(), core::InputError);
}

}  // namespace
}  // namespace fingertrack::eval
