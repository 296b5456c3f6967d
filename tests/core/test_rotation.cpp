// Rotations: Euler orders against Eigen's own AngleAxis products, gimbal lock, SO(3)
// exp/log, quaternion and pose storage.
#include <gmock/gmock.h>

#include <cmath>
#include <random>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"

namespace fingertrack::core {
namespace {

const EulerOrder kOrders[] = {EulerOrder::XYZ, EulerOrder::XZY, EulerOrder::YXZ,
                              EulerOrder::YZX, EulerOrder::ZXY, EulerOrder::ZYX};

Eigen::Vector3d unit_axis(int a) { return Eigen::Vector3d::Unit(a); }

double angle_between_matrices(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return log_so3(A.transpose() * B).norm();
}

// Reference: the same product built only from Eigen's AngleAxis.
Eigen::Matrix3d eigen_reference(const Eigen::Vector3d& ang, EulerOrder o) {
  const auto ax = euler_axes(o);
  return (Eigen::AngleAxisd(ang[0], unit_axis(ax[0])) * Eigen::AngleAxisd(ang[1], unit_axis(ax[1])) *
          Eigen::AngleAxisd(ang[2], unit_axis(ax[2])))
      .toRotationMatrix();
}

TEST(Euler, AxesNamesAndParsing) {
  for (EulerOrder o : kOrders) {
    const auto ax = euler_axes(o);
    EXPECT_EQ(euler_order_from_axes(ax[0], ax[1], ax[2]), o);
    EXPECT_EQ(parse_euler_order(to_string(o), "x"), o);
  }
  EXPECT_EQ(to_string(EulerOrder::ZXY), "ZXY");
  EXPECT_EQ(parse_euler_order("zxy", "f.bvh:3"), EulerOrder::ZXY);
  try {
    parse_euler_order("XXY", "f.bvh:3");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("f.bvh:3"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("'XXY'"));
  }
  EXPECT_THROW(euler_order_from_axes(0, 0, 1), InternalError);
}

TEST(Euler, MatrixMatchesEigenAndRoundTripsInAllOrders) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> outer(-kPi + 1e-6, kPi), mid(-kPi / 2 + 1e-3, kPi / 2 - 1e-3);
  for (EulerOrder o : kOrders) {
    for (int i = 0; i < 500; ++i) {
      const Eigen::Vector3d a(outer(rng), mid(rng), outer(rng));
      const Eigen::Matrix3d R = euler_to_matrix(a, o);
      ASSERT_TRUE(R.isApprox(eigen_reference(a, o), 1e-12)) << to_string(o);
      const Eigen::Vector3d b = matrix_to_euler(R, o);
      // Inside the principal ranges the angles themselves come back.
      EXPECT_NEAR((b - a).cwiseAbs().maxCoeff(), 0.0, 1e-9) << to_string(o) << " " << a.transpose();
    }
  }
}

TEST(Euler, AnyRotationRoundTripsAsAMatrix) {
  // Angles outside the principal ranges give other angles but the same rotation.
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> any(-3 * kPi, 3 * kPi);
  for (EulerOrder o : kOrders) {
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d a(any(rng), any(rng), any(rng));
      const Eigen::Matrix3d R = euler_to_matrix(a, o);
      const Eigen::Vector3d b = matrix_to_euler(R, o);
      EXPECT_LE(b[1], kPi / 2 + 1e-12);
      EXPECT_GE(b[1], -kPi / 2 - 1e-12);
      EXPECT_TRUE(euler_to_matrix(b, o).isApprox(R, 1e-9)) << to_string(o);
    }
  }
}

TEST(Euler, GimbalLockKeepsTheRotation) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> outer(-kPi, kPi);
  for (EulerOrder o : kOrders) {
    for (double mid : {kPi / 2, -kPi / 2}) {
      for (int i = 0; i < 50; ++i) {
        const Eigen::Vector3d a(outer(rng), mid, outer(rng));
        const Eigen::Matrix3d R = euler_to_matrix(a, o);
        const Eigen::Vector3d b = matrix_to_euler(R, o);
        EXPECT_NEAR(b[1], mid, 1e-6) << to_string(o);
        EXPECT_EQ(b[2], 0.0) << to_string(o);
        EXPECT_TRUE(euler_to_matrix(b, o).isApprox(R, 1e-9))
            << to_string(o) << " a " << a.transpose() << " b " << b.transpose();
      }
    }
  }
}

TEST(Euler, NearGimbalLockStaysAccurate) {
  // Within ~1e-6 rad of the lock the decomposition switches to the locked formula; the
  // rotation it returns stays within that distance.
  for (EulerOrder o : kOrders) {
    for (double off : {1e-3, 1e-5, 1e-7, 1e-9}) {
      const Eigen::Vector3d a(0.4, kPi / 2 - off, -1.1);
      const Eigen::Matrix3d R = euler_to_matrix(a, o);
      const Eigen::Matrix3d B = euler_to_matrix(matrix_to_euler(R, o), o);
      EXPECT_LT(angle_between_matrices(B, R), 2e-6) << to_string(o) << " off " << off;
    }
  }
}

TEST(Euler, TemplatedFloatVersionAgrees) {
  const float a[3] = {0.3f, -0.7f, 1.1f};
  const Eigen::Matrix3f Rf = euler_to_matrix(a, EulerOrder::YZX);
  const Eigen::Matrix3d Rd = euler_to_matrix(Eigen::Vector3d(0.3, -0.7, 1.1), EulerOrder::YZX);
  EXPECT_TRUE(Rf.cast<double>().isApprox(Rd, 1e-6));
}

TEST(So3, ExpMatchesAngleAxisAndLogInverts) {
  std::mt19937 rng(10);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> ang(0, kPi - 1e-6);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const double angle = ang(rng);
    const Eigen::Vector3d v = axis * angle;
    const Eigen::Matrix3d R = exp_so3(v);
    ASSERT_TRUE(R.isApprox(Eigen::AngleAxisd(angle, axis).toRotationMatrix(), 1e-12));
    EXPECT_NEAR((log_so3(R) - v).norm(), 0.0, 1e-9) << angle;
  }
}

TEST(So3, NearIdentityAndNearPi) {
  EXPECT_TRUE(exp_so3(Eigen::Vector3d::Zero()).isIdentity());
  EXPECT_EQ(log_so3(Eigen::Matrix3d::Identity()), Eigen::Vector3d::Zero());
  const Eigen::Vector3d tiny(1e-9, -2e-9, 3e-9);
  EXPECT_NEAR((log_so3(exp_so3(tiny)) - tiny).norm(), 0.0, 1e-15);
  // Near pi: the angle comes back as pi - eps, the axis up to sign at exactly pi.
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -2).normalized();
  for (double eps : {1e-3, 1e-6, 1e-9}) {
    const Eigen::Vector3d v = axis * (kPi - eps);
    const Eigen::Vector3d w = log_so3(exp_so3(v));
    EXPECT_NEAR(w.norm(), kPi - eps, 1e-7) << eps;
    EXPECT_TRUE(exp_so3(w).isApprox(exp_so3(v), 1e-9)) << eps;
  }
  const Eigen::Vector3d w = log_so3(exp_so3(axis * kPi));
  EXPECT_NEAR(w.norm(), kPi, 1e-7);
  EXPECT_NEAR(std::abs(w.normalized().dot(axis)), 1.0, 1e-7);
  EXPECT_LE(log_so3(exp_so3(axis * (kPi + 0.1))).norm(), kPi);  // wraps to the short way
}

TEST(So3, AngleBetweenQuaternions) {
  const Eigen::Quaterniond a(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond b(Eigen::AngleAxisd(0.9, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(rotation_angle_between(a, b), 0.7, 1e-12);
  // q and -q are the same rotation.
  Eigen::Quaterniond nb = b;
  nb.coeffs() = -nb.coeffs();
  EXPECT_NEAR(rotation_angle_between(a, nb), 0.7, 1e-12);
  EXPECT_NEAR(rotation_angle_between(a, a), 0.0, 1e-7);
  const Eigen::Quaterniond c(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()));
  EXPECT_NEAR(rotation_angle_between(Eigen::Quaterniond::Identity(), c), kPi, 1e-9);
}

TEST(QuaternionStorage, IsWxyz) {
  const Eigen::Quaterniond q(0.5, -0.5, 0.5, 0.5);  // Eigen's constructor is (w, x, y, z)
  float s[4];
  quat_to_wxyz(q, s);
  EXPECT_EQ(s[0], 0.5f);
  EXPECT_EQ(s[1], -0.5f);
  EXPECT_EQ(s[2], 0.5f);
  EXPECT_EQ(s[3], 0.5f);
  const Eigen::Quaterniond r = quat_from_wxyz(s);
  EXPECT_EQ(r.coeffs(), q.coeffs());
}

TEST(PoseStorage, RoundTripsWithCanonicalSign) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(2.5, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  X.translation() << 0.1, -0.2, 0.3;
  double a[7];
  pose_to_array7(X, a);
  EXPECT_DOUBLE_EQ(a[0], 0.1);
  EXPECT_DOUBLE_EQ(a[1], -0.2);
  EXPECT_DOUBLE_EQ(a[2], 0.3);
  EXPECT_GE(a[3], 0.0);  // w >= 0
  const Eigen::Isometry3d Y = pose_from_array7(a);
  EXPECT_TRUE(Y.isApprox(X, 1e-12));
  // A rotation whose quaternion has w < 0 as Eigen first computes it is flipped.
  X.linear() = Eigen::AngleAxisd(3.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  float f[7];
  pose_to_array7(X, f);
  EXPECT_GE(f[3], 0.0f);
  EXPECT_TRUE(pose_from_array7(f).isApprox(X, 1e-6));
  // Slightly unnormalized stored quaternions are normalized on load.
  const float g[7] = {0, 0, 0, 2, 0, 0, 0};
  EXPECT_TRUE(pose_from_array7(g).isApprox(Eigen::Isometry3d::Identity()));
}

TEST(WrapAngle, IntoMinusPiPi) {
  EXPECT_NEAR(wrap_angle(6.2), 6.2 - 2 * kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-0.5), -0.5, 1e-15);
  EXPECT_NEAR(wrap_angle(kPi), kPi, 1e-12);
  EXPECT_EQ(wrap_angle(-kPi), kPi);  // (-pi, pi]
  EXPECT_NEAR(wrap_angle(-3 * kPi - 0.25), kPi - 0.25, 1e-12);
  EXPECT_TRUE(std::isnan(wrap_angle(std::nan(""))));
}

}  // namespace
}  // namespace fingertrack::core
