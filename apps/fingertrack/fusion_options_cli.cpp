#include "fusion_options_cli.h"

#include <algorithm>

#include "fingertrack/core/units.h"

namespace fingertrack::cli {

FusionOptionsCli::FusionOptionsCli() {
  const fusion::FusionOptions d;
  marker_sigma_mm = d.marker_sigma_m * core::kMmPerM;
  glove_sigma_deg = d.glove_sigma_rad * core::kDegPerRad;
  marker_loss_mm = d.marker_loss_scale_m * core::kMmPerM;
  solver = fusion::to_string(d.linear_solver);
  scale_mode = fusion::to_string(d.calibration.scale_mode);
  iterations = d.max_iterations;
  calib_frames = d.calibration.num_frames;
}

fusion::FusionOptions FusionOptionsCli::options() const {
  fusion::FusionOptions o;
  o.marker_sigma_m = marker_sigma_mm / core::kMmPerM;
  o.glove_sigma_rad = glove_sigma_deg * core::kRadPerDeg;
  o.marker_loss_scale_m = marker_loss_mm / core::kMmPerM;
  o.linear_solver = fusion::parse_linear_solver(solver, "--solver");
  o.calibration.scale_mode = fusion::parse_scale_mode(scale_mode, "--scale-mode");
  o.max_iterations = iterations;
  o.calibration.num_frames = calib_frames;
  o.calibration.min_frames = std::min(o.calibration.min_frames, calib_frames);
  o.calibration.enabled = !no_calibration;
  o.calibration.use_pose = !no_pose;
  o.compare = !no_compare;
  o.estimate_offset = !no_offset;
  o.validate();
  return o;
}

void add_fusion_options(CLI::App* sub, FusionOptionsCli* cmd, bool calibration_only) {
  sub->add_option("--marker-sigma-mm", cmd->marker_sigma_mm, "Marker noise (std per axis)")
      ->capture_default_str();
  sub->add_option("--glove-sigma-deg", cmd->glove_sigma_deg, "Glove orientation noise (std per axis)")
      ->capture_default_str();
  sub->add_option("--marker-loss-mm", cmd->marker_loss_mm, "Huber scale of the marker residuals")
      ->capture_default_str();
  sub->add_option("--scale-mode", cmd->scale_mode, "Calibrated lengths: none, finger, segment")
      ->capture_default_str();
  sub->add_option("--calib-frames", cmd->calib_frames, "Frames used by the calibration")
      ->capture_default_str();
  sub->add_flag("--no-calibration-pose", cmd->no_pose, "Ignore a session's declared calibration pose");
  if (calibration_only) return;
  sub->add_option("--solver", cmd->solver, "Per-frame linear solver: sparse, cholesky, qr")
      ->capture_default_str();
  sub->add_option("--iterations", cmd->iterations, "Ceres iterations per frame")->capture_default_str();
  sub->add_flag("--no-calibration", cmd->no_calibration, "Use the hand model's geometry as is");
  sub->add_flag("--no-compare", cmd->no_compare, "Skip the glove-only and markers-only comparisons");
  sub->add_flag("--no-offset", cmd->no_offset, "Do not estimate a glove time offset inside sessions");
}

}  // namespace fingertrack::cli
