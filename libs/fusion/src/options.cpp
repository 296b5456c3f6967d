#include "fingertrack/fusion/options.h"

#include <algorithm>
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/strings.h"

namespace fingertrack::fusion {
namespace {

const char* kWhere = "fusion options";

void positive(double v, const char* field) {
  FT_CHECK_INPUT(std::isfinite(v) && v > 0, kWhere, field, " = ", v,
                 ": must be a positive finite number");
}
void non_negative(double v, const char* field) {
  FT_CHECK_INPUT(std::isfinite(v) && v >= 0, kWhere, field, " = ", v,
                 ": must be a finite number >= 0");
}

}  // namespace

const char* to_string(LossType t) {
  switch (t) {
    case LossType::kNone: return "none";
    case LossType::kHuber: return "huber";
    case LossType::kCauchy: return "cauchy";
  }
  return "?";
}

LossType parse_loss_type(const std::string& text, const std::string& where) {
  const std::string s = core::to_lower(text);
  if (s == "none") return LossType::kNone;
  if (s == "huber") return LossType::kHuber;
  if (s == "cauchy") return LossType::kCauchy;
  throw core::InputError(where, "loss '" + text + "' is not one of none, huber, cauchy");
}

const char* to_string(LinearSolver s) {
  switch (s) {
    case LinearSolver::kSparseNormalCholesky: return "sparse";
    case LinearSolver::kDenseNormalCholesky: return "cholesky";
    case LinearSolver::kDenseQr: return "qr";
  }
  return "?";
}

LinearSolver parse_linear_solver(const std::string& text, const std::string& where) {
  const std::string s = core::to_lower(text);
  if (s == "sparse" || s == "sparse_normal_cholesky") return LinearSolver::kSparseNormalCholesky;
  if (s == "cholesky" || s == "dense_normal_cholesky") return LinearSolver::kDenseNormalCholesky;
  if (s == "qr" || s == "dense_qr") return LinearSolver::kDenseQr;
  throw core::InputError(where, "solver '" + text + "' is not one of sparse, cholesky, qr");
}

const char* to_string(ScaleMode m) {
  switch (m) {
    case ScaleMode::kNone: return "none";
    case ScaleMode::kPerFinger: return "finger";
    case ScaleMode::kPerSegment: return "segment";
  }
  return "?";
}

ScaleMode parse_scale_mode(const std::string& text, const std::string& where) {
  const std::string s = core::to_lower(text);
  if (s == "none") return ScaleMode::kNone;
  if (s == "finger") return ScaleMode::kPerFinger;
  if (s == "segment") return ScaleMode::kPerSegment;
  throw core::InputError(where, "scale mode '" + text + "' is not one of none, finger, segment");
}

void CalibrationOptions::validate() const {
  FT_CHECK_INPUT(min_frames >= 1, kWhere, "calibration.min_frames = ", min_frames, ": must be >= 1");
  FT_CHECK_INPUT(num_frames >= min_frames, kWhere, "calibration.num_frames = ", num_frames,
                 ": must be >= calibration.min_frames (", min_frames, ")");
  FT_CHECK_INPUT(num_frames <= 2000, kWhere, "calibration.num_frames = ", num_frames,
                 ": must be <= 2000 (one Ceres problem over all of them)");
  non_negative(min_frame_spacing_s, "calibration.min_frame_spacing_s");
  positive(scale_sigma, "calibration.scale_sigma");
  positive(marker_offset_sigma_m, "calibration.marker_offset_sigma_m");
  positive(mounting_sigma_rad, "calibration.mounting_sigma_rad");
  positive(pose_sigma_rad, "calibration.pose_sigma_rad");
  FT_CHECK_INPUT(pose_frames >= 1 && pose_frames <= 200, kWhere, "calibration.pose_frames = ", pose_frames,
                 ": must be in [1, 200]");
  FT_CHECK_INPUT(max_iterations >= 1, kWhere, "calibration.max_iterations = ", max_iterations,
                 ": must be >= 1");
}

void ValidFrameRule::validate() const {
  FT_CHECK_INPUT(min_visible_markers >= 0, kWhere, "valid.min_visible_markers = ",
                 min_visible_markers, ": must be >= 0");
  positive(max_marker_rms_m, "valid.max_marker_rms_m");
  positive(max_glove_rms_rad, "valid.max_glove_rms_rad");
}

void FusionOptions::validate() const {
  positive(marker_sigma_m, "marker_sigma_m");
  positive(marker_loss_scale_m, "marker_loss_scale_m");
  positive(glove_sigma_rad, "glove_sigma_rad");
  positive(glove_loss_scale_rad, "glove_loss_scale_rad");
  positive(heading_walk_rad_per_sqrt_s, "heading_walk_rad_per_sqrt_s");
  positive(shared_heading_walk_rad_per_sqrt_s, "shared_heading_walk_rad_per_sqrt_s");
  FT_CHECK_INPUT(up_axis >= 0 && up_axis <= 2, kWhere, "up_axis = ", up_axis,
                 ": must be 0 (x), 1 (y) or 2 (z)");
  positive(angle_accel_sigma_rad_s2, "angle_accel_sigma_rad_s2");
  positive(root_accel_sigma_m_s2, "root_accel_sigma_m_s2");
  positive(root_rot_accel_sigma_rad_s2, "root_rot_accel_sigma_rad_s2");
  positive(angle_prior_sigma_rad, "angle_prior_sigma_rad");
  non_negative(angle_prior_range_fraction, "angle_prior_range_fraction");
  FT_CHECK_INPUT(max_iterations >= 1 && max_iterations <= 1000, kWhere, "max_iterations = ",
                 max_iterations, ": must lie in [1, 1000]");
  positive(function_tolerance, "function_tolerance");
  non_negative(apply_offset_above_s, "apply_offset_above_s");
  offset.validate();
  calibration.validate();
  valid.validate();
}

}  // namespace fingertrack::fusion
