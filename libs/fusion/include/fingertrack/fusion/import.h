#pragma once
// A recorded capture made into a session: an optical recording (C3D, CSV, Qualisys TSV)
// and optionally an inertial glove recording (BVH), mapped onto the hand model, the glove
// shifted by the estimated (or given) clock offset, both resampled onto one timeline at
// the session rate over the time they overlap.
#include <cmath>
#include <limits>
#include <string>

#include "fingertrack/fusion/stream_alignment.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/mapping.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/recording.h"
#include "fingertrack/io/session.h"

namespace fingertrack::fusion {

struct ImportOptions {
  double fps = 0.0;          // session rate; 0 = the marker recording's rate
  // Glove -> marker clock offset (t_marker = t_glove + offset); NaN = estimate it from the
  // angular speeds of the back-of-hand markers and the glove's hand sensor.
  double offset_s = std::numeric_limits<double>::quiet_NaN();
  // Separately started devices can be seconds apart: a wider search than inside a session.
  OffsetOptions offset = [] {
    OffsetOptions o;
    o.max_offset_s = 2.0;
    return o;
  }();
  // Seconds on the marker recording's clock in which the subject held the hand model's
  // rest pose (Session::calibration_pose_*); NaN = none. The session's own clock starts
  // where the streams overlap, so the interval is shifted with it.
  double calibration_pose_begin_s = std::numeric_limits<double>::quiet_NaN();
  double calibration_pose_end_s = std::numeric_limits<double>::quiet_NaN();
  std::string subject = "S1";
  std::string session;       // "" = the marker file's stem
  std::string created_by = "fingertrack";
  void validate() const;     // throws InputError("import options", ...)
};

struct ImportResult {
  Session session;
  bool offset_estimated = false;
  OffsetEstimate offset;     // when estimated
  double offset_used_s = 0.0;
  double marker_rate_hz = 0.0, glove_rate_hz = 0.0;
};

// Marker files are read with fingertrack::read_marker_file (io/marker_table.h).

// markers / glove: as read; mapping: recording names -> model names (every model marker
// must be fed; with a glove, every model sensor). glove may be null (markers only).
ImportResult import_recordings(const MarkerRecording& markers, const GloveRecording* glove,
                               const RecordingMapping& mapping, const HandModel& model,
                               const ImportOptions& options);

}  // namespace fingertrack::fusion
