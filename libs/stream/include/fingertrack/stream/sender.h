#pragma once
// `fingertrack stream`: plays recorded sessions as a capture system would send them
// (stream/protocol.h), at their own rate, faster, or as fast as possible, with optional
// seeded network faults for tests: lost, reordered and duplicated datagrams.
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/session.h"
#include "fingertrack/stream/protocol.h"

namespace fingertrack::stream {

struct StreamOptions {
  std::string to_url;               // osc.udp://HOST:PORT of the listener
  double speed = 1.0;               // 2: twice the recorded rate
  bool as_fast_as_possible = false; // no pacing at all
  bool binary = false;              // the binary packet form instead of OSC
  // Faults, each frame independently (seeded, so a test knows what was done): a frame is
  // not sent (drop), sent after the next one (reorder), or sent twice (duplicate).
  double drop_p = 0.0, reorder_p = 0.0, duplicate_p = 0.0;
  uint64_t seed = 1;
  uint32_t first_seq = 0;           // seq of each hand's first frame
  // /ft/names (OSC form) before the first frame and then this often (s); 0: only first.
  double names_period_s = 1.0;
  // Hand of each session (left / right); empty: each session's own `hand` attribute.
  std::vector<std::string> hands;
  // Marker recordings given instead of sessions (stream_session_files): how they are read,
  // and an optional mapping config renaming their markers to the model's (io/mapping.h).
  io::MarkerFileOptions file;
  std::string mapping;
  // Throws InputError("stream options", ...) naming the field, its value and the rule.
  void validate() const;
};

struct StreamSummary {
  int64_t frames = 0;       // frames in the sessions
  int64_t sent = 0;         // frames sent (each duplicate once more)
  int64_t dropped = 0, reordered = 0, duplicated = 0;
  int64_t packets = 0;      // datagrams, /ft/names included
  int64_t send_errors = 0;
  double duration_s = 0.0;
  // "stream: 150 frames of 1 hand in 1.50 s to osc.udp://...: 142 sent, 8 dropped, 7 reordered, 0 duplicated"
  std::string line(const std::string& to_url, int hands) const;
};

// Sends the sessions' frames merged by time (two sessions: two hands), frame k of a session
// with seq first_seq + k and time = its /time. Markers are sent as ids in the session's order
// (with /ft/names in the OSC form, so the listener maps them by name; the binary form has no
// names: the session's marker order must be the model's). A reordered frame counts only when
// a later frame was sent before it.
StreamSummary stream_sessions(const std::vector<io::Session>& sessions, const StreamOptions& options);
// Reads the session files, then stream_sessions. A path that is not a session (.h5) is a
// marker recording (C3D, Qualisys TSV, CSV: io/marker_table.h, read with options.file) played
// under its own marker names, or the mapping's model names; it has no hand, so options.hands
// must say it, and it needs the OSC form (the binary form's ids are the model's order).
StreamSummary stream_session_files(const std::vector<std::string>& paths, const StreamOptions& options);

}  // namespace fingertrack::stream
