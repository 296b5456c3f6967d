#pragma once
// Rotations: quaternions stored (w, x, y, z), Euler angles in the six Tait-Bryan orders as
// BVH writes them, axis-angle and the SO(3) log/exp maps. Templated where Ceres autodiff
// needs them (scalar T may be a ceres::Jet).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <string>

namespace fingertrack::core {

// Order of the three rotation axes. EulerOrder::ZXY means R = Rz(a0) * Rx(a1) * Ry(a2),
// which is what the BVH channel list "Zrotation Xrotation Yrotation" means.
enum class EulerOrder { XYZ, XZY, YXZ, YZX, ZXY, ZYX };

// Axis indices (0 = x, 1 = y, 2 = z) of an order, first to last.
std::array<int, 3> euler_axes(EulerOrder order);
// "XYZ" etc.; parse throws InputError(where, ...) for anything else (case-insensitive).
std::string to_string(EulerOrder order);
EulerOrder parse_euler_order(const std::string& text, const std::string& where);
// The order whose axes are {a0, a1, a2}; the axes must be a permutation of 0, 1, 2.
EulerOrder euler_order_from_axes(int a0, int a1, int a2);

// Rotation by `angle` (radians) about coordinate axis `axis` (0, 1, 2).
template <typename T>
Eigen::Matrix<T, 3, 3> axis_rotation(int axis, const T& angle) {
  using std::cos;
  using std::sin;
  const T c = cos(angle), s = sin(angle);
  const T one(1), zero(0);
  Eigen::Matrix<T, 3, 3> R;
  switch (axis) {
    case 0: R << one, zero, zero, zero, c, -s, zero, s, c; break;
    case 1: R << c, zero, s, zero, one, zero, -s, zero, c; break;
    default: R << c, -s, zero, s, c, zero, zero, zero, one; break;
  }
  return R;
}

// R = R_{axes[0]}(angles[0]) * R_{axes[1]}(angles[1]) * R_{axes[2]}(angles[2]).
template <typename T>
Eigen::Matrix<T, 3, 3> euler_to_matrix(const T* angles, EulerOrder order) {
  const std::array<int, 3> ax = euler_axes(order);
  return axis_rotation(ax[0], angles[0]) * axis_rotation(ax[1], angles[1]) *
         axis_rotation(ax[2], angles[2]);
}
inline Eigen::Matrix3d euler_to_matrix(const Eigen::Vector3d& angles, EulerOrder order) {
  return euler_to_matrix(angles.data(), order);
}

// Inverse of euler_to_matrix: angles[0], angles[2] in (-pi, pi], angles[1] in [-pi/2, pi/2].
// At gimbal lock (|angles[1]| = pi/2) angles[2] is set to 0.
Eigen::Vector3d matrix_to_euler(const Eigen::Matrix3d& R, EulerOrder order);

// SO(3) exponential and logarithm: rotation vector (axis * angle, |angle| <= pi) <-> matrix.
Eigen::Matrix3d exp_so3(const Eigen::Vector3d& rotvec);
Eigen::Vector3d log_so3(const Eigen::Matrix3d& R);
// Angle (a difference of joint angles, radians) wrapped to (-pi, pi]; non-finite stays.
double wrap_angle(double a);
// Geodesic angle between two rotations, radians in [0, pi].
double rotation_angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// Storage helpers for the (w, x, y, z) convention of the files.
template <typename S>
Eigen::Quaterniond quat_from_wxyz(const S* wxyz) {
  return Eigen::Quaterniond(double(wxyz[0]), double(wxyz[1]), double(wxyz[2]), double(wxyz[3]));
}
template <typename S>
void quat_to_wxyz(const Eigen::Quaterniond& q, S* wxyz) {
  wxyz[0] = S(q.w());
  wxyz[1] = S(q.x());
  wxyz[2] = S(q.y());
  wxyz[3] = S(q.z());
}

// A pose stored as 7 numbers: position (x, y, z) then quaternion (w, x, y, z).
template <typename S>
Eigen::Isometry3d pose_from_array7(const S* a) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = quat_from_wxyz(a + 3).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(double(a[0]), double(a[1]), double(a[2]));
  return X;
}
template <typename S>
void pose_to_array7(const Eigen::Isometry3d& X, S* a) {
  for (int i = 0; i < 3; ++i) a[i] = S(X.translation()[i]);
  Eigen::Quaterniond q(X.rotation());
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // one canonical sign per rotation
  quat_to_wxyz(q, a + 3);
}

}  // namespace fingertrack::core
