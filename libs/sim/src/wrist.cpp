#include "fingertrack/sim/wrist.h"

#include <cmath>

#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"

namespace fingertrack::sim {

Eigen::Matrix3d hand_orientation(const HandAxes& axes, double yaw_deg, double pitch_deg,
                                 double roll_deg) {
  // R_WA maps the anatomical frame (x fingers, z dorsal) to the world; at zero angles the
  // fingers point along +x with the back of the hand up. Positive roll lifts the thumb.
  const Eigen::Matrix3d R_WA =
      core::axis_rotation(2, yaw_deg * core::kRadPerDeg) * core::axis_rotation(1, -pitch_deg * core::kRadPerDeg) *
      core::axis_rotation(0, axes.thumb_side * roll_deg * core::kRadPerDeg);
  return R_WA * axes.R_HA().transpose();
}

WristTrajectory::WristTrajectory(const WristOptions& options, const HandAxes& axes,
                                 uint64_t seed)
    : options_(options), axes_(axes), rng_(seed) {
  for (int i = 0; i < 12; ++i) {
    freq_[i] = rng_.uniform(0.08, 0.45);
    phase_[i] = rng_.uniform(0.0, 2.0 * core::kPi);
  }
  new_waypoint();
  p0_ = p1_;
  q0_ = q1_;
  new_waypoint();
}

void WristTrajectory::new_waypoint() {
  const WristOptions& o = options_;
  Eigen::Vector3d p;
  for (int k = 0; k < 3; ++k)
    p[k] = o.volume_center[k] + rng_.uniform(-0.5, 0.5) * o.volume_size[k];
  const double yaw = rng_.uniform(o.yaw_deg.lo, o.yaw_deg.hi);
  const double pitch = rng_.uniform(o.pitch_deg.lo, o.pitch_deg.hi);
  const double roll = rng_.uniform(o.roll_deg.lo, o.roll_deg.hi);
  p0_ = p1_;
  q0_ = q1_;
  p1_ = p;
  q1_ = Eigen::Quaterniond(hand_orientation(axes_, yaw, pitch, roll));
  if (q0_.dot(q1_) < 0) q1_.coeffs() = -q1_.coeffs();
  seg_t_ = 0.0;
  seg_len_ = rng_.uniform(o.waypoint_interval_s.lo, o.waypoint_interval_s.hi);
}

Eigen::Isometry3d WristTrajectory::next(double dt) {
  if (started_) {
    t_ += dt;
    seg_t_ += dt;
    while (seg_t_ >= seg_len_) {
      const double carry = seg_t_ - seg_len_;
      new_waypoint();
      seg_t_ = carry;
    }
  }
  started_ = true;
  const double s = min_jerk(seg_t_ / seg_len_);
  Eigen::Vector3d p = p0_ + s * (p1_ - p0_);
  Eigen::Quaterniond q = q0_.slerp(s, q1_);
  const double amp_p = 0.5 * options_.wobble_mm / core::kMmPerM;
  const double amp_r = 0.5 * options_.wobble_deg * core::kRadPerDeg;
  Eigen::Vector3d w;
  for (int k = 0; k < 3; ++k) {
    p[k] += amp_p * (std::sin(2 * core::kPi * freq_[k] * t_ + phase_[k]) +
                     std::sin(2 * core::kPi * freq_[k + 3] * t_ + phase_[k + 3]));
    w[k] = amp_r * (std::sin(2 * core::kPi * freq_[k + 6] * t_ + phase_[k + 6]) +
                    std::sin(2 * core::kPi * freq_[k + 9] * t_ + phase_[k + 9]));
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = core::exp_so3(w) * q.normalized().toRotationMatrix();
  X.translation() = p;
  return X;
}

}  // namespace fingertrack::sim
