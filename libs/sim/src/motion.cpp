#include "fingertrack/sim/motion.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"
#include "fingertrack/sim/hand_axes.h"

namespace fingertrack::sim {

DofRoles dof_roles(const hand::HandModel& model, const MotionOptions& options) {
  DofRoles r;
  const auto& bones = model.bones();
  const std::vector<int> level = finger_levels(model);
  // Fingers across the palm by the lateral position of their first joint.
  hand::HandData rest = model.make_data();
  const std::vector<double> zeros(size_t(model.num_dofs()), 0.0);
  model.forward_kinematics(Eigen::Isometry3d::Identity(), zeros.data(), &rest);
  // Mean over the finger's joints: a thumb's base (CMC) may lie inside the index's line.
  std::map<std::string, std::pair<double, int>> lateral;
  for (size_t b = 0; b < bones.size(); ++b) {
    if (bones[b].finger.empty()) continue;
    auto& acc = lateral[bones[b].finger];
    acc.first += rest.X_WB[b].translation().dot(model.width_axis_H());
    ++acc.second;
  }
  std::vector<std::pair<double, std::string>> order;
  for (const auto& [f, x] : lateral) order.push_back({x.first / x.second, f});
  std::sort(order.begin(), order.end());
  std::map<std::string, int> index;
  for (const auto& [x, f] : order) {
    index[f] = int(r.fingers.size());
    r.fingers.push_back(f);
  }
  for (const hand::DofSpec& d : model.dofs()) {
    const hand::BoneSpec& bone = bones[size_t(d.bone)];
    r.level.push_back(level[size_t(d.bone)]);
    if (bone.finger.empty()) {
      r.role.push_back(DofRoles::kPalm);
      r.finger.push_back(-1);
      continue;
    }
    r.finger.push_back(index[bone.finger]);
    int flex = axis_from_name(options.flexion_axis), abd = axis_from_name(options.abduction_axis);
    const auto it = options.finger_axes.find(bone.finger);
    if (it != options.finger_axes.end()) {
      flex = axis_from_name(it->second.first);
      abd = axis_from_name(it->second.second);
    }
    r.role.push_back(d.axis == flex ? DofRoles::kFlexion
                     : d.axis == abd ? DofRoles::kAbduction
                                     : DofRoles::kOther);
  }
  return r;
}

Coupling draw_coupling(const MotionOptions& o, Rng& rng) {
  auto draw = [&rng](const Range& r) { return r.hi > r.lo ? rng.uniform(r.lo, r.hi) : r.lo; };
  Coupling c;
  c.dip_pip_ratio = draw(o.dip_pip_ratio);
  c.dip_noise_deg = draw(o.dip_noise_deg);
  c.neighbour_coupling = draw(o.neighbour_coupling);
  c.joint_independence = draw(o.joint_independence);
  c.independent_finger = draw(o.independent_finger);
  c.enslaving = draw(o.enslaving);
  c.hyperextension = draw(o.hyperextension);
  c.joint_lag_s = draw(o.joint_lag_s);
  return c;
}

MotionGenerator::MotionGenerator(const hand::HandModel& model, const MotionOptions& options,
                                 const GestureLibrary* gestures, double fps, uint64_t seed)
    : model_(model),
      options_(options),
      gestures_(gestures && !gestures->gestures.empty() ? gestures : nullptr),
      roles_(dof_roles(model, options)),
      dt_(1.0 / fps),
      rng_(seed),
      J_(model.num_dofs()) {
  // Its own stream: a fixed coupling leaves the motion stream exactly as it was.
  Rng coupling_rng(core::mix_seeds(seed, 0xC0C0u));
  coupling_ = draw_coupling(options, coupling_rng);
  finger_flexion_.assign(roles_.fingers.size(), {});
  for (int d = 0; d < J_; ++d) {
    const int f = roles_.finger[size_t(d)], l = roles_.level[size_t(d)];
    if (f < 0 || l < 1 || roles_.role[size_t(d)] != DofRoles::kFlexion) continue;
    std::vector<int>& v = finger_flexion_[size_t(f)];
    if (int(v.size()) <= l) v.resize(size_t(l + 1), -1);
    v[size_t(l)] = d;
  }
  {
    JointLimits limits = motion_limits(model, options);
    lower_ = std::move(limits.lower);
    upper_ = std::move(limits.upper);
  }
  from_.assign(size_t(J_), 0.0);
  to_.assign(size_t(J_), 0.0);
  current_.assign(size_t(J_), 0.0);
  delay_.assign(size_t(J_), 0.0);
  tremor_f_.resize(size_t(2 * J_));
  tremor_p_.resize(size_t(2 * J_));
  for (int k = 0; k < 2 * J_; ++k) {
    tremor_f_[size_t(k)] = options.tremor_hz * rng_.uniform(0.4, 1.6);
    tremor_p_[size_t(k)] = rng_.uniform(0.0, 2.0 * core::kPi);
  }
  if (gestures_)
    for (const Gesture& g : gestures_->gestures) gesture_total_weight_ += g.weight;
  clamp(current_.data());
  if (options.calibration_pose_s > 0.0) {
    // The held calibration pose as a first segment with nothing to travel.
    const double jitter = options.calibration_pose_jitter_deg * core::kRadPerDeg;
    for (int d = 0; d < J_; ++d) current_[size_t(d)] = jitter * rng_.normal();
    clamp(current_.data());
    from_ = to_ = current_;
    label_ = "calibration-pose";
    transition_ = 0.05;
    hold_ = std::max(0.0, options.calibration_pose_s - transition_ - 0.08);
    seg_t_ = 0.0;
  } else {
    start_segment();
  }
}

void MotionGenerator::random_pose(double* q) {
  const int F = int(roles_.fingers.size());
  std::vector<double>& curl = curl_;
  curl.assign(size_t(F), 0.0);
  const double g = rng_.uniform();
  const double rho = coupling_.neighbour_coupling;
  for (int f = 0; f < F; ++f) {
    const double u = rng_.uniform();
    curl[size_t(f)] = f == 0 ? rho * g + (1 - rho) * u : rho * curl[size_t(f - 1)] + (1 - rho) * u;
  }
  for (double& c : curl) c *= options_.random_curl_max;
  const double spread = rng_.uniform() * options_.random_spread;
  std::vector<double>& level2 = level2_;
  level2.assign(size_t(F), 0.0);
  for (int d = 0; d < J_; ++d) {
    const int f = roles_.finger[size_t(d)];
    const double lo = lower_[size_t(d)], hi = upper_[size_t(d)];
    double v = 0.0;
    switch (roles_.role[size_t(d)]) {
      case DofRoles::kPalm: v = 0.0; break;
      case DofRoles::kFlexion: {
        double c = curl[size_t(f)];
        // Joints of one finger do not always curl alike (MCP vs PIP).
        const double k = coupling_.joint_independence;
        if (k > 0.0) c = (1.0 - k) * c + k * options_.random_curl_max * rng_.uniform();
        // Slightly stretched fingers (below 0) now and then, when the hand is open.
        v = c > 0.08 ? c * hi * (1.0 + 0.15 * rng_.normal())
                     : rng_.uniform(coupling_.hyperextension * lo, 0.1 * hi);
        if (roles_.level[size_t(d)] == 2) level2[size_t(f)] = v;
        break;
      }
      case DofRoles::kAbduction:
        v = (1.0 - curl[size_t(f)]) * spread * rng_.uniform(lo, hi);
        break;
      case DofRoles::kOther: v = options_.random_twist * rng_.uniform(lo, hi); break;
    }
    q[d] = v;
  }
  // Distal joints follow the middle joint (tendon coupling of real fingers).
  for (int d = 0; d < J_; ++d) {
    if (roles_.role[size_t(d)] == DofRoles::kFlexion && roles_.level[size_t(d)] >= 3) {
      const int f = roles_.finger[size_t(d)];
      q[d] = coupling_.dip_pip_ratio * level2[size_t(f)] +
             coupling_.dip_noise_deg * core::kRadPerDeg * rng_.normal();
    }
  }
  clamp(q);
}

void MotionGenerator::start_segment() {
  from_ = current_;
  gesture_ = nullptr;
  if (gestures_ && rng_.uniform() < options_.gesture_fraction) {
    double pick = rng_.uniform() * gesture_total_weight_;
    for (const Gesture& g : gestures_->gestures) {
      gesture_ = &g;
      pick -= g.weight;
      if (pick < 0.0) break;
    }
  }
  if (gesture_) {
    label_ = gesture_->name;
    const double jitter = options_.gesture_jitter_deg * core::kRadPerDeg;
    gesture_->draw(rng_, &to_);
    for (int d = 0; d < J_; ++d) to_[size_t(d)] += jitter * rng_.normal();
    clamp(to_.data());
    hold_ = rng_.uniform(gesture_->hold_s.lo, gesture_->hold_s.hi);
  } else {
    label_ = "random";
    random_pose(to_.data());
    if (coupling_.independent_finger > 0.0 && rng_.bernoulli(coupling_.independent_finger)) {
      label_ = "random_finger";
      isolate_finger();
    }
    hold_ = rng_.uniform(options_.random_hold_s.lo, options_.random_hold_s.hi);
  }
  // Larger movements take longer (Fitts-like), within the configured range.
  double largest = 0.0;
  for (int d = 0; d < J_; ++d) largest = std::max(largest, std::abs(to_[size_t(d)] - from_[size_t(d)]));
  const double size = std::min(1.0, largest / (80.0 * core::kRadPerDeg));
  transition_ = options_.transition_s.lo +
                (options_.transition_s.hi - options_.transition_s.lo) *
                    std::clamp(0.3 * rng_.uniform() + 0.7 * size, 0.0, 1.0);
  // Fingers do not start in perfect synchrony.
  std::vector<double>& finger_delay = finger_delay_;
  finger_delay.assign(roles_.fingers.size(), 0.0);
  for (double& v : finger_delay) v = rng_.uniform(0.0, 0.08);
  for (int d = 0; d < J_; ++d) {
    const int f = roles_.finger[size_t(d)];
    delay_[size_t(d)] = f >= 0 ? finger_delay[size_t(f)] : 0.0;
  }
  // Within a finger, the distal joints lead or follow the first one (no draws when off, so
  // a scenario without it keeps its random stream).
  lag_total_ = 0.0;
  if (coupling_.joint_lag_s > 0.0) {
    lag_total_ = coupling_.joint_lag_s;
    for (double& v : finger_delay) v = rng_.uniform(-coupling_.joint_lag_s, coupling_.joint_lag_s);
    for (int d = 0; d < J_; ++d) {
      const int f = roles_.finger[size_t(d)];
      if (f < 0 || roles_.role[size_t(d)] != DofRoles::kFlexion) continue;
      const double lag = finger_delay[size_t(f)];
      delay_[size_t(d)] += roles_.level[size_t(d)] >= 2 ? std::max(0.0, lag) : std::max(0.0, -lag);
    }
  }
  seg_t_ = 0.0;
}

void MotionGenerator::isolate_finger() {
  const int F = int(roles_.fingers.size());
  if (F == 0) return;
  const int f = rng_.uniform_int(F);
  for (int d = 0; d < J_; ++d)
    if (roles_.finger[size_t(d)] != f) to_[size_t(d)] = from_[size_t(d)];
  // The thumb moves apart from the others (its own muscles); fingers drag their neighbours.
  const double e = coupling_.enslaving;
  if (e <= 0.0 || roles_.fingers[size_t(f)] == "thumb") return;
  const std::vector<int>& moved = finger_flexion_[size_t(f)];
  for (int g : {f - 1, f + 1}) {
    if (g < 0 || g >= F || roles_.fingers[size_t(g)] == "thumb") continue;
    const std::vector<int>& follow = finger_flexion_[size_t(g)];
    for (size_t l = 1; l < follow.size() && l < moved.size(); ++l) {
      const int d = follow[l], m = moved[l];
      if (d < 0 || m < 0) continue;
      to_[size_t(d)] = from_[size_t(d)] + e * (to_[size_t(m)] - from_[size_t(m)]);
    }
  }
  clamp(to_.data());
}

void MotionGenerator::clamp(double* q) const {
  for (int d = 0; d < J_; ++d) q[d] = std::clamp(q[d], lower_[size_t(d)], upper_[size_t(d)]);
}

void MotionGenerator::next(double* angles) {
  const double end_of_transition = transition_ + 0.08 + lag_total_;
  if (seg_t_ >= end_of_transition + hold_) start_segment();
  const double amp = 0.5 * options_.tremor_deg * core::kRadPerDeg;
  // Oscillating gestures (wiggle) fade in over 0.3 s of their hold.
  const double osc_env =
      gesture_ && !gesture_->oscillate_dofs.empty()
          ? min_jerk((seg_t_ - end_of_transition) / 0.3)
          : 0.0;
  for (int d = 0; d < J_; ++d) {
    const double s = min_jerk((seg_t_ - delay_[size_t(d)]) / transition_);
    current_[size_t(d)] = from_[size_t(d)] + s * (to_[size_t(d)] - from_[size_t(d)]);
  }
  if (osc_env > 0.0) {
    const double tt = seg_t_ - end_of_transition;
    for (int d : gesture_->oscillate_dofs)
      current_[size_t(d)] += osc_env * gesture_->amplitude_rad *
                             std::sin(2 * core::kPi * gesture_->frequency_hz * tt - gesture_->dof_phase[size_t(d)]);
  }
  for (int d = 0; d < J_; ++d) {
    const double tremor =
        amp * (std::sin(2 * core::kPi * tremor_f_[size_t(2 * d)] * t_ + tremor_p_[size_t(2 * d)]) +
               std::sin(2 * core::kPi * tremor_f_[size_t(2 * d + 1)] * t_ + tremor_p_[size_t(2 * d + 1)]));
    angles[d] = std::clamp(current_[size_t(d)] + tremor, lower_[size_t(d)], upper_[size_t(d)]);
  }
  // Keep the pose within limits for the next segment's start (no tremor in it).
  clamp(current_.data());
  seg_t_ += dt_;
  t_ += dt_;
}

}  // namespace fingertrack::sim
