#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "fingertrack/core/error.h"
#include "fingertrack/sim/subjects.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

double hand_length(const hand::HandModel& m) {
  const Eigen::Matrix3Xd p = m.rest_markers_H();
  return p.col(m.marker_index("LINF")).norm();  // wrist to the middle fingertip marker
}

TEST(Subjects, DefaultSubjectsSpanSmallToLargeHands) {
  const SimOptions o = testing::default_options();
  const hand::HandModel base = hand::HandModel::load(o.hand_model_path);
  std::map<std::string, double> length;
  for (const SubjectOptions& s : o.subjects) {
    Rng rng(1);
    const SubjectSession ss = make_subject_session(base, s, rng, "test");
    length[s.name] = hand_length(ss.hand);
    // The glove's skeleton is the base model, not the subject's hand.
    EXPECT_NEAR(hand_length(ss.glove), hand_length(base), 1e-9);
  }
  ASSERT_EQ(length.size(), 4u);
  EXPECT_LT(length["S1"], length["S4"]);
  EXPECT_LT(length["S4"], length["S3"]);
  EXPECT_LT(length["S3"], length["S2"]);
  EXPECT_GT(length["S2"] / length["S1"], 1.15);
}

TEST(Subjects, MarkersAreReplacedWithJitterEverySession) {
  const SimOptions o = testing::default_options();
  const hand::HandModel base = hand::HandModel::load(o.hand_model_path);
  SubjectOptions s = o.subjects[0];
  s.marker_jitter_mm = 3.0;
  Rng a(1), b(2);
  const SubjectSession s1 = make_subject_session(base, s, a, "test");
  const SubjectSession s2 = make_subject_session(base, s, b, "test");
  double sum2 = 0.0;
  int n = 0;
  for (int m = 0; m < base.num_markers(); ++m) {
    const Eigen::Vector3d d = s1.marker_offsets_B[size_t(m)] - s1.hand.markers()[size_t(m)].p_BM;
    sum2 += d.squaredNorm();
    n += 3;
    EXPECT_GT((s1.marker_offsets_B[size_t(m)] - s2.marker_offsets_B[size_t(m)]).norm(), 0.0);
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.003, 0.0015);
}

TEST(Subjects, InvalidShapeIsAnInputError) {
  const hand::HandModel base = hand::HandModel::load(testing::default_options().hand_model_path);
  SubjectOptions s;
  s.name = "SX";
  s.finger_scale["elbow"] = 1.1;
  Rng rng(1);
  EXPECT_THROW(make_subject_session(base, s, rng, "scenario.toml"), core::InputError);
}

}  // namespace
}  // namespace fingertrack::sim
