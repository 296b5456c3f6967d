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
  // How marker files are read (units, rate, unknown CSV columns, strict C3D): import_files.
  io::MarkerFileOptions marker_file;
  // import_files: the marker file's frames start_s <= t < end_s on its clock (NaN = open),
  // e.g. a recipe take's range; range_name names the bounds in messages.
  double start_s = std::numeric_limits<double>::quiet_NaN();
  double end_s = std::numeric_limits<double>::quiet_NaN();
  std::string range_name = "start_s / end_s";
  void validate() const;     // throws InputError("import options", ...)
};

// The files of one recorded take, as a command line or a dataset recipe names them.
struct RecordingFiles {
  std::string markers;  // .c3d, .csv or .tsv (read_marker_file)
  std::string glove;    // .bvh; "" = markers only
  // Mapping config (io/mapping.h); "" = the recording's marker (and glove joint) names are
  // the model's. Either way a model name nothing feeds is an error listing all of them.
  std::string mapping;
};

struct ImportResult {
  io::Session session;
  bool offset_estimated = false;
  OffsetEstimate offset;     // when estimated
  double offset_used_s = 0.0;
  double marker_rate_hz = 0.0, glove_rate_hz = 0.0;
  // First and last marker frame read, on the marker file's clock (before the overlap with
  // the glove): what of the file the take holds.
  double markers_begin_s = 0.0, markers_end_s = 0.0;
  // "imported X: T frames at F Hz (markers R Hz, glove G Hz, offset ...)", one line.
  std::string to_text() const;
};

// "BEGIN:END" in seconds (finite, BEGIN < END), e.g. a calibration pose; InputError(where,
// ...) otherwise.
void parse_time_interval(const std::string& text, const std::string& where, double* begin, double* end);

// Reads the files (markers through read_marker_stream, io/marker_stream.h, with
// options.marker_file and the range) and imports them.
ImportResult import_files(const RecordingFiles& files, const hand::HandModel& model, const ImportOptions& options);

// markers / glove: as read; mapping: recording names -> model names (every model marker
// must be fed; with a glove, every model sensor). glove may be null (markers only).
ImportResult import_recordings(const io::MarkerRecording& markers, const io::GloveRecording* glove,
                               const io::RecordingMapping& mapping, const hand::HandModel& model,
                               const ImportOptions& options);

}  // namespace fingertrack::fusion
