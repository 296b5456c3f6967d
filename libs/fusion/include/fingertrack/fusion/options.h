#pragma once
// Options of the fusion stage (`fingertrack fuse`): subject calibration, per-frame tracking
// and the rule deciding which fused frames count as ground truth. Every field has a
// documented default; validate() names the field, its value and the broken rule.
//
// Weights are given as standard deviations (sigma) in physical units: a residual is
// divided by its sigma, so a term's pull is the inverse of its expected error.
#include <string>

#include "fingertrack/fusion/stream_alignment.h"

namespace fingertrack::fusion {

enum class LossType { kNone, kHuber, kCauchy };
const char* to_string(LossType t);
LossType parse_loss_type(const std::string& text, const std::string& where);  // none|huber|cauchy

// Linear solver of the per-frame problems. Each residual touches about 12 of the ~50
// unknowns, so the sparse normal equations (Eigen's sparse Cholesky) beat the dense ones.
enum class LinearSolver { kSparseNormalCholesky, kDenseNormalCholesky, kDenseQr };
const char* to_string(LinearSolver s);
// sparse | cholesky | qr
LinearSolver parse_linear_solver(const std::string& text, const std::string& where);

// Bone-length unknowns of the calibration.
enum class ScaleMode {
  kNone,        // keep the model's lengths
  kPerFinger,   // palm length + width, one scale per finger's phalanges
  kPerSegment,  // palm length + width, one scale per phalanx (and fingertip end site)
};
const char* to_string(ScaleMode m);
ScaleMode parse_scale_mode(const std::string& text, const std::string& where);  // none|finger|segment

struct CalibrationOptions {
  bool enabled = true;
  // Well-observed frames chosen (all markers visible). The flexion mountings and finger
  // lengths trade against each other along directions only pose variety separates: 120
  // frames gave 1.28 / 2.14 deg fused RMSE on simulated S1 / S4 (90 s) against 1.64 / 2.32
  // with 48, in 4 s instead of 1.4 s.
  int num_frames = 120;
  int min_frames = 8;                // fewer candidates than this -> calibration refused
  double min_frame_spacing_s = 0.25; // chosen frames at least this far apart in time
  ScaleMode scale_mode = ScaleMode::kPerFinger;  // tip markers see finger lengths, not each phalanx
  bool marker_offsets = true;        // estimate each marker's position on its bone
  bool mounting = true;              // estimate each glove sensor's mounting rotation
  double scale_sigma = 0.15;         // prior: scales ~ 1 +- this (relative)
  double marker_offset_sigma_m = 0.003;  // prior: marker offsets ~ model +- this per axis
  // Prior: mounting ~ model +- this per axis (~3.6 deg). With one marker per fingertip, a
  // distal sensor's mounting about the DIP axis and the tip marker's offset are the same
  // unknown (a constant rotation of the last phalanx), so these two priors decide it.
  double mounting_sigma_rad = 0.063;
  // The held calibration pose (FusionInput::pose_*), when the session declares one: up to
  // pose_frames of its frames join the calibration with their angles pulled to the rest
  // pose by pose_sigma_rad, which splits the distal mounting from the tip offset. The
  // subject holds one pose, so its error is shared by those frames: the pull is spread over
  // them (sigma * sqrt(n) each) rather than counted n times.
  bool use_pose = true;
  int pose_frames = 12;
  double pose_sigma_rad = 0.052;     // ~3 deg: how closely a subject holds a flat hand
  int max_iterations = 60;
  void validate() const;  // throws InputError("fusion options", "calibration.<field> = ...")
};

struct ValidFrameRule {
  int min_visible_markers = 6;        // markers observed in the frame
  bool require_alignment = true;      // all rigid back-of-hand markers observed
  double max_marker_rms_m = 0.006;    // RMS distance model-to-observed marker
  double max_glove_rms_rad = 0.26;    // RMS glove orientation residual (~15 deg)
  void validate() const;
};

struct FusionOptions {
  // Measurement model.
  double marker_sigma_m = 0.001;              // marker position noise per axis
  LossType marker_loss = LossType::kHuber;    // robust against mislabelled / ghost markers
  double marker_loss_scale_m = 0.005;         // where the robust loss starts to bend
  double glove_sigma_rad = 0.012;             // glove orientation error per axis (~0.7 deg)
  LossType glove_loss = LossType::kCauchy;    // magnetic disturbances are outliers
  double glove_loss_scale_rad = 0.17;         // ~10 deg
  // Heading drift of the glove sensors about world vertical: a random walk, per sensor
  // (sigma per sqrt(second)), on top of one walk shared by the whole glove (magnetic
  // disturbances turn all sensors alike).
  double heading_walk_rad_per_sqrt_s = 0.03;
  double shared_heading_walk_rad_per_sqrt_s = 0.1;
  int up_axis = 2;                            // world vertical: 0 = x, 1 = y, 2 = z
  // Temporal smoothness: deviation from a constant-velocity prediction, per frame, as
  // acceleration sigmas (physical units, turned into per-frame sigmas with 1 / fps^2).
  double angle_accel_sigma_rad_s2 = 150.0;
  double root_accel_sigma_m_s2 = 20.0;
  double root_rot_accel_sigma_rad_s2 = 150.0;
  // Weak pull of every angle toward the rest pose: keeps markers-only IK well posed. Not
  // used by the calibration with the glove (it would bias the mountings).
  double angle_prior_sigma_rad = 1.0;
  // When > 0, tracking with the glove caps each angle's prior sigma at this fraction of its
  // limit range: near full flexion a finger's abduction and twist turn about nearly one
  // axis, and this firmer pull on the narrow twist splits them (0.3: twist +-6 deg,
  // abduction +-12 deg). Markers-only tracking keeps angle_prior_sigma_rad.
  double angle_prior_range_fraction = 0.3;
  // Solver.
  LinearSolver linear_solver = LinearSolver::kSparseNormalCholesky;
  int max_iterations = 8;                     // per frame, from the warm start
  double function_tolerance = 1e-6;
  // Stream offset between markers and glove inside a session (simulated latency or an
  // imperfect import): estimated, and the glove resampled when |offset| exceeds this.
  bool estimate_offset = true;
  double apply_offset_above_s = 0.008;  // half a frame at 60 Hz: below, within the estimate's noise
  OffsetOptions offset;
  // Comparisons against /truth when the session has it: glove-only and markers-only IK.
  bool compare = true;

  CalibrationOptions calibration;
  ValidFrameRule valid;

  void validate() const;  // throws InputError("fusion options", "<field> = <value>: <rule>")
};

}  // namespace fingertrack::fusion
