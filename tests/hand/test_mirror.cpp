// mirror_hand_model: the other hand. Mirroring twice gives the model back; the mirrored
// model's forward kinematics is the mirror image of the original's for every pose; the
// shipped left-hand model is the mirror of the shipped reference model.
#include "fingertrack/hand/mirror.h"

#include <gtest/gtest.h>

#include <random>

#include "fingertrack/core/error.h"
#include "fingertrack/hand/hand_model.h"
#include "test_support.h"

namespace fingertrack::hand {
namespace {

using testing::config_path;

void expect_same_model(const HandModel& a, const HandModel& b) {
  EXPECT_EQ(a.name(), b.name());
  EXPECT_EQ(a.hand_side(), b.hand_side());
  ASSERT_EQ(a.num_bones(), b.num_bones());
  ASSERT_EQ(a.num_dofs(), b.num_dofs());
  ASSERT_EQ(a.num_markers(), b.num_markers());
  ASSERT_EQ(a.num_sensors(), b.num_sensors());
  EXPECT_LT((a.length_axis_H() - b.length_axis_H()).norm(), 1e-12);
  EXPECT_LT((a.width_axis_H() - b.width_axis_H()).norm(), 1e-12);
  for (int i = 0; i < a.num_bones(); ++i) {
    const BoneSpec &x = a.bones()[size_t(i)], &y = b.bones()[size_t(i)];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.finger, y.finger);
    EXPECT_LT((x.offset_P - y.offset_P).norm(), 1e-10) << x.name;
    EXPECT_LT(x.R_PB_rest.angularDistance(y.R_PB_rest), 1e-9) << x.name;
    EXPECT_NEAR(x.radius, y.radius, 1e-12);
  }
  for (int j = 0; j < a.num_dofs(); ++j) {
    const DofSpec &x = a.dofs()[size_t(j)], &y = b.dofs()[size_t(j)];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.axis, y.axis);
    EXPECT_NEAR(x.lower, y.lower, 1e-10) << x.name;
    EXPECT_NEAR(x.upper, y.upper, 1e-10) << x.name;
  }
  for (int i = 0; i < a.num_markers(); ++i) {
    EXPECT_EQ(a.markers()[size_t(i)].name, b.markers()[size_t(i)].name);
    EXPECT_EQ(a.markers()[size_t(i)].alignment, b.markers()[size_t(i)].alignment);
    EXPECT_LT((a.markers()[size_t(i)].p_BM - b.markers()[size_t(i)].p_BM).norm(), 1e-10);
  }
  for (int i = 0; i < a.num_sensors(); ++i)
    EXPECT_LT(a.sensors()[size_t(i)].R_BS.angularDistance(b.sensors()[size_t(i)].R_BS), 1e-9);
}

TEST(MirrorHandModel, MirroringTwiceGivesTheModelBack) {
  for (const char* name : {"hand/pavllo2018.toml", "hand/qualisys-glove13.toml"}) {
    SCOPED_TRACE(name);
    const HandModel m = HandModel::load(config_path(name));
    const MirroredModel once = mirror_hand_model(m);
    EXPECT_NE(once.model.hand_side(), m.hand_side());
    EXPECT_EQ(once.model.name(), m.name() + "-" + once.model.hand_side());
    const MirroredModel twice = mirror_hand_model(once.model);
    expect_same_model(twice.model, m);
    EXPECT_EQ(twice.dof_sign, once.dof_sign);
  }
}

TEST(MirrorHandModel, ForwardKinematicsIsTheMirrorImageForRandomPoses) {
  const HandModel m = HandModel::load(config_path("hand/pavllo2018.toml"));
  const MirroredModel mm = mirror_hand_model(m);
  const HandModel& r = mm.model;
  const Eigen::Matrix3d& S = mm.S_H;
  EXPECT_NEAR(S.determinant(), -1.0, 1e-12);
  // Finger and thumb flexion keep their sign ("positive toward the palm"); abduction and
  // twist change it, and so do their limits.
  EXPECT_EQ(mm.dof_sign[size_t(m.dof_index("index2.y"))], 1.0);
  EXPECT_EQ(mm.dof_sign[size_t(m.dof_index("index1.y"))], 1.0);
  EXPECT_EQ(mm.dof_sign[size_t(m.dof_index("thumb3.x"))], 1.0);
  EXPECT_EQ(mm.dof_sign[size_t(m.dof_index("index1.x"))], -1.0);
  EXPECT_EQ(mm.dof_sign[size_t(m.dof_index("index1.z"))], -1.0);
  const int cmc_y = m.dof_index("thumb1.y");  // abduction -30..40: asymmetric
  EXPECT_NEAR(r.dofs()[size_t(cmc_y)].lower, -m.dofs()[size_t(cmc_y)].upper, 1e-10);
  EXPECT_NEAR(r.dofs()[size_t(cmc_y)].upper, -m.dofs()[size_t(cmc_y)].lower, 1e-10);

  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  HandData a = m.make_data(), b = r.make_data();
  std::vector<double> q(size_t(m.num_dofs())), qm(q.size());
  for (int pose = 0; pose < 50; ++pose) {
    for (int j = 0; j < m.num_dofs(); ++j) {
      const DofSpec& d = m.dofs()[size_t(j)];
      q[size_t(j)] = d.lower + u(rng) * (d.upper - d.lower);
      qm[size_t(j)] = mm.dof_sign[size_t(j)] * q[size_t(j)];
      ASSERT_GE(qm[size_t(j)], r.dofs()[size_t(j)].lower - 1e-12);  // within the mirrored limits
      ASSERT_LE(qm[size_t(j)], r.dofs()[size_t(j)].upper + 1e-12);
    }
    // Any root pose: the mirror of X_WH is S X_WH S.
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(u(rng) * 3.0, Eigen::Vector3d(u(rng), u(rng), 1.0).normalized()).toRotationMatrix();
    X.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    Eigen::Isometry3d Xm = Eigen::Isometry3d::Identity();
    Xm.linear() = S * X.linear() * S;
    Xm.translation() = S * X.translation();
    // World mirror about the same plane through the world origin: p' = S p.
    m.forward_kinematics(X, q.data(), &a);
    r.forward_kinematics(Xm, qm.data(), &b);
    for (int k = 0; k < m.num_bones(); ++k) {
      EXPECT_LT((b.X_WB[size_t(k)].translation() - S * a.X_WB[size_t(k)].translation()).norm(), 1e-9)
          << m.bones()[size_t(k)].name;
      Eigen::Matrix3d T = S;
      if (mm.reflected_axis[size_t(k)] >= 0) {
        T = Eigen::Matrix3d::Identity();
        T(mm.reflected_axis[size_t(k)], mm.reflected_axis[size_t(k)]) = -1.0;
      }
      const Eigen::Matrix3d expect = S * a.X_WB[size_t(k)].linear() * T;
      EXPECT_LT((b.X_WB[size_t(k)].linear() - expect).norm(), 1e-9) << m.bones()[size_t(k)].name;
    }
    EXPECT_LT((b.p_WM - S * a.p_WM).cwiseAbs().maxCoeff(), 1e-9);
    for (int s = 0; s < m.num_sensors(); ++s) {
      const int k = m.sensors()[size_t(s)].bone;
      Eigen::Matrix3d T = S;
      if (mm.reflected_axis[size_t(k)] >= 0) {
        T = Eigen::Matrix3d::Identity();
        T(mm.reflected_axis[size_t(k)], mm.reflected_axis[size_t(k)]) = -1.0;
      }
      const Eigen::Matrix3d expect = S * a.R_WS[size_t(s)].toRotationMatrix() * T;
      EXPECT_LT((b.R_WS[size_t(s)].toRotationMatrix() - expect).norm(), 1e-9) << m.sensors()[size_t(s)].name;
    }
  }
}

TEST(MirrorHandModel, TheShippedLeftHandIsTheMirrorOfTheReferenceModel) {
  const HandModel ref = HandModel::load(config_path("hand/pavllo2018.toml"));
  const HandModel left = HandModel::load(config_path("hand/pavllo2018-left.toml"));
  EXPECT_EQ(ref.hand_side(), "right");
  EXPECT_EQ(left.hand_side(), "left");
  expect_same_model(left, mirror_hand_model(ref).model);
  EXPECT_EQ(left.marker_names(), ref.marker_names());
  EXPECT_EQ(left.joint_names(), ref.joint_names());
}

TEST(MirrorHandModel, NamesAndBadOptions) {
  const HandModel m = HandModel::load(config_path("hand/qualisys-glove13.toml"));
  MirrorOptions o;
  o.name = "my-left";
  EXPECT_EQ(mirror_hand_model(m, o).model.name(), "my-left");
  o.name = "bad\"name";
  EXPECT_THROW(mirror_hand_model(m, o), core::InputError);
  // A name ending in the old side loses it.
  const MirroredModel a = mirror_hand_model(m);  // qualisys-glove13 (right) -> qualisys-glove13-left
  const MirroredModel b = mirror_hand_model(a.model);
  EXPECT_EQ(b.model.name(), "qualisys-glove13");
  EXPECT_NE(a.to_text().find("index1.x"), std::string::npos) << a.to_text();
}

}  // namespace
}  // namespace fingertrack::hand
