#include "fingertrack/core/rotation.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"

namespace fingertrack::core {

std::array<int, 3> euler_axes(EulerOrder order) {
  switch (order) {
    case EulerOrder::XYZ: return {0, 1, 2};
    case EulerOrder::XZY: return {0, 2, 1};
    case EulerOrder::YXZ: return {1, 0, 2};
    case EulerOrder::YZX: return {1, 2, 0};
    case EulerOrder::ZXY: return {2, 0, 1};
    case EulerOrder::ZYX: return {2, 1, 0};
  }
  FT_ASSERT(false, "unknown EulerOrder");
  return {0, 1, 2};
}

std::string to_string(EulerOrder order) {
  const auto ax = euler_axes(order);
  std::string s;
  for (int a : ax) s += char('X' + a);
  return s;
}

EulerOrder parse_euler_order(const std::string& text, const std::string& where) {
  std::string up = text;
  std::transform(up.begin(), up.end(), up.begin(), [](unsigned char c) { return std::toupper(c); });
  for (EulerOrder o : {EulerOrder::XYZ, EulerOrder::XZY, EulerOrder::YXZ, EulerOrder::YZX,
                       EulerOrder::ZXY, EulerOrder::ZYX}) {
    if (to_string(o) == up) return o;
  }
  throw InputError(where, "Euler order '" + text + "' is not one of XYZ, XZY, YXZ, YZX, ZXY, ZYX");
}

EulerOrder euler_order_from_axes(int a0, int a1, int a2) {
  for (EulerOrder o : {EulerOrder::XYZ, EulerOrder::XZY, EulerOrder::YXZ, EulerOrder::YZX,
                       EulerOrder::ZXY, EulerOrder::ZYX}) {
    const auto ax = euler_axes(o);
    if (ax[0] == a0 && ax[1] == a1 && ax[2] == a2) return o;
  }
  FT_ASSERT(false, "axes ", a0, a1, a2, " are not a permutation of 0, 1, 2");
  return EulerOrder::XYZ;
}

Eigen::Vector3d matrix_to_euler(const Eigen::Matrix3d& R, EulerOrder order) {
  // For R = Ri(a) Rj(b) Rk(c) with (i, j, k) distinct and s = +1 for cyclic orders
  // (XYZ, YZX, ZXY), -1 otherwise: R(i,k) = s sin b, and a, c follow from the
  // remaining entries of row i and column k.
  const auto ax = euler_axes(order);
  const int i = ax[0], j = ax[1], k = ax[2];
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const double sb = std::clamp(s * R(i, k), -1.0, 1.0);
  Eigen::Vector3d out;
  out[1] = std::asin(sb);
  if (std::abs(sb) < 1.0 - 1e-12) {
    out[0] = std::atan2(-s * R(j, k), R(k, k));
    out[2] = std::atan2(-s * R(i, j), R(i, i));
  } else {
    // Gimbal lock: only a0 +/- a2 is defined; put it all in a0.
    out[2] = 0.0;
    out[0] = std::atan2(s * R(k, j), R(j, j));
  }
  return out;
}

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& rotvec) {
  const double angle = rotvec.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rotvec / angle).toRotationMatrix();
}

Eigen::Vector3d log_so3(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double sin_half = v.norm();
  if (sin_half < 1e-12) return 2.0 * v;  // first order near identity
  const double angle = 2.0 * std::atan2(sin_half, q.w());
  return v * (angle / sin_half);
}

double wrap_angle(double a) {
  if (!std::isfinite(a)) return a;
  double r = std::remainder(a, 2.0 * kPi);  // in [-pi, pi]
  if (r <= -kPi) r += 2.0 * kPi;
  return r;
}

double rotation_angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const double d = std::abs(a.normalized().dot(b.normalized()));
  return 2.0 * std::acos(std::min(1.0, d));
}

}  // namespace fingertrack::core
