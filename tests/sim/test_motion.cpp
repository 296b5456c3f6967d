#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "fingertrack/core/units.h"
#include "fingertrack/sim/motion.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

struct Fixture {
  HandModel model = HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
  SimOptions options = testing::default_options();
  GestureLibrary lib = load_gestures(options.motion.gestures_path, model, options.motion);
};

TEST(Motion, RolesFollowTheFingerAxes) {
  Fixture f;
  const DofRoles r = dof_roles(f.model, f.options.motion);
  EXPECT_EQ(r.role[size_t(f.model.dof_index("index1.y"))], DofRoles::kFlexion);
  EXPECT_EQ(r.role[size_t(f.model.dof_index("index1.x"))], DofRoles::kAbduction);
  EXPECT_EQ(r.role[size_t(f.model.dof_index("index1.z"))], DofRoles::kOther);
  EXPECT_EQ(r.role[size_t(f.model.dof_index("thumb1.x"))], DofRoles::kFlexion);
  EXPECT_EQ(r.role[size_t(f.model.dof_index("thumb1.y"))], DofRoles::kAbduction);
  EXPECT_EQ(r.level[size_t(f.model.dof_index("ring3.y"))], 3);
  ASSERT_EQ(r.fingers.size(), 5u);
  // Across the palm: the little finger on one side, the thumb on the other.
  EXPECT_EQ(r.fingers.front(), "pinky");
  EXPECT_EQ(r.fingers.back(), "thumb");
}

TEST(Motion, AnglesStayInsideLimitsAndMoveSmoothly) {
  Fixture f;
  MotionGenerator gen(f.model, f.options.motion, &f.lib, 60.0, 7);
  const int J = f.model.num_dofs();
  const Eigen::VectorXd lo = f.model.lower_limits(), hi = f.model.upper_limits();
  std::vector<double> q(static_cast<size_t>(J)), prev(static_cast<size_t>(J));
  double max_step = 0.0;
  std::set<std::string> labels;
  for (int t = 0; t < 60 * 120; ++t) {
    gen.next(q.data());
    labels.insert(gen.label());
    for (int d = 0; d < J; ++d) {
      ASSERT_GE(q[size_t(d)], lo[d] - 1e-12);
      ASSERT_LE(q[size_t(d)], hi[d] + 1e-12);
      if (t > 0) max_step = std::max(max_step, std::abs(q[size_t(d)] - prev[size_t(d)]));
    }
    prev = q;
  }
  // Human-like speeds: no joint jumps more than ~15 deg in one 1/60 s frame.
  EXPECT_LT(max_step, 15.0 * kRadPerDeg);
  EXPECT_GT(labels.size(), 8u);  // gestures and random poses are mixed
  EXPECT_TRUE(labels.count("random"));
}

TEST(Motion, RandomPosesCoupleDistalToMiddleJoints) {
  Fixture f;
  MotionGenerator gen(f.model, f.options.motion, nullptr, 60.0, 11);
  const int J = f.model.num_dofs();
  std::vector<double> q(static_cast<size_t>(J));
  const int pip = f.model.dof_index("middle2.y"), dip = f.model.dof_index("middle3.y");
  const int pip_i = f.model.dof_index("index2.y"), pip_r = f.model.dof_index("ring2.y");
  double sxy = 0, sxx = 0, sx = 0, sy = 0, syy = 0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    gen.random_pose(q.data());
    // DIP ~ 2/3 PIP within the noise (3 deg) and the limit clamp.
    const double expect = std::min(0.67 * q[size_t(pip)], f.model.upper_limits()[dip]);
    EXPECT_NEAR(q[size_t(dip)], expect, 12 * kRadPerDeg);
    const double a = q[size_t(pip_i)], b = q[size_t(pip)];
    sx += a, sy += b, sxy += a * b, sxx += a * a, syy += b * b;
    (void)pip_r;
  }
  const double cov = sxy / n - sx / n * sy / n;
  const double corr = cov / std::sqrt((sxx / n - sx * sx / n / n) * (syy / n - sy * sy / n / n));
  EXPECT_GT(corr, 0.4);  // neighbouring fingers curl together
}

TEST(Motion, SameSeedSameMotion) {
  Fixture f;
  MotionGenerator a(f.model, f.options.motion, &f.lib, 60.0, 5), b(f.model, f.options.motion, &f.lib, 60.0, 5),
      c(f.model, f.options.motion, &f.lib, 60.0, 6);
  const int J = f.model.num_dofs();
  std::vector<double> qa(static_cast<size_t>(J)), qb(static_cast<size_t>(J)), qc(static_cast<size_t>(J));
  bool differs = false;
  for (int t = 0; t < 600; ++t) {
    a.next(qa.data());
    b.next(qb.data());
    c.next(qc.data());
    ASSERT_EQ(qa, qb);
    differs = differs || qa != qc;
  }
  EXPECT_TRUE(differs);
}

}  // namespace
}  // namespace fingertrack::sim
