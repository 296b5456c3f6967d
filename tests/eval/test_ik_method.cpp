// The markers-only IK baseline: recovers the angles that made the markers; hidden markers
// reach it as not visible; layout errors.
#include "fingertrack/eval/ik_method.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "eval_test_data.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"

namespace fingertrack::eval {
namespace {

TEST(IkMethod, FollowsTheMotionWithEveryMarker) {
  const io::Session s = testdata::make_session("S1_01", "S1", 120);
  const EvalSequence q = sequence_from_session(s, AngleSource::kAuto, "mem");
  IkMethodOptions o;
  o.calibrate = false;
  IkMethod ik(testdata::reference_hand(), o);
  occlusion::OcclusionMask none;
  none.num_frames = q.num_frames;
  none.num_markers = q.num_markers();
  none.occluded.assign(size_t(q.num_frames) * q.num_markers(), 0);
  occlusion::compute_time_since_occlusion(q.time.data(), &none);
  const MethodResult r = run_method(ik, {q}, {none}, "none");
  ASSERT_TRUE(r.joints.has_value());
  EXPECT_EQ(r.unpredicted_joint_frames, 0);
  const JointErrorBreakdown b = r.joints->breakdown();
  std::printf("markers-only IK, every marker visible: RMSE %.2f deg\n", b.overall.rmse);
  // 9 markers for 26 angles is underdetermined; the fingertip-driven MCP flexions are not.
  // (The glove-only firmer angle prior, FusionOptions::angle_prior_range_fraction, once
  // reached this markers-only tracker and made it 25.8 deg.)
  EXPECT_LT(b.overall.rmse, 8.0);  // measured 5.7
  for (size_t i = 0; i < b.finger_names.size(); ++i) EXPECT_TRUE(std::isfinite(b.per_finger[i].rmse));
}

TEST(IkMethod, NoRootPoseNoEstimate) {
  // The alignment markers (first three) hidden on the first 10 frames: no estimate there.
  const io::Session s = testdata::make_session("S1_01", "S1", 30);
  const EvalSequence q = sequence_from_session(s, AngleSource::kAuto, "mem");
  IkMethodOptions o;
  o.calibrate = false;
  IkMethod ik(testdata::reference_hand(), o);
  occlusion::OcclusionMask m;
  m.num_frames = q.num_frames;
  m.num_markers = q.num_markers();
  m.occluded.assign(size_t(q.num_frames) * q.num_markers(), 0);
  const auto align = testdata::reference_hand().alignment_markers();
  for (int t = 0; t < 10; ++t)
    for (int a : align) m.occluded[size_t(t) * q.num_markers() + a] = 1;
  occlusion::compute_time_since_occlusion(q.time.data(), &m);
  const MethodResult r = run_method(ik, {q}, {m}, "custom");
  EXPECT_EQ(r.unpredicted_joint_frames, 10);
  EXPECT_EQ(r.joints->count(), 20 * 26);
}

TEST(IkMethod, LayoutMismatch) {
  io::Session s = testdata::make_session("S1_01", "S1", 5);
  s.marker_names[8] = "OTHER";
  const EvalSequence q = sequence_from_session(s, AngleSource::kAuto, "mem");
  IkMethod ik(testdata::reference_hand(), IkMethodOptions{});
  EXPECT_THROW(ik.reset(q), core::InputError);
}

}  // namespace
}  // namespace fingertrack::eval
