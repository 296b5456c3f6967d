// Outlier gate: visible markers that cannot belong to the hand are treated as occluded, and
// filled markers are kept where the hand can put them (TrackerOptions::reject_outliers).
#include <algorithm>
#include <cmath>
#include <limits>

#include "fingertrack/runtime/object_space.h"
#include "tracker_impl.h"

namespace fingertrack::runtime {
namespace {

// Rigid fit of the template columns `idx[0..n)` (skipping `skip`) to the world points.
core::AlignStatus fit_subset(const Eigen::Matrix3Xf& template_H, const float* p_W, const int* idx,
                       int n, int skip, core::AlignCache* cache, core::Alignment* X) {
  double src[3 * kMaxObjectSpaceMarkers], dst[3 * kMaxObjectSpaceMarkers];
  int k = 0;
  for (int i = 0; i < n; ++i) {
    if (i == skip) continue;
    for (int c = 0; c < 3; ++c) {
      src[3 * k + c] = template_H(c, idx[i]);
      dst[3 * k + c] = p_W[3 * idx[i] + c];
    }
    ++k;
  }
  return cache->align(src, dst, nullptr, k, object_space_align_options(), X);
}

// Largest change, from the template to the observation, of a distance between two of the
// markers idx[0..n) (skipping `skip`). The alignment markers are rigid: their distances are
// the invariant of the fit (a rigid fit of 3 points hides a displacement along the normal of
// their plane only to the extent that it leaves the distances unchanged).
float rigid_misfit(const std::vector<float>& rigid_d, int M, const float* p_W, const int* idx, int n,
                   int skip) {
  float worst = 0.0f;
  for (int i = 0; i < n; ++i) {
    if (i == skip) continue;
    const Eigen::Map<const Eigen::Vector3f> pi(p_W + 3 * idx[i]);
    for (int j = i + 1; j < n; ++j) {
      if (j == skip) continue;
      const Eigen::Map<const Eigen::Vector3f> pj(p_W + 3 * idx[j]);
      const float d0 = rigid_d[size_t(idx[i]) * size_t(M) + size_t(idx[j])];
      worst = std::max(worst, std::abs((pi - pj).norm() - d0));
    }
  }
  return worst;
}

}  // namespace

// The reach of a marker on bone b: its chain's first joint below the root (fixed in the
// hand frame: the root has no angles) is the centre, the lengths of the bones from there to
// b plus the marker's standoff from b's joint the radius, whatever the angles. Markers on
// the root are rigid (radius 0). The hand model's frame H is mapped to the template's frame
// by a rigid fit of the rest-pose markers (they are the same frame for the toolkit's own
// models; a converted model may differ).
void Tracker::Impl::init_gate() {
  rigid_run_d.assign(size_t(M) * size_t(M), 0.0f);
  rigid_run_vis.assign(M, 0);
  reset_gate();
  reach_center.assign(M, Eigen::Vector3f::Zero());
  reach_radius.assign(M, -1.0f);
  is_alignment.assign(M, 0);
  for (int a : b.alignment_markers) is_alignment[a] = 1;
  if (!hand) return;
  const Eigen::Matrix3Xd rest_H = hand->rest_markers_H();
  std::vector<int> hm(M, -1);
  std::vector<double> src, dst;
  for (int m = 0; m < M; ++m) {
    hm[m] = hand->marker_index(b.marker_names[m]);
    if (hm[m] < 0) continue;
    for (int k = 0; k < 3; ++k) {
      src.push_back(rest_H(k, hm[m]));
      dst.push_back(b.template_H(k, m));
    }
  }
  core::Alignment X_OH;
  if (core::align_points(src.data(), dst.data(), nullptr, int(src.size() / 3), core::AlignOptions{}, &X_OH) !=
      core::AlignStatus::kOk)
    return;
  const auto& bones = hand->bones();
  for (int m = 0; m < M; ++m) {
    if (hm[m] < 0) continue;
    const hand::MarkerSpec& ms = hand->markers()[hm[m]];
    Eigen::Vector3d center_H = rest_H.col(hm[m]);
    double radius = 0.0;
    int bone = ms.bone;
    if (bones[bone].parent >= 0) {
      radius = ms.p_BM.norm();
      while (bones[bones[bone].parent].parent >= 0) {
        radius += bones[bone].offset_P.norm();
        bone = bones[bone].parent;
      }
      center_H = bones[bone].offset_P;
    }
    reach_center[m] = X_OH.apply(center_H).cast<float>();
    reach_radius[m] = float(radius);
  }
}

void Tracker::Impl::reset_gate() {
  rigid_d.assign(size_t(M) * size_t(M), 0.0f);
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < M; ++j)
      rigid_d[size_t(i) * size_t(M) + size_t(j)] = (b.template_H.col(i) - b.template_H.col(j)).norm();
  rigid_run_t = std::numeric_limits<double>::quiet_NaN();
}

// A hand whose alignment markers sit farther apart (or closer) than the template's (a subject
// outside the training sizes) fails the rigid test in every frame, or in every other one near
// the tolerance, and those frames would be held. The markers are still rigid among
// themselves: a run is the frames (accepted or not) whose observed distances stay within half
// the tolerance of the run's first frame, same visible alignment markers; a frame to be held
// (`held`) in a run at least alignment_reanchor_s long makes the observed distances the
// subject's (each within a factor 2 of the template's: not another object). A spike or a
// swapped label breaks the run. Returns true when it re-anchored.
bool Tracker::Impl::reanchor_rigid(double t, const int* idx, int na, bool held) {
  if (!(opt.alignment_reanchor_s > 0.0)) return false;
  const float half_tol = float(0.5 * opt.alignment_tolerance_m);
  auto observed = [&](int i, int j) {
    return (Eigen::Map<const Eigen::Vector3f>(p_in.data() + 3 * idx[i]) -
            Eigen::Map<const Eigen::Vector3f>(p_in.data() + 3 * idx[j])).norm();
  };
  bool same_run = std::isfinite(rigid_run_t);
  for (int m = 0; m < M && same_run; ++m) same_run = rigid_run_vis[m] == (vis[m] && is_alignment[m]);
  for (int i = 0; i < na && same_run; ++i)
    for (int j = i + 1; j < na && same_run; ++j)
      same_run = std::abs(observed(i, j) - rigid_run_d[size_t(idx[i]) * size_t(M) + size_t(idx[j])]) <= half_tol;
  if (!same_run) {
    rigid_run_t = t;
    for (int m = 0; m < M; ++m) rigid_run_vis[m] = vis[m] && is_alignment[m];
    for (int i = 0; i < na; ++i)
      for (int j = i + 1; j < na; ++j) rigid_run_d[size_t(idx[i]) * size_t(M) + size_t(idx[j])] = observed(i, j);
  }
  if (!held || t - rigid_run_t < opt.alignment_reanchor_s) return false;
  for (int i = 0; i < na; ++i)
    for (int j = i + 1; j < na; ++j) {
      const float d0 = (b.template_H.col(idx[i]) - b.template_H.col(idx[j])).norm();
      const float d = observed(i, j);
      if (!(d > 0.5f * d0 && d < 2.0f * d0)) return false;
    }
  for (int i = 0; i < na; ++i)
    for (int j = i + 1; j < na; ++j) {
      const float d = observed(i, j);
      rigid_d[size_t(idx[i]) * size_t(M) + size_t(idx[j])] = d;
      rigid_d[size_t(idx[j]) * size_t(M) + size_t(idx[i])] = d;
    }
  return true;
}

bool Tracker::Impl::reject_outliers(double t) {
  out.num_outliers = 0;
  out.alignment_rejected = false;
  have_gate = false;
  if (!opt.reject_outliers) return true;
  auto drop = [&](int m) {
    vis[m] = 0;
    for (int k = 0; k < 3; ++k) p_in[3 * m + k] = 0.0f;
    ++out.num_outliers;
  };
  // 1. The rigid alignment markers against the template.
  int idx[kMaxObjectSpaceMarkers];
  int na = 0;
  for (int a : b.alignment_markers)
    if (vis[a]) idx[na++] = a;
  core::Alignment X;
  bool have_X = false;
  const double tol = opt.alignment_tolerance_m;
  if (na >= 3) {
    int skip = -1;
    float misfit = rigid_misfit(rigid_d, M, p_in.data(), idx, na, -1);
    if (!(misfit <= tol) && na >= 4) {
      // The single marker whose removal leaves the best-fitting rigid set.
      for (int i = 0; i < na; ++i) {
        const float e = rigid_misfit(rigid_d, M, p_in.data(), idx, na, i);
        if (e < misfit) {
          misfit = e;
          skip = i;
        }
      }
    }
    // Only a frame that would be held re-anchors: one slipped marker of four keeps being the
    // outlier (the others still fit the template).
    if (reanchor_rigid(t, idx, na, !(misfit <= tol))) {
      misfit = 0.0f;  // the observed distances are now the subject's
      skip = -1;
    }
    have_X = misfit <= tol &&
             fit_subset(b.template_H, p_in.data(), idx, na, skip, &align_gate, &X) == core::AlignStatus::kOk;
    if (have_X && skip >= 0) drop(idx[skip]);
    // Rigid markers that fit no template (coincident, collinear, or one of three wrong):
    // nothing of this frame can be trusted, every visible marker is rejected.
    if (!have_X) {
      for (int m = 0; m < M; ++m)
        if (vis[m]) drop(m);
      out.alignment_rejected = true;
      return false;
    }
  } else {
    // Fewer than 3 alignment markers: no hand frame to test the others in (a fit on the
    // finger markers moves with the fingers), so no reach test.
    return true;
  }
  X_gate = X;
  have_gate = true;
  // 2. Every other visible marker within reach of its chain.
  const Eigen::Matrix3d R_OW = X.R.transpose();
  const float slack = float(opt.reach_tolerance_m);
  for (int m = 0; m < M; ++m) {
    if (!vis[m] || reach_radius[m] < 0.0f || is_alignment[m]) continue;
    const Eigen::Vector3d p(p_in[3 * m], p_in[3 * m + 1], p_in[3 * m + 2]);
    const Eigen::Vector3f p_O = (R_OW * (p - X.t)).cast<float>();
    if ((p_O - reach_center[m]).norm() > reach_radius[m] + slack) drop(m);
  }
  return true;
}

// out_O is in the marker stage's object frame X_WO (a fit on every visible marker when the
// model aligns on all visible); the reach is tested in the hand frame of the alignment
// markers' fit (X_gate), as for the observed markers.
void Tracker::Impl::limit_filled(const core::Alignment& X_WO) {
  out.num_filled_limited = 0;
  if (!opt.reject_outliers || !have_gate) return;
  const float slack = float(opt.reach_tolerance_m);
  const Eigen::Matrix3d R_HO = X_gate.R.transpose() * X_WO.R;
  const Eigen::Vector3d t_HO = X_gate.R.transpose() * (X_WO.t - X_gate.t);
  for (int m = 0; m < M; ++m) {
    if (vis[m] || reach_radius[m] < 0.0f) continue;
    Eigen::Map<Eigen::Vector3f> p_O(out_O.data() + 3 * m);
    const Eigen::Vector3d p_H = R_HO * p_O.cast<double>() + t_HO;
    const Eigen::Vector3d d = p_H - reach_center[m].cast<double>();
    const double len = d.norm(), r = reach_radius[m] + slack;
    if (!(len > r)) continue;  // also skips NaN (caught by the finiteness check later)
    const Eigen::Vector3d q_H = reach_center[m].cast<double>() + d * (r / len);
    p_O = (R_HO.transpose() * (q_H - t_HO)).cast<float>();
    ++out.num_filled_limited;
  }
}

}  // namespace fingertrack::runtime
