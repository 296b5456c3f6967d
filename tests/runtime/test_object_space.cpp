#include "fingertrack/runtime/object_space.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>

#include "runtime_test_util.h"

namespace fingertrack::runtime {
namespace {

struct Scene {
  Eigen::Matrix3Xf tmpl;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  std::vector<float> p_W;
  std::vector<uint8_t> vis;
};

Scene make_scene() {
  Scene s;
  s.tmpl = testing::random_bundle().template_H;
  s.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -1.0, 0.4).normalized()).toRotationMatrix();
  s.t = Eigen::Vector3d(0.4, 1.1, -0.2);
  for (int m = 0; m < s.tmpl.cols(); ++m) {
    const Eigen::Vector3d p = s.R * s.tmpl.col(m).cast<double>() + s.t;
    for (int k = 0; k < 3; ++k) s.p_W.push_back(float(p[k]));
    s.vis.push_back(1);
  }
  return s;
}

TEST(ObjectSpace, RecoversTheTemplateAndPose) {
  Scene s = make_scene();
  std::vector<float> out(15, -1.0f);
  core::Alignment X;
  ASSERT_EQ(to_object_space(s.tmpl, s.p_W.data(), s.vis.data(), false, {0, 1, 2}, out.data(), &X),
            core::AlignStatus::kOk);
  for (int m = 0; m < 5; ++m)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(out[3 * m + k], s.tmpl(k, m), 1e-6);
  EXPECT_LT((X.R - s.R).norm(), 1e-6);
  EXPECT_LT((X.t - s.t).norm(), 1e-6);
}

TEST(ObjectSpace, OccludedAndNonFiniteMarkersAreZero) {
  Scene s = make_scene();
  s.vis[3] = 0;
  s.p_W[3 * 3] = 123.0f;  // ignored: not visible
  s.p_W[3 * 4 + 1] = std::numeric_limits<float>::quiet_NaN();  // visible but NaN
  std::vector<float> out(15, -1.0f);
  ASSERT_EQ(to_object_space(s.tmpl, s.p_W.data(), s.vis.data(), false, {0, 1, 2}, out.data(),
                            nullptr),
            core::AlignStatus::kOk);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(out[9 + k], 0.0f);
    EXPECT_EQ(out[12 + k], 0.0f);
    EXPECT_NEAR(out[k], s.tmpl(k, 0), 1e-6);
  }
}

TEST(ObjectSpace, AlignmentMarkersOnlyIgnoresTheOthers) {
  Scene s = make_scene();
  s.p_W[3 * 4] += 0.05f;  // a displaced finger marker must not move the alignment
  std::vector<float> all(15), only(15);
  to_object_space(s.tmpl, s.p_W.data(), s.vis.data(), false, {0, 1, 2}, all.data(), nullptr);
  to_object_space(s.tmpl, s.p_W.data(), s.vis.data(), true, {0, 1, 2}, only.data(), nullptr);
  for (int m = 0; m < 3; ++m)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(only[3 * m + k], s.tmpl(k, m), 1e-6);
  EXPECT_GT(std::abs(all[0] - s.tmpl(0, 0)), 1e-4);
}

TEST(ObjectSpace, TooFewPointsGivesZerosAndKeepsThePose) {
  Scene s = make_scene();
  s.vis = {1, 0, 0, 1, 0};
  std::vector<float> out(15, -1.0f);
  core::Alignment X;
  X.t = Eigen::Vector3d(9, 9, 9);
  EXPECT_EQ(to_object_space(s.tmpl, s.p_W.data(), s.vis.data(), false, {0, 1, 2}, out.data(), &X),
            core::AlignStatus::kTooFewPoints);
  for (float v : out) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(X.t, Eigen::Vector3d(9, 9, 9));
  s.vis = {1, 0, 0, 1, 1};
  EXPECT_EQ(to_object_space(s.tmpl, s.p_W.data(), s.vis.data(), true, {0, 1, 2}, out.data(), &X),
            core::AlignStatus::kTooFewPoints);
}

TEST(ObjectSpace, FramesVariantCountsAlignedFrames) {
  Scene s = make_scene();
  std::vector<float> p = s.p_W;
  p.insert(p.end(), s.p_W.begin(), s.p_W.end());
  std::vector<uint8_t> v = s.vis;
  v.insert(v.end(), {0, 0, 1, 1, 0});
  std::vector<float> out(30);
  core::AlignStatus st[2];
  EXPECT_EQ(to_object_space_frames(s.tmpl, p.data(), v.data(), 2, false, {0, 1, 2}, out.data(), st),
            1);
  EXPECT_EQ(st[0], core::AlignStatus::kOk);
  EXPECT_EQ(st[1], core::AlignStatus::kTooFewPoints);
  EXPECT_NEAR(out[14], s.tmpl(2, 4), 1e-6);
}

}  // namespace
}  // namespace fingertrack::runtime
