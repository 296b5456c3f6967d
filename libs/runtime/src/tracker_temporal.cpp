// Temporal offsets in object space (reference behaviour of Pavllo et al.'s runtime): keep
// predicted markers continuous when the set of visible markers changes.
#include <algorithm>
#include <cmath>

#include "tracker_impl.h"

namespace fingertrack {
namespace {

Eigen::Vector3f to_object(const Alignment& X_WO, const float* p_W) {
  const Eigen::Vector3d p(p_W[0], p_W[1], p_W[2]);
  return (X_WO.R.transpose() * (p - X_WO.t)).cast<float>();
}

void shrink(float* off, double by) {
  Eigen::Map<Eigen::Vector3f> o(off);
  const float mag = o.norm();
  if (!(mag > 0.0f)) return;
  const float to = std::max(0.0f, mag - float(by));
  if (to == 0.0f)
    o.setZero();
  else
    o *= to / mag;
}

}  // namespace

void Tracker::Impl::reset_temporal() {
  have_prev = false;
  std::fill(offsets.begin(), offsets.end(), 0.0f);
}

void Tracker::Impl::apply_offsets(double dt, const Alignment& X_WO) {
  if (!opt.use_offsets || !have_prev) return;
  bool changed = false, any_occluded = false;
  for (int m = 0; m < M; ++m) {
    changed |= (vis[m] != 0) != (prev_vis[m] != 0);
    any_occluded |= vis[m] == 0;
  }
  if (changed) {
    // The previous frame seen through this frame's visible set: where would the predictor
    // have put the now-occluded markers last frame? Their offset is the difference to where
    // they actually were, so they continue from there.
    Alignment X_WX;
    AlignStatus stx = AlignStatus::kTooFewPoints;
    if (any_occluded)
      stx = predict_markers(prev_p_W.data(), vis.data(), true, x_obs_O.data(), x_pred_O.data(),
                            &X_WX);
    for (int m = 0; m < M; ++m) {
      if (vis[m] && prev_vis[m]) continue;  // continuing marker: its offset keeps decaying
      Eigen::Map<Eigen::Vector3f> off(offsets.data() + 3 * m);
      const float* prev = prev_p_W.data() + 3 * m;
      if (vis[m]) {
        // Re-entry: start from where it was shown last frame, then blend to the observation.
        off = to_object(X_WO, prev) - Eigen::Map<const Eigen::Vector3f>(out_O.data() + 3 * m);
      } else if (stx == AlignStatus::kOk) {
        off = to_object(X_WX, prev) - Eigen::Map<const Eigen::Vector3f>(x_pred_O.data() + 3 * m);
      } else {
        // Last frame cannot be re-aligned on this set: continuity against this frame's
        // prediction instead (exact when the hand did not move).
        off = to_object(X_WO, prev) - Eigen::Map<const Eigen::Vector3f>(pred_O.data() + 3 * m);
      }
      if (!off.allFinite()) off.setZero();
    }
  }
  const double step = opt.offset_decay_m_per_s * dt;
  const float cap = float(opt.offset_cap_m);
  for (int m = 0; m < M; ++m) {
    float* o = offsets.data() + 3 * m;
    if (vis[m]) {
      if (opt.smooth_reentry)
        shrink(o, step);
      else
        o[0] = o[1] = o[2] = 0.0f;
    } else if (opt.decay_while_occluded) {
      shrink(o, step);
    }
    Eigen::Map<Eigen::Vector3f> off(o);
    const float mag = off.norm();
    if (mag > cap) off *= cap / mag;
    Eigen::Map<Eigen::Vector3f>(out_O.data() + 3 * m) += off;
  }
}

}  // namespace fingertrack
