#pragma once
// Fusion of one session, end to end: map the session onto the hand model, check (and
// correct) the time offset between the glove and the markers, calibrate, track, and on
// sessions with truth compare the fused angles, the glove alone and markers-only IK.
// The result goes into the session (/fused/...) and a summary beside it
// (<session>.fusion.json).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/fusion/calibration.h"
#include "fingertrack/fusion/input.h"
#include "fingertrack/fusion/options.h"
#include "fingertrack/fusion/stream_alignment.h"
#include "fingertrack/fusion/tracker.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/session.h"

namespace fingertrack::fusion {

struct ImportResult;  // fusion/import.h

struct AngleError {
  bool available = false;  // the session has truth and the method ran
  int64_t frames = 0;      // frames compared (the fused valid frames)
  double rmse_deg = 0.0;   // over all angles of those frames
  double mae_deg = 0.0;
  double max_deg = 0.0;
  std::vector<double> joint_rmse_deg;  // per angle
};

struct FusionSummary {
  std::string file, session, subject, source, hand_model;
  int64_t frames = 0;
  int markers = 0, sensors = 0, joints = 0;
  double fps = 0.0;
  bool glove = false;
  // Time offset glove -> markers inside the session (t_marker = t_glove + offset).
  bool offset_estimated = false, offset_applied = false;
  OffsetEstimate offset;
  CalibrationResult calibration;
  // Tracking.
  int64_t valid_frames = 0;
  std::array<int64_t, kNumInvalidReasons> invalid{};  // frames per InvalidReason
  double marker_rms_mm = 0.0;   // over valid frames
  double glove_rms_deg = 0.0;
  double mean_iterations = 0.0;
  double tracking_time_s = 0.0;  // CPU seconds (one thread)
  double frames_per_s = 0.0;     // tracking frames per CPU second: per core
  double total_time_s = 0.0;
  // Comparisons against /truth/angles.
  AngleError fused, glove_only, ik;
  double ik_time_s = 0.0;

  std::string to_json() const;  // the .fusion.json file
  std::string to_text() const;  // a few lines for the terminal
};

// Fuses `session` in memory: fills its fused group. The hand model must have the
// session's markers (and sensors, unless the session has none). Throws InputError(where,
// ...) for unusable input. progress: as track_session's, counting tracked frames (fused
// and, with the comparison, IK: fusion_work_frames in all).
// imported: the import that made the session (import_files / import_recordings), or null.
// An import with a glove has already put the glove on the marker clock by its offset
// (estimated or given): that offset is the take's, and the session is not searched for
// another (the summary reports the import's).
FusionSummary fuse_session(io::Session* session, const hand::HandModel& model, const FusionOptions& options,
                           const std::string& where, const ProgressFn& progress = {},
                           const ImportResult* imported = nullptr);

// fuse_session in its steps, for callers that calibrate several sessions of one subject
// together (dataset build): prepare_fusion maps the session onto the model and applies the
// glove offset found inside it (filling the summary's header and offset fields);
// finish_fusion tracks with a given calibration (refused when a scale is on its bound) and
// fills the session's fused group and the rest of the summary.
FusionInput prepare_fusion(const io::Session& session, const hand::HandModel& model, const FusionOptions& options,
                           const std::string& where, FusionSummary* summary,
                           const ImportResult* imported = nullptr);
void finish_fusion(io::Session* session, const FusionInput& input, const hand::HandModel& model,
                   const FusionOptions& options, const std::string& where, CalibrationResult calibration,
                   FusionSummary* summary, const ProgressFn& progress = {});

// Frames fuse_session will track (for progress totals): T, or 2 T with the IK comparison.
int64_t fusion_work_frames(const io::Session& session, const FusionOptions& options);

// Angle error of est against truth ([T, J] each) over frames with mask = 1 (all when
// mask is null); differences wrapped to (-pi, pi].
AngleError angle_error(const std::vector<float>& est, const std::vector<float>& truth, int J,
                       const std::vector<uint8_t>* mask);

// "<dir>/<name>.fusion.json" for "<dir>/<name>.h5".
std::string summary_path(const std::string& session_path);

struct FuseFileOptions {
  std::string hand_config;  // "" = the model stored in the session
};

// Reads a session file, fuses it, writes it back atomically (the whole file, with the
// fused group) and its summary beside it. Nothing is written when anything fails.
FusionSummary fuse_session_file(const std::string& path, const FusionOptions& options,
                                const FuseFileOptions& file_options, const ProgressFn& progress = {});

// Writes a fused session and its summary (atomically, session first). Refuses (InputError,
// nothing written) a fusion in which no frame is valid.
void write_fused_session(const std::string& path, const io::Session& session, FusionSummary* summary);

}  // namespace fingertrack::fusion
