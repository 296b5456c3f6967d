#pragma once
// The one front end from a marker file to a stream in a model's marker order: the file read
// by its format's reader (read_marker_file: C3D, Qualisys TSV, CSV) with the import options,
// the frames of a time range kept, and the markers renamed and reordered to the model's
// names by a mapping config or, without one, by name. `track`, `fuse`, `model` and
// `dataset build` read marker files through it.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "fingertrack/io/mapping.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/recording.h"
#include "fingertrack/io/session.h"

namespace fingertrack::io {

struct MarkerStreamOptions {
  MarkerFileOptions file;  // units, rate, unknown CSV columns, strict C3D
  // Mapping config (io/mapping.h); "" = the file's names are the model's (names the model
  // lacks are left out; a model name the file lacks is an error listing all of them).
  std::string mapping;
  // Frames start_s <= t < end_s on the file's clock (NaN = open); the piece must hold at
  // least 2 frames. range_name names the bounds in that message (a recipe's field).
  double start_s = std::numeric_limits<double>::quiet_NaN();
  double end_s = std::numeric_limits<double>::quiet_NaN();
  std::string range_name = "start_s / end_s";
  // Throws InputError("marker stream options", ...) naming the field, value and rule.
  void validate() const;
};

// The file's markers as `names` (model order), metres, NaN + invisible where missing.
// InputError naming the file for an unreadable or damaged file, a wrong unit, a range
// outside the recording, and model names nothing feeds. With `missing` given and no
// mapping config, a model name the file lacks is not an error: its marker is never visible
// and its name is listed there (the caller words the refusal).
MarkerRecording read_marker_stream(const std::string& path, const std::vector<std::string>& names,
                                   const MarkerStreamOptions& options = {},
                                   std::vector<std::string>* missing = nullptr);

// The same for a recording already in memory (a session's markers, a test's recording).
MarkerRecording marker_stream(const MarkerRecording& rec, const std::vector<std::string>& names,
                              const MarkerStreamOptions& options = {},
                              std::vector<std::string>* missing = nullptr);

// A session's markers as a recording (its names, rate, time and arrays as stored), the
// source `where`; a session read without its markers gives 0 values per frame.
MarkerRecording session_markers(const Session& session, const std::string& where);
// The inverse: a markers-only session of a recording (names, rate, time, positions,
// visibility; no hand, no other stream), named `session`.
Session recording_session(MarkerRecording rec, const std::string& session);

// By extension, case-insensitive: a session file (.h5, .hdf5), a marker recording
// read_marker_file reads (.c3d, .tsv, .csv).
bool is_session_path(const std::string& path);
bool is_marker_recording_path(const std::string& path);

}  // namespace fingertrack::io
