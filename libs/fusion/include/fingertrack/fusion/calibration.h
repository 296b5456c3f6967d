#pragma once
// Subject / session calibration: one Ceres problem over a set of well-observed frames
// (chosen automatically: all markers visible, poses and hand orientations far apart)
// estimating the subject's bone-length scales, each marker's position on its bone and
// each glove sensor's mounting rotation, with the chosen frames' poses, angles and glove
// headings as unknowns too.
//
// Length scales follow the HandShape rule (hand_model.h): the palm (offsets of the root's
// children and the markers on the root) scales along the model's length and width axes;
// every other offset is multiplied by the scale of its group (ScaleMode: one per finger,
// or one per offset, i.e. per phalanx and fingertip end site; the group of an offset is
// named after the bone it places: "index2" scales the index proximal phalanx).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/fusion/geometry.h"
#include "fingertrack/fusion/input.h"
#include "fingertrack/fusion/options.h"
#include "fingertrack/hand/hand_model.h"

namespace fingertrack::fusion {

struct ScaleLayout {
  ScaleMode mode = ScaleMode::kNone;
  bool palm = false;                    // the palm scales (length, width) are unknowns
  std::vector<int> bone_group;          // per bone: group scaling its offset_P, or -1
  std::vector<std::string> group_names; // "index" (per finger) or "index2" (per segment)
  int num_groups() const { return int(group_names.size()); }
  static ScaleLayout make(const hand::HandModel& model, ScaleMode mode);
};

// The geometry for given scales (palm length, width; one per group), marker offsets
// (added to the scaled model positions, bone frame) and mounting corrections (rotation
// vectors in the sensor frame, R_BS = R_BS(model) * exp(c)).
HandGeometry make_geometry(const hand::HandModel& model, const ScaleLayout& layout, double palm_length,
                           double palm_width, const std::vector<double>& group_scales,
                           const std::vector<Eigen::Vector3d>& marker_offsets,
                           const std::vector<Eigen::Vector3d>& mount_corrections);

// Per chosen frame: the solved pose and glove headings (shared + per sensor).
struct CalibrationFrame {
  int64_t frame = 0;
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
  std::vector<double> angles;        // J
  double shared_heading = 0.0;       // rad about world up
  std::vector<double> headings;      // S, per sensor on top of the shared one
};

// Calibrated bone-length scales stay inside [kMinBoneScale, kMaxBoneScale].
constexpr double kMinBoneScale = 0.5, kMaxBoneScale = 2.0;

struct CalibrationResult {
  bool ran = false;             // false: skipped (disabled or too few good frames)
  std::string message;          // what happened, one line
  HandGeometry geometry;        // calibrated (the model's own when !ran)
  ScaleLayout layout;
  double palm_length_scale = 1.0, palm_width_scale = 1.0;
  std::vector<double> group_scales;               // per layout group
  std::vector<Eigen::Vector3d> marker_offsets_m;  // per marker: change of p_BM
  std::vector<Eigen::Vector3d> mount_rotvec;      // per sensor: correction, sensor frame
  std::vector<CalibrationFrame> frames;           // sorted by time
  int min_visible_used = 0;     // frames had at least this many markers visible
  int pose_frames_used = 0;     // frames of the calibration pose among `frames`
  // A scale that ended on a bound (0 = none): not a hand of another size but markers that do
  // not look like the model (wrong units, mapping or model). fuse refuses such a result.
  double scale_on_bound = 0.0;
  double marker_rms_m = 0.0;    // over the chosen frames, after calibration
  double glove_rms_rad = 0.0;
  double initial_marker_rms_m = 0.0;  // same with the model geometry, before
  int iterations = 0;
  double time_s = 0.0;
};

// The calibrated scales more than `max_change` away from 1 (the hand model does not fit the
// subject), as "palm length x1.29, ring x1.23 (13.6 mm marker RMS with the model, 0.6 mm
// calibrated)"; empty when every scale is within it or the calibration did not run.
std::string calibration_misfit(const CalibrationResult& c, double max_change = 0.15);

// Frames for calibration: among frames with every marker visible (relaxed to one or two
// missing, never an alignment marker, when fewer than options.min_frames qualify), a
// farthest-point selection over marker shape in the hand frame and hand orientation, at
// least min_frame_spacing_s apart. Sorted by time; empty when too few qualify (*note
// says why).
std::vector<int64_t> select_calibration_frames(const FusionInput& in, const hand::HandModel& model,
                                               const CalibrationOptions& options,
                                               int* min_visible, std::string* note);

// Frames of the declared calibration pose usable for calibration (every alignment marker
// visible), at most `count`, evenly spread over it, sorted; empty without a pose.
std::vector<int64_t> select_pose_frames(const FusionInput& in, const hand::HandModel& model, int count);

// Runs the calibration (or returns the model geometry with ran = false and a message).
CalibrationResult calibrate(const FusionInput& in, const hand::HandModel& model,
                            const FusionOptions& options);

// One calibration of a subject over several takes (sessions) of it: the takes' frames are
// pooled into one input, the takes far apart in time (so a glove's heading walks do not tie
// one take to the next), and calibrate() runs once on it. Returns the result per take: the
// same geometry, scales and offsets, with `frames` limited to that take's chosen frames in
// its own frame numbers. Of the takes' calibration poses, the first declared one is used.
// All takes must have the model's markers and the same sensors (all or none).
std::vector<CalibrationResult> calibrate_takes(const std::vector<const FusionInput*>& takes,
                                               const hand::HandModel& model, const FusionOptions& options);

// Root pose from the alignment markers of one frame (Kabsch onto their positions in the
// geometry's rest pose); false when fewer than 3 are visible.
bool root_from_alignment(const hand::HandModel& model, const HandGeometry& g, const double* p_W,
                         const uint8_t* visible, Eigen::Isometry3d* X_WH);

}  // namespace fingertrack::fusion
