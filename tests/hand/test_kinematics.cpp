// Templated kinematics (kinematics.h): equal to the double FK, correct derivatives with a
// forward-mode dual number (what ceres::Jet does), parameter semantics, no allocation.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fingertrack/core/rotation.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/hand/kinematics.h"
#include "test_support.h"

namespace fingertrack::hand {
namespace {

using fingertrack::testing::config_path;

// Forward-mode dual number a + d eps: one directional derivative.
struct Dual {
  double a = 0.0, d = 0.0;
  Dual() = default;
  Dual(double v) : a(v) {}  // NOLINT: implicit, like ceres::Jet's scalar constructor
  Dual(double v, double dv) : a(v), d(dv) {}
};
Dual operator+(Dual x, Dual y) { return {x.a + y.a, x.d + y.d}; }
Dual operator-(Dual x, Dual y) { return {x.a - y.a, x.d - y.d}; }
Dual operator-(Dual x) { return {-x.a, -x.d}; }
Dual operator*(Dual x, Dual y) { return {x.a * y.a, x.d * y.a + x.a * y.d}; }
Dual operator*(Dual x, double s) { return {x.a * s, x.d * s}; }
Dual operator/(Dual x, Dual y) { return {x.a / y.a, (x.d * y.a - x.a * y.d) / (y.a * y.a)}; }
bool operator>(Dual x, Dual y) { return x.a > y.a; }
Dual sin(Dual x) { return {std::sin(x.a), std::cos(x.a) * x.d}; }
Dual cos(Dual x) { return {std::cos(x.a), -std::sin(x.a) * x.d}; }
Dual sqrt(Dual x) { return {std::sqrt(x.a), x.d / (2.0 * std::sqrt(x.a))}; }

HandModel reference_model() { return HandModel::load(config_path("hand/pavllo2018.toml")); }

struct Case {
  Eigen::Isometry3d X_WH;
  std::vector<double> q;
};

Case random_case(const HandModel& m, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Case c;
  c.X_WH = Eigen::Isometry3d::Identity();
  c.X_WH.linear() = core::exp_so3(Eigen::Vector3d(n(rng), n(rng), n(rng)));
  c.X_WH.translation() = Eigen::Vector3d(n(rng), n(rng), n(rng));
  for (const DofSpec& d : m.dofs())
    c.q.push_back(std::uniform_real_distribution<double>(d.lower, d.upper)(rng));
  return c;
}

TEST(Kinematics, TemplatedDoubleEqualsForwardKinematics) {
  for (const char* cfg : {"hand/pavllo2018.toml", "hand/qualisys-glove13.toml"}) {
    const HandModel m = HandModel::load(config_path(cfg));
    HandData d = m.make_data();
    std::mt19937 rng(11);
    std::vector<double> p(3 * m.num_markers());
    std::vector<Eigen::Matrix3d> R_WB(m.num_bones()), R_WS(m.num_sensors());
    std::vector<Eigen::Vector3d> p_WB(m.num_bones());
    for (int trial = 0; trial < 25; ++trial) {
      const Case c = random_case(m, rng);
      m.forward_kinematics(c.X_WH, c.q.data(), &d);
      const Eigen::Matrix3d R_WH = c.X_WH.linear();
      const Eigen::Vector3d p_WH = c.X_WH.translation();
      marker_positions<double>(m, R_WH, p_WH, c.q.data(), nullptr, nullptr, p.data(),
                               R_WB.data());
      for (int i = 0; i < m.num_markers(); ++i)
        EXPECT_LT((Eigen::Vector3d(p[3 * i], p[3 * i + 1], p[3 * i + 2]) - d.p_WM.col(i)).norm(),
                  1e-12) << cfg << " marker " << m.markers()[i].name;
      bone_poses<double>(m, R_WH, p_WH, c.q.data(), nullptr, R_WB.data(), p_WB.data());
      for (int b = 0; b < m.num_bones(); ++b) {
        EXPECT_LT((R_WB[b] - d.X_WB[b].linear()).norm(), 1e-12) << m.bones()[b].name;
        EXPECT_LT((p_WB[b] - d.X_WB[b].translation()).norm(), 1e-12) << m.bones()[b].name;
      }
      sensor_orientations<double>(m, R_WH, c.q.data(), nullptr, R_WS.data());
      for (int s = 0; s < m.num_sensors(); ++s)
        EXPECT_LT((R_WS[s] - d.R_WS[s].toRotationMatrix()).norm(), 1e-12) << m.sensors()[s].name;
    }
  }
}

// The chain form: a finger from its first joint, based at its parent's pose, walks to the
// same joint positions as the whole hand.
TEST(Kinematics, ChainPositionsEqualForwardKinematics) {
  for (const char* cfg : {"hand/pavllo2018.toml", "hand/qualisys-glove13.toml"}) {
    const HandModel m = HandModel::load(config_path(cfg));
    HandData d = m.make_data();
    std::mt19937 rng(12);
    int chains = 0;
    for (int trial = 0; trial < 10; ++trial) {
      const Case c = random_case(m, rng);
      m.forward_kinematics(c.X_WH, c.q.data(), &d);
      for (int first = 1; first < m.num_bones(); ++first) {
        if (m.bones()[first].parent != 0) continue;
        std::vector<int> bones{first};
        std::vector<double> q_chain;
        for (int b = 1; b < m.num_bones(); ++b)
          if (m.bones()[b].parent == bones.back()) bones.push_back(b);
        for (int b : bones)
          for (int k = 0; k < m.bones()[b].num_dofs; ++k)
            q_chain.push_back(c.q[m.bones()[b].first_dof + k]);
        const Eigen::Isometry3d& X_WP = d.X_WB[0];
        std::vector<Eigen::Vector3d> p(bones.size());
        chain_positions<double>(m, bones.data(), int(bones.size()), X_WP.linear(),
                                X_WP.translation(), q_chain.data(), p.data());
        for (size_t i = 0; i < bones.size(); ++i)
          EXPECT_LT((p[i] - d.X_WB[bones[i]].translation()).norm(), 1e-12)
              << cfg << " bone " << m.bones()[bones[i]].name;
        ++chains;
      }
    }
    EXPECT_EQ(chains, 50) << cfg;  // five fingers
  }
}

// d p_WM / d q_k through the dual number == central finite differences of the double FK.
TEST(Kinematics, DualNumberDerivativesMatchFiniteDifferences) {
  const HandModel m = reference_model();
  std::mt19937 rng(12);
  const Case c = random_case(m, rng);
  HandData plus = m.make_data(), minus = m.make_data();
  const Mat3T<Dual> R_WH = c.X_WH.linear().cast<Dual>();
  const Vec3T<Dual> p_WH = c.X_WH.translation().cast<Dual>();
  std::vector<Dual> q(c.q.begin(), c.q.end()), p(3 * m.num_markers());
  std::vector<Mat3T<Dual>> R_WS(m.num_sensors());
  const double h = 1e-6;
  for (int k = 0; k < m.num_dofs(); ++k) {
    q[k].d = 1.0;
    marker_positions<Dual>(m, R_WH, p_WH, q.data(), nullptr, nullptr, p.data());
    sensor_orientations<Dual>(m, R_WH, q.data(), nullptr, R_WS.data());
    q[k].d = 0.0;
    std::vector<double> qp = c.q, qm = c.q;
    qp[k] += h;
    qm[k] -= h;
    m.forward_kinematics(c.X_WH, qp.data(), &plus);
    m.forward_kinematics(c.X_WH, qm.data(), &minus);
    for (int i = 0; i < m.num_markers(); ++i)
      for (int r = 0; r < 3; ++r)
        EXPECT_NEAR(p[3 * i + r].d, (plus.p_WM(r, i) - minus.p_WM(r, i)) / (2 * h), 1e-7)
            << m.dofs()[k].name << " marker " << m.markers()[i].name;
    for (int s = 0; s < m.num_sensors(); ++s) {
      const Eigen::Matrix3d fd =
          (plus.R_WS[s].toRotationMatrix() - minus.R_WS[s].toRotationMatrix()) / (2 * h);
      for (int r = 0; r < 3; ++r)
        for (int cc = 0; cc < 3; ++cc) EXPECT_NEAR(R_WS[s](r, cc).d, fd(r, cc), 1e-7);
    }
  }
}

TEST(Kinematics, BoneScalesMatchFingerShape) {
  // Scaling every index bone after the MCP by s == with_shape(finger_scale index = s).
  const HandModel m = reference_model();
  HandShape shape;
  shape.finger_scale["index"] = 1.15;
  const HandModel shaped = m.with_shape(shape);
  std::vector<double> scales(m.num_bones(), 1.0);
  for (const char* b : {"index2", "index3", "index_tip"}) scales[m.bone_index(b)] = 1.15;
  std::mt19937 rng(13);
  const Case c = random_case(m, rng);
  std::vector<double> a(3 * m.num_markers()), b(3 * m.num_markers());
  marker_positions<double>(m, c.X_WH.linear(), c.X_WH.translation(), c.q.data(), scales.data(),
                           nullptr, a.data());
  marker_positions<double>(shaped, c.X_WH.linear(), c.X_WH.translation(), c.q.data(), nullptr,
                           nullptr, b.data());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-12);
}

TEST(Kinematics, MarkerOffsetsReplaceTheModelOnes) {
  const HandModel m = reference_model();
  std::mt19937 rng(14);
  const Case c = random_case(m, rng);
  std::vector<double> offsets;
  for (const MarkerSpec& mk : m.markers()) offsets.insert(offsets.end(), mk.p_BM.data(), mk.p_BM.data() + 3);
  std::vector<double> base(3 * m.num_markers()), same(base.size()), moved(base.size());
  std::vector<Eigen::Matrix3d> R_WB(m.num_bones());
  const Eigen::Matrix3d R_WH = c.X_WH.linear();
  const Eigen::Vector3d p_WH = c.X_WH.translation();
  marker_positions<double>(m, R_WH, p_WH, c.q.data(), nullptr, nullptr, base.data());
  marker_positions<double>(m, R_WH, p_WH, c.q.data(), nullptr, offsets.data(), same.data());
  for (size_t i = 0; i < base.size(); ++i) EXPECT_NEAR(base[i], same[i], 1e-15);
  const int k = m.marker_index("LPAL");
  const Eigen::Vector3d delta(0.001, -0.002, 0.003);
  for (int r = 0; r < 3; ++r) offsets[3 * k + r] += delta[r];
  marker_positions<double>(m, R_WH, p_WH, c.q.data(), nullptr, offsets.data(), moved.data(),
                           R_WB.data());
  const Eigen::Vector3d expect = R_WB[m.markers()[k].bone] * delta;
  for (int i = 0; i < m.num_markers(); ++i)
    for (int r = 0; r < 3; ++r)
      EXPECT_NEAR(moved[3 * i + r] - base[3 * i + r], i == k ? expect[r] : 0.0, 1e-15);
}

TEST(Kinematics, MountCorrectionsRotateInTheSensorFrame) {
  const HandModel m = reference_model();
  std::mt19937 rng(15);
  const Case c = random_case(m, rng);
  std::vector<double> corr(3 * m.num_sensors());
  std::normal_distribution<double> n(0.0, 0.1);
  for (double& v : corr) v = n(rng);
  std::vector<Eigen::Matrix3d> plain(m.num_sensors()), fixed(m.num_sensors());
  sensor_orientations<double>(m, c.X_WH.linear(), c.q.data(), nullptr, plain.data());
  sensor_orientations<double>(m, c.X_WH.linear(), c.q.data(), corr.data(), fixed.data());
  for (int s = 0; s < m.num_sensors(); ++s) {
    const Eigen::Matrix3d C = core::exp_so3(Eigen::Vector3d(corr[3 * s], corr[3 * s + 1], corr[3 * s + 2]));
    EXPECT_LT((fixed[s] - plain[s] * C).norm(), 1e-12);
  }
}

TEST(Kinematics, RotvecToMatrixValuesAndDerivativeAtZero) {
  std::mt19937 rng(16);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int t = 0; t < 10; ++t) {
    const Eigen::Vector3d w(n(rng), n(rng), n(rng));
    EXPECT_LT((rotvec_to_matrix(w.data()) - core::exp_so3(w)).norm(), 1e-12);
  }
  // At w = 0 the derivative along axis a is the generator [e_a]x.
  for (int a = 0; a < 3; ++a) {
    Dual w[3] = {0.0, 0.0, 0.0};
    w[a].d = 1.0;
    const Mat3T<Dual> R = rotvec_to_matrix(w);
    Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(a);
    G << 0, -e.z(), e.y(), e.z(), 0, -e.x(), -e.y(), e.x(), 0;
    for (int r = 0; r < 3; ++r)
      for (int cc = 0; cc < 3; ++cc) {
        EXPECT_NEAR(R(r, cc).a, r == cc ? 1.0 : 0.0, 1e-15);
        EXPECT_NEAR(R(r, cc).d, G(r, cc), 1e-15);
      }
  }
}

TEST(Kinematics, FitsTheStackBound) {
  EXPECT_LE(reference_model().num_bones(), kMaxKinematicBones);
}

}  // namespace
}  // namespace fingertrack::hand
