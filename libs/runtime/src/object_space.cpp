#include "fingertrack/runtime/object_space.h"

#include <cmath>

#include "fingertrack/core/error.h"

namespace fingertrack::runtime {

core::AlignOptions object_space_align_options() {
  core::AlignOptions o;
  o.tight_start = true;
  return o;
}

core::AlignStatus to_object_space(const Eigen::Matrix3Xf& template_H, const float* p_W,
                            const uint8_t* visible, bool align_on_alignment_markers_only,
                            const std::vector<int>& alignment_markers, float* out,
                            core::Alignment* X_WO, core::AlignCache* cache) {
  const int M = int(template_H.cols());
  FT_ASSERT(M <= kMaxObjectSpaceMarkers, "to_object_space supports up to ",
            kMaxObjectSpaceMarkers, " markers, got ", M);
  // Stack buffers: this runs per frame in the runtime.
  double src[3 * kMaxObjectSpaceMarkers], dst[3 * kMaxObjectSpaceMarkers];
  double w[kMaxObjectSpaceMarkers];
  bool usable[kMaxObjectSpaceMarkers];
  for (int m = 0; m < M; ++m) {
    const float* p = p_W + 3 * m;
    usable[m] = visible[m] != 0 && std::isfinite(p[0]) && std::isfinite(p[1]) &&
                std::isfinite(p[2]);
    w[m] = (usable[m] && !align_on_alignment_markers_only) ? 1.0 : 0.0;
    for (int k = 0; k < 3; ++k) {
      src[3 * m + k] = template_H(k, m);
      dst[3 * m + k] = usable[m] ? double(p[k]) : 0.0;
    }
  }
  if (align_on_alignment_markers_only) {
    for (int a : alignment_markers) {
      FT_ASSERT(a >= 0 && a < M, "alignment marker index ", a, " out of range");
      if (usable[a]) w[a] = 1.0;
    }
  }
  core::Alignment X;
  const core::AlignStatus st =
      cache ? cache->align(src, dst, w, M, object_space_align_options(), &X)
            : core::align_points(src, dst, w, M, object_space_align_options(), &X);
  if (st != core::AlignStatus::kOk) {
    for (int i = 0; i < 3 * M; ++i) out[i] = 0.0f;
    return st;
  }
  const Eigen::Matrix3d R_OW = X.R.transpose();
  for (int m = 0; m < M; ++m) {
    if (!usable[m]) {
      out[3 * m] = out[3 * m + 1] = out[3 * m + 2] = 0.0f;
      continue;
    }
    const Eigen::Vector3d p_O = R_OW * (Eigen::Map<const Eigen::Vector3d>(dst + 3 * m) - X.t);
    for (int k = 0; k < 3; ++k) out[3 * m + k] = float(p_O[k]);
  }
  if (X_WO) *X_WO = X;
  return core::AlignStatus::kOk;
}

int64_t to_object_space_frames(const Eigen::Matrix3Xf& template_H, const float* p_W,
                               const uint8_t* visible, int64_t frames,
                               bool align_on_alignment_markers_only,
                               const std::vector<int>& alignment_markers, float* out,
                               core::AlignStatus* status) {
  const int64_t M = template_H.cols();
  int64_t ok = 0;
  for (int64_t t = 0; t < frames; ++t) {
    const core::AlignStatus st =
        to_object_space(template_H, p_W + t * M * 3, visible + t * M,
                        align_on_alignment_markers_only, alignment_markers, out + t * M * 3,
                        nullptr);
    if (status) status[t] = st;
    if (st == core::AlignStatus::kOk) ++ok;
  }
  return ok;
}

}  // namespace fingertrack::runtime
