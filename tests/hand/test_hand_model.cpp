// HandModel forward kinematics (double): the rest pose against the reference template,
// geometric properties under motion, sensors, limits, and no heap allocation per call.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <fstream>
#include <map>
#include <new>
#include <random>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/hand/hand_model.h"
#include "test_support.h"

// Counts every plain operator new in this test executable, so a test can assert that a
// call made none. (Aligned new keeps its default implementation; Eigen fixed types in a
// hot path would show up as plain new anyway.)
namespace {
std::atomic<long> g_news{0};
}
void* operator new(std::size_t n) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// GCC cannot see that these pair with the operator new above.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace fingertrack::hand {
namespace {

using fingertrack::testing::config_path;
using fingertrack::testing::shared_data;

long news_now() { return g_news.load(std::memory_order_relaxed); }

struct CsvMarker {
  std::string name;
  Eigen::Vector3d p;
  bool alignment;
};

std::vector<CsvMarker> read_hand_csv(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::string line;
  std::getline(in, line);  // header
  std::vector<CsvMarker> out;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::vector<std::string> f;
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    EXPECT_EQ(f.size(), 9u) << line;
    if (f.size() != 9) continue;
    out.push_back({f[0], Eigen::Vector3d(std::stod(f[1]), std::stod(f[2]), std::stod(f[3])),
                   f[8] == "1"});
  }
  return out;
}

HandModel reference_model() { return HandModel::load(config_path("hand/pavllo2018.toml")); }

std::vector<double> random_angles(const HandModel& m, std::mt19937& rng) {
  std::vector<double> q(m.num_dofs());
  for (int i = 0; i < m.num_dofs(); ++i)
    q[i] = std::uniform_real_distribution<double>(m.dofs()[i].lower, m.dofs()[i].upper)(rng);
  return q;
}

Eigen::Isometry3d random_pose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = core::exp_so3(Eigen::Vector3d(n(rng), n(rng), n(rng)));
  X.translation() = Eigen::Vector3d(n(rng), n(rng), n(rng));
  return X;
}

TEST(HandModel, RestPoseReproducesReferenceTemplate) {
  const HandModel m = reference_model();
  const std::vector<CsvMarker> csv = read_hand_csv(shared_data("pavllo2018/hand.csv"));
  ASSERT_EQ(csv.size(), 9u);
  ASSERT_EQ(m.num_markers(), 9);
  const Eigen::Matrix3Xd rest = m.rest_markers_H();
  double worst = 0.0;
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(m.markers()[i].name, csv[i].name);  // same order as the template
    EXPECT_EQ(m.markers()[i].alignment, csv[i].alignment) << csv[i].name;
    const double err = (rest.col(i) - csv[i].p).norm();
    EXPECT_LT(err, 0.002) << csv[i].name << " is " << err * core::kMmPerM << " mm off";
    worst = std::max(worst, err);
  }
  RecordProperty("worst_rest_error_mm", std::to_string(worst * core::kMmPerM));
}

TEST(HandModel, QualisysRestPoseIsAPlausibleHand) {
  const HandModel m = HandModel::load(config_path("hand/qualisys-glove13.toml"));
  const Eigen::Matrix3Xd rest = m.rest_markers_H();
  auto p = [&](const char* n) { return Eigen::Vector3d(rest.col(m.marker_index(n))); };
  // Distances between the rigid markers as measured in the recording (mm, +-2).
  EXPECT_NEAR((p("hand_top") - p("hand_left")).norm(), 0.0552, 0.002);
  EXPECT_NEAR((p("hand_top") - p("hand_right")).norm(), 0.0447, 0.002);
  EXPECT_NEAR((p("hand_left") - p("hand_right")).norm(), 0.0324, 0.002);
  // Middle-to-tip distances per finger as in the recording (+-4 mm: a different hand).
  EXPECT_NEAR((p("index_tip") - p("index_middle")).norm(), 0.0611, 0.004);
  EXPECT_NEAR((p("middle_tip") - p("middle_middle")).norm(), 0.0657, 0.004);
  EXPECT_NEAR((p("ring_tip") - p("ring_middle")).norm(), 0.0595, 0.004);
  EXPECT_NEAR((p("little_tip") - p("little_middle")).norm(), 0.0385, 0.004);
  EXPECT_NEAR((p("thumb_tip") - p("thumb_middle")).norm(), 0.0325, 0.004);
  // Right hand in H: thumb on +z, back of the hand -x, fingers along -y.
  EXPECT_GT(p("thumb_tip").z(), p("little_tip").z());
  EXPECT_LT(p("hand_top").x(), 0.0);
  EXPECT_LT(p("middle_tip").y(), -0.15);
}

// The simulator tests occlusion with the bone capsules: a marker inside one would never
// be seen, so the shipped configs keep every marker outside every capsule at rest.
TEST(HandModel, MarkersLieOutsideTheBoneCapsules) {
  for (const char* cfg : {"hand/pavllo2018.toml", "hand/qualisys-glove13.toml"}) {
    const HandModel m = HandModel::load(config_path(cfg));
    HandData d = m.make_data();
    const std::vector<double> zeros(m.num_dofs(), 0.0);
    m.forward_kinematics(Eigen::Isometry3d::Identity(), zeros.data(), &d);
    int capsules = 0;
    for (int b = 1; b < m.num_bones(); ++b) {
      const double r = m.bones()[b].radius;
      if (r <= 0) continue;
      ++capsules;
      const Eigen::Vector3d a = d.X_WB[m.bones()[b].parent].translation();
      const Eigen::Vector3d c = d.X_WB[b].translation();
      for (int i = 0; i < m.num_markers(); ++i) {
        const Eigen::Vector3d p = d.p_WM.col(i);
        const double t = std::clamp((p - a).dot(c - a) / (c - a).squaredNorm(), 0.0, 1.0);
        EXPECT_GT((p - (a + t * (c - a))).norm(), r)
            << cfg << ": marker " << m.markers()[i].name << " inside capsule " << m.bones()[b].name;
      }
    }
    EXPECT_EQ(capsules, m.num_bones() - 1) << cfg << ": every link has a capsule";
  }
}

TEST(HandModel, RootPoseMovesEverythingRigidly) {
  const HandModel m = reference_model();
  std::mt19937 rng(1);
  const Eigen::Isometry3d X_WH = random_pose(rng);
  HandData d = m.make_data();
  const std::vector<double> zeros(m.num_dofs(), 0.0);
  m.forward_kinematics(X_WH, zeros.data(), &d);
  const Eigen::Matrix3Xd rest = m.rest_markers_H();
  for (int i = 0; i < m.num_markers(); ++i)
    EXPECT_LT((d.p_WM.col(i) - X_WH * Eigen::Vector3d(rest.col(i))).norm(), 1e-12);
  EXPECT_TRUE(d.X_WB[0].isApprox(X_WH));
}

TEST(HandModel, BoneLengthsAndMarkerStandoffsSurviveMotion) {
  const HandModel m = reference_model();
  std::mt19937 rng(2);
  HandData rest = m.make_data(), moved = m.make_data();
  const std::vector<double> zeros(m.num_dofs(), 0.0);
  m.forward_kinematics(Eigen::Isometry3d::Identity(), zeros.data(), &rest);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<double> q = random_angles(m, rng);
    m.forward_kinematics(random_pose(rng), q.data(), &moved);
    for (int b = 1; b < m.num_bones(); ++b) {
      const int p = m.bones()[b].parent;
      const double l0 = (rest.X_WB[b].translation() - rest.X_WB[p].translation()).norm();
      const double l1 = (moved.X_WB[b].translation() - moved.X_WB[p].translation()).norm();
      EXPECT_NEAR(l0, l1, 1e-12) << m.bones()[b].name;
      EXPECT_NEAR(l0, m.bones()[b].offset_P.norm(), 1e-12);
      EXPECT_TRUE(moved.X_WB[b].linear().isUnitary(1e-12));
    }
    for (int i = 0; i < m.num_markers(); ++i) {
      const int b = m.markers()[i].bone;
      EXPECT_NEAR((moved.p_WM.col(i) - moved.X_WB[b].translation()).norm(),
                  m.markers()[i].p_BM.norm(), 1e-12);
    }
  }
}

TEST(HandModel, PositiveFlexionBendsTowardThePalm) {
  const HandModel m = reference_model();
  HandData rest = m.make_data(), bent = m.make_data();
  const std::vector<double> zeros(m.num_dofs(), 0.0);
  m.forward_kinematics(Eigen::Isometry3d::Identity(), zeros.data(), &rest);
  // The palm faces +x in H (the back of the hand is -x).
  for (const char* f : {"index", "middle", "ring", "pinky"}) {
    for (const char* j : {"1", "2", "3"}) {
      std::vector<double> q = zeros;
      q[m.dof_index(std::string(f) + j + ".y")] = 0.5;
      m.forward_kinematics(Eigen::Isometry3d::Identity(), q.data(), &bent);
      const int tip = m.bone_index(std::string(f) + "_tip");
      const Eigen::Vector3d moved = bent.X_WB[tip].translation() - rest.X_WB[tip].translation();
      EXPECT_GT(moved.x(), 0.005) << f << j << " flexion moves the tip by " << moved.transpose();
      EXPECT_LT(std::abs(moved.z()), 0.5 * moved.x()) << f << j << ": flexion leaves the finger plane";
    }
  }
  for (const char* j : {"thumb1.x", "thumb2.x", "thumb3.x"}) {
    std::vector<double> q = zeros;
    q[m.dof_index(j)] = 0.5;
    m.forward_kinematics(Eigen::Isometry3d::Identity(), q.data(), &bent);
    const int tip = m.bone_index("thumb_tip");
    const Eigen::Vector3d moved = bent.X_WB[tip].translation() - rest.X_WB[tip].translation();
    // Thumb flexion: toward the palm (+x) and across it (toward the little finger, -z).
    EXPECT_GT(moved.x(), 0.003) << j << " moves the tip by " << moved.transpose();
    EXPECT_LT(moved.z(), 0.0) << j << " moves the tip by " << moved.transpose();
  }
}

TEST(HandModel, SensorsFollowTheirBones) {
  const HandModel m = reference_model();
  std::mt19937 rng(3);
  HandData d = m.make_data();
  const std::vector<double> q = random_angles(m, rng);
  m.forward_kinematics(random_pose(rng), q.data(), &d);
  for (int s = 0; s < m.num_sensors(); ++s) {
    const SensorSpec& spec = m.sensors()[s];
    const Eigen::Quaterniond expected =
        Eigen::Quaterniond(d.X_WB[spec.bone].linear()) * spec.R_BS;
    EXPECT_LT((d.R_WS[s].toRotationMatrix() - expected.toRotationMatrix()).norm(), 1e-12)
        << spec.name;
  }
}

TEST(HandModel, ClampToLimits) {
  const HandModel m = reference_model();
  std::vector<double> q(m.num_dofs(), 10.0);
  q[0] = -10.0;
  m.clamp_to_limits(q.data());
  EXPECT_DOUBLE_EQ(q[0], m.dofs()[0].lower);
  for (int i = 1; i < m.num_dofs(); ++i) EXPECT_DOUBLE_EQ(q[i], m.dofs()[i].upper);
  EXPECT_EQ(m.lower_limits().size(), m.num_dofs());
}

TEST(HandModel, ForwardKinematicsDoesNotAllocate) {
  const HandModel m = reference_model();
  HandData d = m.make_data();
  std::mt19937 rng(4);
  const std::vector<double> q = random_angles(m, rng);
  const Eigen::Isometry3d X_WH = random_pose(rng);
  const auto* bones_before = d.X_WB.data();
  const double* markers_before = d.p_WM.data();
  const long before = news_now();
  for (int i = 0; i < 100; ++i) m.forward_kinematics(X_WH, q.data(), &d);
  EXPECT_EQ(news_now() - before, 0);
  EXPECT_EQ(d.X_WB.data(), bones_before);
  EXPECT_EQ(d.p_WM.data(), markers_before);
  // The counter is live: a vector allocation is seen.
  const long probe = news_now();
  std::vector<int> v(10);
  EXPECT_GT(news_now(), probe);
}

TEST(HandModel, MismatchedDataIsAnInternalError) {
  const HandModel m = reference_model();
  const HandModel other = HandModel::load(config_path("hand/qualisys-glove13.toml"));
  HandData d = other.make_data();
  const std::vector<double> q(m.num_dofs(), 0.0);
  EXPECT_THROW(m.forward_kinematics(Eigen::Isometry3d::Identity(), q.data(), &d), core::InternalError);
}

}  // namespace
}  // namespace fingertrack::hand
