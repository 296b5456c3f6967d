// layout_observability: the analytic Jacobian matches finite differences of the forward
// kinematics; a fingertip marker alone cannot tell PIP from DIP flexion (rank deficient) and
// one marker on the middle phalanx fixes it; the candidate search names such a marker; the
// report is seeded and checks its options.
#include "fingertrack/hand/observability.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "fingertrack/core/error.h"
#include "fingertrack/hand/hand_model.h"
#include "test_support.h"

namespace fingertrack::hand {
namespace {

using testing::config_path;

// One finger (MCP xyz, PIP, DIP) and a thumb-less palm: three back-of-hand markers and a nail
// marker; `extra` adds marker tables.
std::string finger_model(const std::string& extra) {
  return R"(
[model]
name = "finger"
hand = "right"
[[bone]]
name = "hand"
[[bone]]
name = "index1"
parent = "hand"
finger = "index"
offset = [0.0, -0.09, 0.02]
rest_euler_deg = [90, 0, 0]
dofs = ["x", "y", "z"]
limits_deg = [[-20, 20], [-20, 90], [-10, 10]]
[[bone]]
name = "index2"
parent = "index1"
offset = [0.0, 0.0, 0.045]
dofs = ["y"]
limits_deg = [[0, 110]]
radius = 0.0085
[[bone]]
name = "index3"
parent = "index2"
offset = [0.0, 0.0, 0.026]
dofs = ["y"]
limits_deg = [[0, 80]]
radius = 0.0078
[[bone]]
name = "index_tip"
parent = "index3"
offset = [0.0, 0.0, 0.024]
radius = 0.007
[[marker]]
name = "A"
bone = "hand"
position = [-0.02, -0.05, 0.03]
alignment = true
[[marker]]
name = "B"
bone = "hand"
position = [-0.02, -0.07, -0.02]
alignment = true
[[marker]]
name = "C"
bone = "hand"
position = [-0.02, -0.01, 0.0]
alignment = true
[[marker]]
name = "TIP"
bone = "index_tip"
position = [-0.009, 0.0, 0.0]
)" + extra;
}

const char* kMiddlePhalanxMarker = R"(
[[marker]]
name = "MID"
bone = "index2"
position = [-0.011, 0.0, 0.013]
)";

const DofObservability& dof(const ObservabilitySummary& s, const std::string& name) {
  for (const DofObservability& d : s.dofs)
    if (d.name == name) return d;
  throw std::runtime_error("no DoF " + name);
}

bool contains(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

TEST(Observability, TheAnalyticJacobianMatchesFiniteDifferences) {
  const HandModel m = HandModel::load(config_path("hand/pavllo2018.toml"));
  std::vector<int> bones;
  std::vector<Eigen::Vector3d> pts;
  for (const MarkerSpec& mk : m.markers()) {
    bones.push_back(mk.bone);
    pts.push_back(mk.p_BM);
  }
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> q(size_t(m.num_dofs()));
  for (int j = 0; j < m.num_dofs(); ++j) q[size_t(j)] = m.dofs()[size_t(j)].lower + u(rng) * (m.dofs()[size_t(j)].upper - m.dofs()[size_t(j)].lower);
  const Eigen::MatrixXd J = point_jacobian_H(m, q.data(), bones, pts);
  HandData d = m.make_data();
  const double h = 1e-6;
  double worst = 0, largest = 0;
  for (int j = 0; j < m.num_dofs(); ++j) {
    std::vector<double> qp = q, qn = q;
    qp[size_t(j)] += h;
    qn[size_t(j)] -= h;
    m.forward_kinematics(Eigen::Isometry3d::Identity(), qp.data(), &d);
    const Eigen::Matrix3Xd p = d.p_WM;
    m.forward_kinematics(Eigen::Isometry3d::Identity(), qn.data(), &d);
    const Eigen::Matrix3Xd n = d.p_WM;
    for (int i = 0; i < m.num_markers(); ++i) {
      const Eigen::Vector3d fd = (p.col(i) - n.col(i)) / (2 * h);
      worst = std::max(worst, (fd - J.block<3, 1>(3 * i, j)).norm());
      largest = std::max(largest, fd.norm());
    }
  }
  EXPECT_GT(largest, 0.05);  // metres per radian: a fingertip about its MCP
  EXPECT_LT(worst, 1e-7);
}

TEST(Observability, AFingertipMarkerAloneCannotSplitPipFromDip) {
  const HandModel tip = HandModel::parse(finger_model(""), "tip.toml");
  ObservabilityOptions o;
  o.num_poses = 60;
  const ObservabilitySummary s = layout_observability(tip, o);
  // 3 coordinates of one marker for 5 DoFs: rank 3, two combinations unobserved.
  ASSERT_EQ(s.groups.size(), 1u);
  EXPECT_EQ(s.groups[0].median_rank, 3);
  EXPECT_EQ(s.median_rank, 3);
  EXPECT_LT(s.median_min_singular_m_per_rad, 1e-9);
  for (const char* n : {"index2.y", "index3.y", "index1.y"}) {
    EXPECT_EQ(dof(s, n).grade, "unobserved") << n;
    EXPECT_GT(dof(s, n).unobserved_fraction, 0.99) << n;
  }
  // Each flexion is explained by the other two flexions (the tip moves in one plane).
  EXPECT_TRUE(contains(dof(s, "index2.y").confused_with, "index3.y")) << s.to_text(tip);
  EXPECT_TRUE(contains(dof(s, "index3.y").confused_with, "index2.y")) << s.to_text(tip);
  const std::string text = s.to_text(tip);
  EXPECT_NE(text.find("2 of 5 combinations unobserved among index1.x"), std::string::npos) << text;

  // The best added marker rides on a phalanx proximal of the tip and makes the split
  // observable; with that marker in the layout, the report agrees.
  ASSERT_FALSE(s.best.empty()) << text;
  const MarkerCandidate& best = s.best[0];
  EXPECT_TRUE(best.label.rfind("index1", 0) == 0 || best.label.rfind("index2", 0) == 0) << best.label;
  EXPECT_GT(best.score_gain, 1.0) << text;
  bool pip_fixed = false;
  for (const DofObservability& d : best.changed) pip_fixed = pip_fixed || (d.name == "index2.y" && d.grade != "unobserved");
  EXPECT_TRUE(pip_fixed) << text;

  const HandModel mid = HandModel::parse(finger_model(kMiddlePhalanxMarker), "mid.toml");
  const ObservabilitySummary t = layout_observability(mid, o);
  EXPECT_EQ(t.median_rank, 5) << t.to_text(mid);
  for (const char* n : {"index2.y", "index3.y"}) {
    EXPECT_EQ(dof(t, n).unobserved_fraction, 0.0) << n;
    EXPECT_NE(dof(t, n).grade, "unobserved") << n;
    EXPECT_GT(dof(t, n).median_m_per_rad, 0.003) << n;  // > 0.05 mm/deg
  }
  EXPECT_GT(t.score, s.score + 1.0);
}

TEST(Observability, TheShippedLayouts) {
  ObservabilityOptions o;
  o.num_poses = 40;
  // The reference glove: one marker per finger, so each finger's 5 DoFs have rank 3.
  const HandModel p = HandModel::load(config_path("hand/pavllo2018.toml"));
  const ObservabilitySummary s = layout_observability(p, o);
  EXPECT_EQ(s.median_rank, 26 - 4 * 2) << s.to_text(p);
  EXPECT_EQ(dof(s, "index3.y").grade, "unobserved");
  // Tip and middle markers on every finger: every DoF observed at almost every pose.
  const HandModel q = HandModel::load(config_path("hand/qualisys-glove13.toml"));
  const ObservabilitySummary t = layout_observability(q, o);
  EXPECT_EQ(t.median_rank, 26) << t.to_text(q);
  for (const DofObservability& d : t.dofs) EXPECT_NE(d.grade, "unobserved") << d.name << "\n" << t.to_text(q);
}

TEST(Observability, SeededAndValidated) {
  const HandModel m = HandModel::parse(finger_model(kMiddlePhalanxMarker), "mid.toml");
  ObservabilityOptions o;
  o.num_poses = 30;
  const ObservabilitySummary a = layout_observability(m, o), b = layout_observability(m, o);
  EXPECT_EQ(a.to_text(m), b.to_text(m));
  o.seed = 2;
  EXPECT_NE(layout_observability(m, o).dofs[0].median_m_per_rad, a.dofs[0].median_m_per_rad);
  o = {};
  o.num_poses = 0;
  EXPECT_THROW(layout_observability(m, o), core::InputError);
  o = {};
  o.good_deg = 20;  // above poor_deg
  EXPECT_THROW(layout_observability(m, o), core::InputError);
  o = {};
  o.marker_noise_m = 0;
  EXPECT_THROW(layout_observability(m, o), core::InputError);
}

}  // namespace
}  // namespace fingertrack::hand
