#pragma once
// The object-space transform shared by training (learn) and the runtime: one implementation
// so that both feed the networks identical inputs.
//
// Markers observed in world W are rigidly aligned to the template (object space O = the hand
// template frame): X_WO maps template points into world (p_W ~= X_WO * p_O), and the
// network input is p_O = X_WO^-1 * p_W for visible markers, 0 for occluded ones.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "fingertrack/core/alignment.h"

namespace fingertrack::runtime {

// template_H: 3 x M template (metres). p_W: 3M floats (x, y, z per marker; occluded values
// are ignored, NaN allowed). visible: M bytes (non-zero = observed).
// Alignment points: the visible markers, or when align_on_alignment_markers_only the visible
// ones among alignment_markers. out: 3M floats, object-space positions of the visible markers
// and 0 for the occluded ones. X_WO (optional) receives the template-to-world alignment.
// On a failed alignment (fewer than 3 points, degenerate) `out` is all zeros and X_WO is left
// untouched. A visible marker with a non-finite coordinate counts as occluded. No allocation
// (M up to kMaxObjectSpaceMarkers). cache (optional): keeps the template's side of the fit
// while the alignment points stay the same (core::AlignCache; the same result bit for bit).
constexpr int kMaxObjectSpaceMarkers = 128;
// The options of its rigid fit (and of the tracker's outlier gate): rigid, Newton's method
// from the tight start (core::AlignOptions::tight_start).
core::AlignOptions object_space_align_options();
core::AlignStatus to_object_space(const Eigen::Matrix3Xf& template_H, const float* p_W,
                            const uint8_t* visible, bool align_on_alignment_markers_only,
                            const std::vector<int>& alignment_markers, float* out,
                            core::Alignment* X_WO, core::AlignCache* cache = nullptr);

// The same for T frames of a session-like array (p_W [T, M, 3], visible [T, M]); out
// [T, M, 3]; status per frame in `status` (optional, T entries). Returns the number of
// frames that aligned.
int64_t to_object_space_frames(const Eigen::Matrix3Xf& template_H, const float* p_W,
                               const uint8_t* visible, int64_t frames,
                               bool align_on_alignment_markers_only,
                               const std::vector<int>& alignment_markers, float* out,
                               core::AlignStatus* status = nullptr);

}  // namespace fingertrack::runtime
