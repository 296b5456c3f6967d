// Temporal offsets in object space (reference behaviour of Pavllo et al.'s runtime): keep
// predicted markers continuous when the set of visible markers changes.
#include <algorithm>
#include <cmath>
#include <limits>

#include "tracker_impl.h"

namespace fingertrack::runtime {
namespace {

Eigen::Vector3f to_object(const core::Alignment& X_WO, const float* p_W) {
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
  std::fill(blend.begin(), blend.end(), 0.0f);
  // The recurrent net starts afresh, as at the start of a training window.
  std::fill(state.begin(), state.end(), 0.0f);
  std::fill(last_seen_t.begin(), last_seen_t.end(), -std::numeric_limits<double>::infinity());
  std::fill(held_O.begin(), held_O.end(), 0.0f);
}

// Two offsets per marker, in object space:
//  - occlusion offset (`offsets`, hidden markers only): prediction + offset continues from
//    the marker's last *estimate* - its observation when it was visible last frame, its
//    previous estimate when it was already hidden. It is part of the estimate (est_W) that
//    the joint predictor and the next frame's offsets see.
//  - re-entry blend (`blend`): a reappearing marker's estimate is its observation at once;
//    its *reported* position starts where it was reported last frame (moved toward the
//    observation if needed so that the blend is no longer than the estimate's own jump) and
//    walks to the observation at the decay rate. The blend never feeds a network or another offset:
//    when the reference fed the reported positions back (into the joint predictor and into
//    the prediction that anchors the next occlusion offsets), a visible set that changes
//    every frame compounded a frame of lag at every change into centimetres of drift.
// When the set changes, "last frame through this frame's set" is the marker predictor run on
// last frame's estimates (observations where observed) with this frame's visibility, so
// that a change of set alone moves no hidden marker. For a recurrent net that re-run starts
// from the same state as this frame's step (the state after last frame), with the
// time-since-seen inputs last frame would have had with this frame's set (0 for visible
// markers, last frame's value for markers hidden in both, one frame for newly hidden ones);
// its state output is discarded. The two predictions then differ only by their inputs, as
// for the stateless net. (Re-running from the state before last frame's step would add the
// state's own frame-to-frame change to the offset; figures in commit d212150.)
void Tracker::Impl::apply_offsets(double dt, const core::Alignment& X_WO) {
  if (!opt.use_offsets || !have_prev) return;
  bool changed = false, any_occluded = false;
  for (int m = 0; m < M; ++m) {
    changed |= (vis[m] != 0) != (prev_vis[m] != 0);
    any_occluded |= vis[m] == 0;
  }
  if (changed) {
    core::Alignment X_WX;
    core::AlignStatus stx = core::AlignStatus::kTooFewPoints;
    if (any_occluded) {
      const float cap = b.marker_options.time_since_seen_cap_s;
      for (int m = 0; m < M; ++m)
        tss_x[m] = vis[m] ? 0.0f : prev_vis[m] ? std::min(float(dt), cap) : tss_prev[m];
      stx = predict_markers(prev_est_W.data(), vis.data(), true, x_obs_O.data(),
                            x_pred_O.data(), &X_WX, tss_x.data(), state.data(),
                            state_scratch.data());
    }
    for (int m = 0; m < M; ++m) {
      if (vis[m] && prev_vis[m]) continue;  // continuing marker: its blend keeps decaying
      Eigen::Map<Eigen::Vector3f> off(offsets.data() + 3 * m);
      const float* prev_est = prev_est_W.data() + 3 * m;
      if (vis[m]) {
        off.setZero();
        Eigen::Map<Eigen::Vector3f> bl(blend.data() + 3 * m);
        const Eigen::Map<const Eigen::Vector3f> obs(out_O.data() + 3 * m);
        bl = to_object(X_WO, prev_p_W.data() + 3 * m) - obs;
        // No longer than the estimate's own jump: a blend still running from an earlier
        // re-entry is carried through a short occlusion, and without this bound a marker that
        // reappears every other frame would add a frame of motion to it each time (the
        // reported position then trails a fast finger by centimetres, at the decay rate).
        const float jump = (to_object(X_WO, prev_est) - obs).norm();
        const float len = bl.norm();
        if (len > jump) bl *= jump / len;
        if (!bl.allFinite()) bl.setZero();
        continue;
      }
      // Occluded now (newly or still): continue from the last estimate. A blend still
      // running from an earlier re-entry is dropped (reentry_blend_while_hidden: kept, so the
      // reported position does not jump).
      if (!opt.reentry_blend_while_hidden) Eigen::Map<Eigen::Vector3f>(blend.data() + 3 * m).setZero();
      const float* ref = stx == core::AlignStatus::kOk ? x_pred_O.data() : pred_O.data();
      std::copy(ref + 3 * m, ref + 3 * m + 3, motion_ref_O.begin() + 3 * m);
      motion_max_m[m] = 0.0f;
      if (stx == core::AlignStatus::kOk) {
        off = to_object(X_WX, prev_est) -
              Eigen::Map<const Eigen::Vector3f>(x_pred_O.data() + 3 * m);
      } else {
        // Last frame cannot be re-aligned on this set: continuity against this frame's
        // prediction instead (exact when the hand did not move).
        off = to_object(X_WO, prev_est) - Eigen::Map<const Eigen::Vector3f>(pred_O.data() + 3 * m);
      }
      if (!off.allFinite()) off.setZero();
    }
  }
  const double step = opt.offset_decay_m_per_s * dt;
  const float fade = opt.hidden_offset_time_constant_s > 0.0
                         ? float(std::exp(-dt / opt.hidden_offset_time_constant_s))
                         : 1.0f;
  const float cap = float(opt.offset_cap_m);
  const double motion_scale = opt.hidden_offset_motion_scale_m;
  for (int m = 0; m < M; ++m) {
    float* o = offsets.data() + 3 * m;
    float* bl = blend.data() + 3 * m;
    if (opt.smooth_reentry)
      shrink(bl, step);
    else
      bl[0] = bl[1] = bl[2] = 0.0f;
    if (vis[m]) {
      o[0] = o[1] = o[2] = 0.0f;  // a visible marker's estimate is its observation
    } else {
      if (opt.decay_while_occluded) shrink(o, step);
      // Not in the frame the marker disappears: there the offset is exact continuity.
      if (!prev_vis[m]) {
        float f = fade;
        if (motion_scale > 0.0) {
          // How far the prediction has moved from the one the offset was based on; only a
          // new largest distance fades it (the net's frame-to-frame jitter then counts once,
          // not once per frame).
          const float d = (Eigen::Map<const Eigen::Vector3f>(pred_O.data() + 3 * m) -
                           Eigen::Map<const Eigen::Vector3f>(motion_ref_O.data() + 3 * m)).norm();
          if (std::isfinite(d) && d > motion_max_m[m]) {
            f *= float(std::exp(-double(d - motion_max_m[m]) / motion_scale));
            motion_max_m[m] = d;
          }
        }
        for (int k = 0; k < 3; ++k) o[k] *= f;
      }
    }
    for (float* v : {o, bl}) {
      Eigen::Map<Eigen::Vector3f> x(v);
      const float mag = x.norm();
      if (mag > cap) x *= cap / mag;
    }
    Eigen::Map<Eigen::Vector3f>(out_O.data() + 3 * m) += Eigen::Map<const Eigen::Vector3f>(o);
  }
}

}  // namespace fingertrack::runtime
