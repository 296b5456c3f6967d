// Every metric against values computed by hand on tiny inputs.
#include "fingertrack/eval/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"

namespace fingertrack::eval {
namespace {

TEST(ErrorAccumulator, RmseMaeMaxOfSignedErrors) {
  ErrorAccumulator a(true);
  a.add(3.0);
  a.add(-4.0);
  const ErrorStats s = a.stats();
  EXPECT_EQ(s.count, 2);
  EXPECT_NEAR(s.rmse, std::sqrt(12.5), 1e-12);
  EXPECT_NEAR(s.mae, 3.5, 1e-12);
  EXPECT_NEAR(s.max, 4.0, 1e-12);
  EXPECT_NEAR(s.median, 3.5, 1e-6);
  // Scale converts units.
  EXPECT_NEAR(a.stats(100.0).rmse, 100.0 * std::sqrt(12.5), 1e-9);
}

TEST(ErrorAccumulator, EmptyIsNaNNotZero) {
  ErrorAccumulator a;
  EXPECT_TRUE(std::isnan(a.stats().rmse));
  EXPECT_EQ(a.stats().count, 0);
}

TEST(ErrorAccumulator, MergeEqualsAddingAll) {
  ErrorAccumulator a(true), b(true), all(true);
  for (double e : {1.0, 2.0}) a.add(e), all.add(e);
  for (double e : {-5.0, 0.5, 7.0}) b.add(e), all.add(e);
  a.merge(b);
  EXPECT_NEAR(a.stats().rmse, all.stats().rmse, 1e-12);
  EXPECT_NEAR(a.stats().mae, all.stats().mae, 1e-12);
  EXPECT_NEAR(a.stats().p95, all.stats().p95, 1e-6);
}

TEST(Metrics, JointAndFingerNames) {
  EXPECT_EQ(joint_of_dof("index1.x"), "index1");
  EXPECT_EQ(joint_of_dof("wrist"), "wrist");
  EXPECT_EQ(finger_of_joint("index1"), "index");
  EXPECT_EQ(finger_of_joint("l_thumb2"), "thumb");
  EXPECT_EQ(finger_of_joint("Pinky3"), "pinky");
}

TEST(Metrics, JointBreakdownByHand) {
  const std::vector<std::string> names = {"index1.x", "index1.y", "thumb2.x"};
  // Errors (radians): frame 0: 0.1, -0.2, 0.3; frame 1: 0.0, 0.2, -0.1.
  const std::vector<double> truth = {1.0, 2.0, -1.0, 0.5, 0.5, 0.5};
  std::vector<double> pred = {1.1, 1.8, -0.7, 0.5, 0.7, 0.4};
  const JointErrorBreakdown b = joint_errors(pred, truth, names);
  EXPECT_EQ(b.overall.count, 6);
  EXPECT_NEAR(b.overall.rmse, std::sqrt(0.19 / 6) * core::kDegPerRad, 1e-9);
  EXPECT_NEAR(b.overall.mae, 0.9 / 6 * core::kDegPerRad, 1e-9);
  ASSERT_EQ(b.per_dof.size(), 3u);
  EXPECT_NEAR(b.per_dof[1].rmse, 0.2 * core::kDegPerRad, 1e-9);
  EXPECT_NEAR(b.per_dof[2].mae, 0.2 * core::kDegPerRad, 1e-9);
  ASSERT_EQ(b.joint_names, (std::vector<std::string>{"index1", "thumb2"}));
  EXPECT_NEAR(b.per_joint[0].rmse, std::sqrt(0.09 / 4) * core::kDegPerRad, 1e-9);
  EXPECT_NEAR(b.per_joint[1].rmse, std::sqrt(0.10 / 2) * core::kDegPerRad, 1e-9);
  ASSERT_EQ(b.finger_names, (std::vector<std::string>{"index", "thumb"}));
  EXPECT_NEAR(b.per_finger[0].mae, 0.5 / 4 * core::kDegPerRad, 1e-9);
}

TEST(Metrics, JointErrorsWrapAround) {
  const JointErrorBreakdown b = joint_errors({3.1}, {-3.1}, {"thumb1.x"});
  EXPECT_NEAR(b.overall.rmse, (2 * core::kPi - 6.2) * core::kDegPerRad, 1e-9);
}

TEST(Metrics, JointFingerFromHandModel) {
  JointErrorAccumulator acc({"a.x", "b.x"}, {"index", ""});
  const double pred[2] = {0.1, 0.2}, truth[2] = {0, 0};
  acc.add_frame(pred, truth);
  const auto b = acc.breakdown();
  EXPECT_EQ(b.finger_names, (std::vector<std::string>{"index", "palm"}));
}

TEST(Metrics, JointValidMaskSkipsAngles) {
  JointErrorAccumulator acc({"a.x", "b.x"});
  const double pred[2] = {0.1, 0.2}, truth[2] = {0, 0};
  const uint8_t valid[2] = {1, 0};
  acc.add_frame(pred, truth, valid);
  EXPECT_EQ(acc.count(), 1);
  EXPECT_NEAR(acc.breakdown().overall.rmse, 0.1 * core::kDegPerRad, 1e-9);
}

TEST(Metrics, MarkerErrorsBothFamiliesBothSets) {
  // One frame, two markers: marker 0 hidden with error (3, 4, 0) cm, marker 1 visible, exact.
  const std::vector<double> truth = {0, 0, 0, 1, 1, 1};
  const std::vector<double> pred = {0.03, 0.04, 0, 1, 1, 1};
  const MarkerErrorSummary s = marker_errors(pred, truth, {1, 0}, 2);
  EXPECT_NEAR(s.occluded_euclidean.rmse, 5.0, 1e-9);
  EXPECT_NEAR(s.occluded_euclidean.mae, 5.0, 1e-9);
  EXPECT_NEAR(s.occluded_per_coordinate.rmse, std::sqrt(25.0 / 3), 1e-9);
  EXPECT_NEAR(s.occluded_per_coordinate.mae, 7.0 / 3, 1e-9);
  EXPECT_NEAR(s.all_euclidean.rmse, std::sqrt(12.5), 1e-9);
  EXPECT_NEAR(s.all_euclidean.mae, 2.5, 1e-9);
  EXPECT_NEAR(s.all_per_coordinate.rmse, std::sqrt(25.0 / 6), 1e-9);
  EXPECT_NEAR(s.all_per_coordinate.mae, 7.0 / 6, 1e-9);
  // Per-coordinate RMSE is the Euclidean one over sqrt(3).
  EXPECT_NEAR(s.occluded_per_coordinate.rmse * std::sqrt(3.0), s.occluded_euclidean.rmse, 1e-9);
}

TEST(Metrics, MarkerErrorsCountUnpredicted) {
  const double nan = std::nan("");
  const MarkerErrorSummary s =
      marker_errors({nan, nan, nan, 0, 0, 0.02}, {0, 0, 0, 0, 0, 0}, {1, 1}, 2);
  EXPECT_EQ(s.unpredicted, 1);
  EXPECT_EQ(s.occluded_euclidean.count, 1);
  EXPECT_NEAR(s.occluded_euclidean.rmse, 2.0, 1e-9);
}

TEST(Metrics, MarkerErrorsRejectBadShapes) {
  EXPECT_THROW(marker_errors({0, 0, 0}, {0, 0, 0}, {1, 1}, 2), core::InputError);
  EXPECT_THROW(joint_errors({0, 0}, {0}, {"a.x"}), core::InputError);
}

TEST(Metrics, EmpiricalCdf) {
  const auto c = empirical_cdf({3, 1, 2, 4}, {0.5, 1.0, 2.5, 4.0});
  EXPECT_EQ(c, (std::vector<double>{0.0, 0.25, 0.5, 1.0}));
}

}  // namespace
}  // namespace fingertrack::eval
