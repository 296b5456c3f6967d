#include "fingertrack/runtime/finger_directions.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "runtime_test_util.h"

namespace fingertrack::runtime {
namespace {

hand::HandModel reference_hand() {
  const std::string path = testing::reference_hand_model_path();
  return hand::HandModel::parse(core::read_text_file(path), path);
}

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

TEST(FingerAligner, FindsTheFingersOfTheReferenceHand) {
  const hand::HandModel h = reference_hand();
  const FingerAligner fa(h, h.marker_names());
  ASSERT_EQ(fa.fingers().size(), 5u);
  EXPECT_EQ(fa.num_correctable(), 5);
  for (const auto& f : fa.fingers()) {
    EXPECT_TRUE(f.correctable) << f.name << ": " << f.why_not;
    const std::string base = h.bones()[f.base_bone].name;
    EXPECT_EQ(base, f.name + "1");
  }
  auto tip_of = [&](const std::string& finger) {
    for (const auto& f : fa.fingers())
      if (f.name == finger) return h.markers()[f.tip_marker_model].name;
    return std::string();
  };
  EXPECT_EQ(tip_of("index"), "LMIF");
  EXPECT_EQ(tip_of("thumb"), "LTHF");  // not LPAL, which sits on thumb2
  EXPECT_EQ(tip_of("pinky"), "LBAF");
  // Tracking without the fingertip marker: listed, not correctable.
  std::vector<std::string> names = h.marker_names();
  names[5] = "unrelated";
  const FingerAligner partial(h, names);
  EXPECT_EQ(partial.num_correctable(), 4);
}

TEST(FingerAligner, PointsEachObservedFingerAtItsMarker) {
  const hand::HandModel h = reference_hand();
  const FingerAligner fa(h, h.marker_names());
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
  X_WH.linear() = Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 0, 1).normalized()).toRotationMatrix();
  X_WH.translation() = Eigen::Vector3d(0.2, 0.1, 1.0);
  // Truth: a flexed hand. Estimate: the same with wrong MCP angles.
  std::vector<double> q_true(h.num_dofs(), 0.0);
  for (int d = 0; d < h.num_dofs(); ++d) q_true[d] = 0.15 + 0.02 * d;
  hand::HandData truth = h.make_data();
  h.forward_kinematics(X_WH, q_true.data(), &truth);
  std::vector<float> obs(3 * h.num_markers());
  for (int m = 0; m < h.num_markers(); ++m)
    for (int k = 0; k < 3; ++k) obs[3 * m + k] = float(truth.p_WM(k, m));
  std::vector<uint8_t> seen(h.num_markers(), 1);
  const int lmif = h.marker_index("LMIF"), lthf = h.marker_index("LTHF");
  seen[lthf] = 0;  // thumb tip not observed: the thumb must stay as it is
  std::vector<double> q = q_true;
  for (const char* dof : {"index1.x", "index1.y", "thumb1.x", "thumb1.y"})
    q[h.dof_index(dof)] += 0.25;
  const std::vector<double> q_before = q;
  hand::HandData est = h.make_data();
  h.forward_kinematics(X_WH, q.data(), &est);
  const int index1 = h.bone_index("index1");
  const Eigen::Vector3d base = est.X_WB[index1].translation();
  const Eigen::Vector3d target(obs[3 * lmif], obs[3 * lmif + 1], obs[3 * lmif + 2]);
  const double before = angle_between(est.p_WM.col(lmif) - base, target - base);
  ASSERT_GT(before, 0.05);

  const int n = fa.apply(X_WH, obs.data(), seen.data(), core::kPi, q.data(), &est);
  // index for sure; the others point right already up to float rounding of the targets.
  EXPECT_GE(n, 1);
  EXPECT_LE(n, 4);
  EXPECT_LT(angle_between(est.p_WM.col(lmif) - base, target - base), 1e-6);
  // data was refreshed with the new angles (the rotated fingers' bones, markers and sensors
  // only): bit for bit the aligner's forward kinematics from scratch, the hand model's within
  // rounding. (est came from the hand model's: the bones apply() keeps are its.)
  hand::HandData check = h.make_data(), fast = h.make_data();
  h.forward_kinematics(X_WH, q.data(), &check);
  EXPECT_LT((check.p_WM - est.p_WM).cwiseAbs().maxCoeff(), 1e-14);
  std::vector<double> q_again = q_before;
  hand::HandData refreshed = h.make_data();
  fa.forward_kinematics(X_WH, q_again.data(), &refreshed);
  fa.apply(X_WH, obs.data(), seen.data(), core::kPi, q_again.data(), &refreshed);
  for (int d = 0; d < h.num_dofs(); ++d) EXPECT_NEAR(q_again[d], q[d], 1e-12) << d;
  fa.forward_kinematics(X_WH, q_again.data(), &fast);
  EXPECT_EQ(fast.p_WM, refreshed.p_WM);
  for (int b = 0; b < h.num_bones(); ++b)
    EXPECT_EQ(fast.X_WB[b].matrix(), refreshed.X_WB[b].matrix()) << h.bones()[b].name;
  for (int i = 0; i < h.num_sensors(); ++i)
    EXPECT_EQ(fast.R_WS[i].coeffs(), refreshed.R_WS[i].coeffs()) << h.sensors()[i].name;
  // Only base joints moved; the unobserved thumb kept its angles.
  for (int d = 0; d < h.num_dofs(); ++d) {
    const std::string& bone = h.bones()[h.dofs()[d].bone].name;
    if (bone.back() != '1' || bone == "thumb1") {
      EXPECT_EQ(q[d], q_before[d]) << h.dofs()[d].name;
    }
  }
  // Fingers already pointing right (middle: estimate = truth) barely move.
  for (const char* dof : {"middle1.x", "middle1.y", "middle1.z"})
    EXPECT_NEAR(q[h.dof_index(dof)], q_true[h.dof_index(dof)], 1e-6) << dof;
}

// The aligner's forward kinematics (fast sin / cos, rest rotations as matrices) against the
// hand model's: every bone, marker and sensor within rounding, over random poses.
TEST(FingerAligner, ForwardKinematicsMatchesTheHandModel) {
  const hand::HandModel h = reference_hand();
  const FingerAligner fa(h, h.marker_names());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  hand::HandData ref = h.make_data(), fast = h.make_data();
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(3.0 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
                     .toRotationMatrix();
    X.translation() = Eigen::Vector3d(u(rng), u(rng), 1.0 + u(rng));
    std::vector<double> q(h.num_dofs());
    for (double& a : q) a = 1.5 * u(rng);
    h.forward_kinematics(X, q.data(), &ref);
    fa.forward_kinematics(X, q.data(), &fast);
    for (int b = 0; b < h.num_bones(); ++b)
      worst = std::max(worst, (ref.X_WB[b].matrix() - fast.X_WB[b].matrix()).cwiseAbs().maxCoeff());
    worst = std::max(worst, (ref.p_WM - fast.p_WM).cwiseAbs().maxCoeff());
    for (int i = 0; i < h.num_sensors(); ++i)
      worst = std::max(worst, (ref.R_WS[i].coeffs() - fast.R_WS[i].coeffs()).cwiseAbs().maxCoeff());
  }
  std::printf("largest difference from HandModel::forward_kinematics: %.3g\n", worst);
  EXPECT_LT(worst, 1e-14);
  EXPECT_GT(h.num_bones(), 10);
}

TEST(FingerAligner, ClampsLargeCorrections) {
  const hand::HandModel h = reference_hand();
  const FingerAligner fa(h, h.marker_names());
  std::vector<double> q(h.num_dofs(), 0.0);
  hand::HandData d = h.make_data();
  const Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  h.forward_kinematics(X, q.data(), &d);
  const int lmif = h.marker_index("LMIF");
  const Eigen::Vector3d base = d.X_WB[h.bone_index("index1")].translation();
  // Target 60 degrees away about an axis perpendicular to the finger.
  const Eigen::Vector3d u = d.p_WM.col(lmif) - base;
  const Eigen::Vector3d axis = u.unitOrthogonal();
  const Eigen::Vector3d target = base + Eigen::AngleAxisd(60 * core::kRadPerDeg, axis) * u;
  std::vector<float> obs(3 * h.num_markers(), 0.0f);
  std::vector<uint8_t> seen(h.num_markers(), 0);
  seen[lmif] = 1;
  for (int k = 0; k < 3; ++k) obs[3 * lmif + k] = float(target[k]);
  EXPECT_EQ(fa.apply(X, obs.data(), seen.data(), 20 * core::kRadPerDeg, q.data(), &d), 1);
  EXPECT_NEAR(angle_between(d.p_WM.col(lmif) - base, target - base), 40 * core::kRadPerDeg, 1e-3);
}

// Near 90 degrees of MCP flexion the base joint's Euler angles (abduction x, flexion y, twist
// z) are at gimbal lock: an Euler decomposition of the correcting rotation flips x and z by
// 180 degrees there (the bug that made the post-processing worsen the joints). The
// correction must leave every angle about as far from the truth as the network put it: at
// gimbal lock abduction and twist turn about nearly the same axis, so the smallest change
// of angles legitimately shares a correction between them (a few degrees), a flip does not.
TEST(FingerAligner, DoesNotFlipNearNinetyDegreesOfFlexion) {
  const hand::HandModel h = reference_hand();
  const FingerAligner fa(h, h.marker_names());
  const Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
  const int lmif = h.marker_index("LMIF");
  const int index1 = h.bone_index("index1");
  const int dx = h.dof_index("index1.x"), dy = h.dof_index("index1.y"), dz = h.dof_index("index1.z");
  int cases = 0;
  // Truths past the 90 degree limit too (a subject's hand is not the model's): the network
  // predicts past it as well, and the correction may go as far as the network did.
  for (double flex_deg : {75.0, 85.0, 88.0, 89.5, 90.0, 91.0, 93.0}) {
    for (double net_err_deg : {-8.0, -2.0, 3.0, 6.0}) {
      if (flex_deg > 90.0 && net_err_deg < 0.0) continue;
      std::vector<double> q_true(h.num_dofs(), 0.0);
      for (int d = 0; d < h.num_dofs(); ++d) q_true[d] = 0.1;  // a mildly flexed hand
      q_true[dx] = 5 * core::kRadPerDeg;
      q_true[dy] = flex_deg * core::kRadPerDeg;
      q_true[dz] = 2 * core::kRadPerDeg;
      hand::HandData truth = h.make_data();
      h.forward_kinematics(X_WH, q_true.data(), &truth);
      std::vector<float> obs(3 * h.num_markers(), 0.0f);
      std::vector<uint8_t> seen(h.num_markers(), 0);
      seen[lmif] = 1;
      for (int k = 0; k < 3; ++k) obs[3 * lmif + k] = float(truth.p_WM(k, lmif));
      // The network: flexion off by net_err (possibly past the 90 degree limit), abduction
      // and twist off by a few degrees.
      std::vector<double> q = q_true;
      q[dx] += 4 * core::kRadPerDeg;
      q[dy] += net_err_deg * core::kRadPerDeg;
      q[dz] -= 3 * core::kRadPerDeg;
      const std::vector<double> q_net = q;
      hand::HandData est = h.make_data();
      h.forward_kinematics(X_WH, q.data(), &est);
      ASSERT_EQ(fa.apply(X_WH, obs.data(), seen.data(), core::kPi, q.data(), &est), 1);
      const Eigen::Vector3d base = est.X_WB[index1].translation();
      const Eigen::Vector3d target(obs[3 * lmif], obs[3 * lmif + 1], obs[3 * lmif + 2]);
      EXPECT_LT(angle_between(est.p_WM.col(lmif) - base, target - base), 1e-5)
          << "flexion " << flex_deg << ", network error " << net_err_deg;
      for (int d : {dx, dy, dz}) {
        const double net_off = std::abs(q_net[d] - q_true[d]);
        EXPECT_LE(std::abs(q[d] - q_true[d]), net_off + 3.0 * core::kRadPerDeg)
            << h.dofs()[d].name << " at flexion " << flex_deg << ", network error "
            << net_err_deg << ": " << q[d] / core::kRadPerDeg << " deg, truth "
            << q_true[d] / core::kRadPerDeg;
      }
      ++cases;
    }
  }
  EXPECT_EQ(cases, 24);
}

}  // namespace
}  // namespace fingertrack::runtime
