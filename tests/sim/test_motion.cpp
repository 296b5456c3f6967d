#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "fingertrack/core/units.h"
#include "fingertrack/sim/motion.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

struct Fixture {
  hand::HandModel model = hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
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
  EXPECT_LT(max_step, 15.0 * core::kRadPerDeg);
  EXPECT_GT(labels.size(), 8u);  // gestures and random poses are mixed
  EXPECT_TRUE(labels.count("random"));
}

TEST(Motion, RandomPosesCoupleDistalToMiddleJoints) {
  Fixture f;
  // Fixed neighbour coupling (the default scenario draws it per session).
  f.options.motion.neighbour_coupling = {0.6, 0.6};
  f.options.motion.joint_independence = {0.0, 0.0};
  MotionGenerator gen(f.model, f.options.motion, nullptr, 60.0, 11);
  const int J = f.model.num_dofs();
  std::vector<double> q(static_cast<size_t>(J));
  const int pip = f.model.dof_index("middle2.y"), dip = f.model.dof_index("middle3.y");
  const int pip_i = f.model.dof_index("index2.y"), pip_r = f.model.dof_index("ring2.y");
  double sxy = 0, sxx = 0, sx = 0, sy = 0, syy = 0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    gen.random_pose(q.data());
    // DIP = this session's ratio x PIP within 5 std of the noise and the limit clamp.
    const Coupling& c = gen.coupling();
    const double expect = std::min(c.dip_pip_ratio * q[size_t(pip)], f.model.upper_limits()[dip]);
    EXPECT_NEAR(q[size_t(dip)], expect, 5 * c.dip_noise_deg * core::kRadPerDeg);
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

TEST(Motion, CouplingIsDrawnPerSessionInsideTheRanges) {
  Fixture f;
  const MotionOptions& o = f.options.motion;
  ASSERT_LT(o.dip_pip_ratio.lo, o.dip_pip_ratio.hi);  // the default scenario randomizes
  std::set<double> ratios;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const MotionGenerator gen(f.model, o, &f.lib, 60.0, seed);
    const Coupling& c = gen.coupling();
    EXPECT_GE(c.dip_pip_ratio, o.dip_pip_ratio.lo);
    EXPECT_LE(c.dip_pip_ratio, o.dip_pip_ratio.hi);
    EXPECT_GE(c.enslaving, o.enslaving.lo);
    EXPECT_LE(c.enslaving, o.enslaving.hi);
    EXPECT_GE(c.independent_finger, o.independent_finger.lo);
    EXPECT_LE(c.independent_finger, o.independent_finger.hi);
    ratios.insert(c.dip_pip_ratio);
    // Same seed, same coupling.
    EXPECT_EQ(MotionGenerator(f.model, o, &f.lib, 60.0, seed).coupling().dip_pip_ratio, c.dip_pip_ratio);
  }
  EXPECT_EQ(ratios.size(), 20u);
  // A single number fixes the value for every session.
  MotionOptions fixed;
  const MotionGenerator gen(f.model, fixed, nullptr, 60.0, 4);
  EXPECT_EQ(gen.coupling().dip_pip_ratio, 0.67);
  EXPECT_EQ(gen.coupling().enslaving, 0.0);
}

// Frames of segments that move one finger alone; returns per segment the total
// flexion change of every finger (by level), tremor off.
std::vector<std::vector<double>> isolated_segments(const Fixture& f, double enslaving) {
  MotionOptions o;
  o.tremor_deg = 0.0;
  o.gesture_fraction = 0.0;
  o.independent_finger = {1.0, 1.0};
  o.enslaving = {enslaving, enslaving};
  MotionGenerator gen(f.model, o, nullptr, 60.0, 9);
  const DofRoles roles = dof_roles(f.model, o);
  const int J = f.model.num_dofs(), F = int(roles.fingers.size());
  std::vector<double> q(static_cast<size_t>(J)), prev(static_cast<size_t>(J)), start(static_cast<size_t>(J));
  std::vector<std::vector<double>> out;
  gen.next(prev.data());
  start = prev;
  bool moving = false;
  for (int t = 0; t < 60 * 60; ++t) {
    gen.next(q.data());
    bool now = q != prev;
    if (moving && !now) {  // a segment ended: per finger, the largest flexion change
      std::vector<double> change(size_t(F), 0.0);
      for (int d = 0; d < J; ++d)
        if (roles.finger[size_t(d)] >= 0 && roles.role[size_t(d)] == DofRoles::kFlexion)
          change[size_t(roles.finger[size_t(d)])] =
              std::max(change[size_t(roles.finger[size_t(d)])], std::abs(q[size_t(d)] - start[size_t(d)]));
      out.push_back(change);
    }
    if (!moving && now) start = prev;
    moving = now;
    prev = q;
  }
  return out;
}

TEST(Motion, IndependentFingersMoveAloneOrDragTheirNeighbours) {
  Fixture f;
  const auto alone = isolated_segments(f, 0.0);
  ASSERT_GT(alone.size(), 20u);
  for (const auto& change : alone) {
    int moved = 0;
    for (double c : change) moved += c > 1e-12;
    EXPECT_LE(moved, 1);
  }
  const auto dragged = isolated_segments(f, 0.3);
  int with_neighbours = 0;
  for (const auto& change : dragged) {
    const double most = *std::max_element(change.begin(), change.end());
    int followers = 0;
    for (double c : change) {
      if (c > 1e-12 && c < most) {
        ++followers;
        EXPECT_LE(c, 0.3 * most + 1e-9);  // neighbours follow by the enslaved share at most
      }
    }
    with_neighbours += followers > 0;
  }
  EXPECT_GT(with_neighbours, int(dragged.size()) / 3);
}


// Correlation of the MCP and PIP flexion velocities of one finger over random poses.
double mcp_pip_velocity_correlation(const Fixture& f, double lag_s) {
  MotionOptions o;
  o.tremor_deg = 0.0;
  o.gesture_fraction = 0.0;
  o.random_hold_s = {0.0, 0.0};
  o.joint_lag_s = {lag_s, lag_s};
  MotionGenerator gen(f.model, o, nullptr, 60.0, 21);
  EXPECT_EQ(gen.coupling().joint_lag_s, lag_s);
  const int J = f.model.num_dofs();
  const size_t mcp = size_t(f.model.dof_index("middle1.y")), pip = size_t(f.model.dof_index("middle2.y"));
  std::vector<double> q(static_cast<size_t>(J)), prev(static_cast<size_t>(J));
  gen.next(prev.data());
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  const int n = 60 * 300;
  for (int t = 0; t < n; ++t) {
    gen.next(q.data());
    const double a = q[mcp] - prev[mcp], b = q[pip] - prev[pip];
    sx += a, sy += b, sxx += a * a, syy += b * b, sxy += a * b;
    prev = q;
  }
  const double cov = sxy / n - sx / n * sy / n;
  return cov / std::sqrt((sxx / n - sx * sx / n / n) * (syy / n - sy * sy / n / n));
}

TEST(Motion, JointLagMovesAFingersJointsOutOfStep) {
  Fixture f;
  // Without a lag the joints of a finger share one min-jerk profile per transition (a
  // straight line in joint space): their velocities correlate strongly. With a lag of up
  // to 0.25 s on 0.3-0.8 s transitions they peak at different times.
  const double in_step = mcp_pip_velocity_correlation(f, 0.0);
  const double lagged = mcp_pip_velocity_correlation(f, 0.25);
  EXPECT_GT(in_step, 0.6);
  EXPECT_LT(lagged, in_step - 0.15) << "in step " << in_step;
}

TEST(Motion, MotionLimitsReplaceTheModelsForMatchingDofs) {
  Fixture f;
  MotionOptions o;
  o.limits_deg = {{"index3.y", -30.0, 80.0}, {"*3.y", -10.0, 70.0}, {"middle3.y", -25.0, 75.0}};
  const JointLimits l = motion_limits(f.model, o);
  const size_t index_dip = size_t(f.model.dof_index("index3.y")), middle_dip = size_t(f.model.dof_index("middle3.y"));
  const size_t ring_dip = size_t(f.model.dof_index("ring3.y")), pip = size_t(f.model.dof_index("index2.y"));
  EXPECT_NEAR(l.lower[index_dip], -10.0 * core::kRadPerDeg, 1e-12);  // the later "*3.y" wins
  EXPECT_NEAR(l.lower[middle_dip], -25.0 * core::kRadPerDeg, 1e-12);
  EXPECT_NEAR(l.upper[ring_dip], 70.0 * core::kRadPerDeg, 1e-12);
  EXPECT_EQ(l.lower[pip], f.model.lower_limits()[Eigen::Index(pip)]);  // untouched
  o.limits_deg = {{"index9.y", -30.0, 80.0}};
  const std::string msg = fingertrack::testing::error_of([&] { motion_limits(f.model, o); });
  EXPECT_NE(msg.find("'index9.y' matches no DoF"), std::string::npos) << msg;
}

TEST(Motion, AGestureBeyondTheModelLimitsNeedsMotionLimits) {
  Fixture f;
  const std::string text = R"(
[[gesture]]
name = "flat_pinch"
angles = [["index2.y", 50], ["index3.y", -20]]
)";
  MotionOptions o;
  o.gesture_fraction = 1.0;
  o.tremor_deg = 0.0;
  o.gesture_jitter_deg = 0.0;
  o.calibration_pose_s = 0.0;
  const size_t dip = size_t(f.model.dof_index("index3.y"));
  auto lowest_dip = [&](const MotionOptions& m) {
    const GestureLibrary lib = parse_gestures(text, "g.toml", f.model, m);
    MotionGenerator gen(f.model, m, &lib, 60.0, 3);
    std::vector<double> q(size_t(f.model.num_dofs()));
    double lowest = 1.0;
    for (int t = 0; t < 120; ++t) {
      gen.next(q.data());
      lowest = std::min(lowest, q[dip]);
    }
    return lowest;
  };
  EXPECT_NEAR(lowest_dip(o), 0.0, 1e-12);  // the model's DIP limit is 0
  o.limits_deg = {{"index3.y", -30.0, 80.0}};
  EXPECT_NEAR(lowest_dip(o), -20.0 * core::kRadPerDeg, 1e-9);
}

}  // namespace
}  // namespace fingertrack::sim
