#include "fingertrack/sim/inertial.h"

#include <cmath>

#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"

namespace fingertrack::sim {
namespace {

Eigen::Quaterniond random_rotation(Rng& rng, double std_rad) {
  const Eigen::Vector3d v(rng.normal(), rng.normal(), rng.normal());
  return Eigen::Quaterniond(core::exp_so3(std_rad * v));
}

}  // namespace

InertialModel::InertialModel(const hand::HandModel& glove, const ImuOptions& options, double fps,
                             double subject_mount_deg, Rng& subject_rng, Rng& session_rng)
    : options_(options), dt_(1.0 / fps) {
  const int S = glove.num_sensors();
  mount_.resize(size_t(S));
  bias_.resize(size_t(S));
  drift_.assign(size_t(S), 0.0);
  dist_gain_.assign(size_t(S), 1.0);
  for (int s = 0; s < S; ++s) {
    const Eigen::Quaterniond fit = random_rotation(subject_rng, subject_mount_deg * core::kRadPerDeg);
    const Eigen::Quaterniond don = random_rotation(session_rng, options.misalignment_deg * core::kRadPerDeg);
    mount_[size_t(s)] = (fit * don).normalized();
    bias_[size_t(s)] = session_rng.normal() * options.drift_deg_per_min * core::kRadPerDeg / 60.0;
    // A disturbance (a metal object, a monitor) reaches the sensors unevenly.
    dist_gain_[size_t(s)] = session_rng.uniform(0.6, 1.0);
  }
  offset_ = options.heading_offset_deg * core::kRadPerDeg;
}

double InertialModel::heading_rad(int s) const {
  return offset_ + drift_[size_t(s)] + dist_gain_[size_t(s)] * disturbance_;
}

void InertialModel::step_disturbance(Rng& rng) {
  const ImuOptions& o = options_;
  if (!dist_active_) {
    disturbance_ = 0.0;
    if (o.disturbance_per_min > 0.0 && rng.bernoulli(o.disturbance_per_min / 60.0 * dt_)) {
      dist_active_ = true;
      dist_t_ = 0.0;
      dist_amp_ = rng.uniform(o.disturbance_deg.lo, o.disturbance_deg.hi) * core::kRadPerDeg *
                  (rng.bernoulli(0.5) ? 1.0 : -1.0);
      dist_rise_ = rng.uniform(o.disturbance_rise_s.lo, o.disturbance_rise_s.hi);
      dist_hold_ = rng.uniform(o.disturbance_hold_s.lo, o.disturbance_hold_s.hi);
      dist_recover_ = rng.uniform(o.disturbance_recover_s.lo, o.disturbance_recover_s.hi);
    }
    return;
  }
  dist_t_ += dt_;
  const double t = dist_t_;
  if (t < dist_rise_) {
    disturbance_ = dist_amp_ * min_jerk(t / dist_rise_);
  } else if (t < dist_rise_ + dist_hold_) {
    disturbance_ = dist_amp_;
  } else if (t < dist_rise_ + dist_hold_ + dist_recover_) {
    disturbance_ = dist_amp_ * (1.0 - min_jerk((t - dist_rise_ - dist_hold_) / dist_recover_));
  } else {
    disturbance_ = 0.0;
    dist_active_ = false;
  }
}

void InertialModel::observe(const hand::HandData& glove_data, Rng& rng, float* q_out) {
  step_disturbance(rng);
  // Random walk of the bias: deg/min per sqrt(minute) -> rad/s per sqrt(s).
  const double walk = options_.drift_walk_deg_per_min * core::kRadPerDeg / 60.0 / std::sqrt(60.0);
  const double noise = options_.noise_deg * core::kRadPerDeg;
  const double walk_step = walk * std::sqrt(dt_);
  for (int s = 0; s < num_sensors(); ++s) {
    const size_t k = size_t(s);
    if (walk_step > 0.0) bias_[k] += walk_step * rng.normal();
    drift_[k] += bias_[k] * dt_;
    const Eigen::Quaterniond heading(Eigen::AngleAxisd(heading_rad(s), Eigen::Vector3d::UnitZ()));
    Eigen::Quaterniond q = heading * glove_data.R_WS[k] * mount_[k];
    if (noise > 0.0) q = q * random_rotation(rng, noise);
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    core::quat_to_wxyz(q, q_out + 4 * s);
  }
}

}  // namespace fingertrack::sim
