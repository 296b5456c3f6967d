#pragma once
// Dataset manifest: which session file belongs to which subject and split.
// File: datasets/<name>/manifest.toml (or DIR/manifest.toml as `simulate` writes it):
//
//   name = "default"
//   allow_subject_overlap = false      # a subject in both train and test is an error
//   [[sessions]]
//   file = "S1_01.h5"                  # relative to the manifest's folder
//   subject = "S1"
//   split = "train"                    # train | val | test
//   start_s = 0.0                      # optional: only the frames start_s <= t < end_s
//   end_s = 36.0                       #   of the session's /time (seconds); either may be left out
//
// A session file may be listed several times when its entries hold disjoint time ranges
// (`dataset split --by time`: one take's first 60 % in train, the rest in val and test);
// overlapping ranges of one file put the same frames in two places and are refused.
// Unknown keys are rejected, naming the key and the file.
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "fingertrack/io/session.h"

namespace fingertrack::io {

struct ManifestEntry {
  std::string file;     // as written in the manifest
  std::string path;     // resolved against the manifest's folder
  std::string subject;
  std::string split;    // "train", "val" or "test"
  // Time range on the session's /time, seconds, [start_s, end_s); NaN = open (the whole file).
  double start_s = std::numeric_limits<double>::quiet_NaN();
  double end_s = std::numeric_limits<double>::quiet_NaN();
  bool has_range() const { return !std::isnan(start_s) || !std::isnan(end_s); }
  // "sessions/a1.h5", or "sessions/a1.h5 [36, 48) s" for a range: for listings and messages.
  std::string label() const;
};

struct Manifest {
  std::string name;
  std::string path;     // the manifest file itself
  bool allow_subject_overlap = false;
  std::vector<ManifestEntry> sessions;

  std::vector<const ManifestEntry*> split(const std::string& which) const;
};

// `path` is a manifest file or a folder holding manifest.toml. Validates: known keys,
// known splits, a file in exactly one entry, no subject in both train and test unless
// allowed; does not open the sessions (see check_manifest_sessions).
Manifest read_manifest(const std::string& path);
// Writes atomically.
void write_manifest(const std::string& path, const Manifest& manifest);
// Reads the entry's session (read_session) and keeps the frames of its time range, every
// group sliced alike; the session name gets the range ("a1@36-48s") so that two pieces of a
// file stay apart in reports. InputError naming the manifest entry when the range holds no frame.
Session read_entry_session(const ManifestEntry& entry, const SessionReadOptions& options = {});
// Opens every session's attributes and checks the files exist, their subject attribute is the
// manifest's and they share one marker / joint layout; throws InputError naming the odd session.
void check_manifest_sessions(const Manifest& manifest);

// What for_each_session reads of each session.
struct SessionVisitOptions {
  SessionReadOptions read;        // the groups loaded (read_entry_session: the entry's time range)
  // Only the root attributes (read_session_info): no arrays, the file's whole num_frames and
  // its own session name even for an entry with a time range. Enough for a layout check.
  bool attributes_only = false;
};
using SessionVisitor = std::function<void(const ManifestEntry& entry, const Session& session)>;
// The sessions of `split`, one at a time in manifest order (one session's arrays in memory at
// once). Every session handed to `fn` exists and has the layout of the manifest's first entry
// (check_same_layout), so sessions from separate calls, any split, share one layout. InputError
// naming the manifest and the odd file otherwise; an empty split visits nothing.
void for_each_session(const Manifest& manifest, const std::string& split, const SessionVisitor& fn,
                      const SessionVisitOptions& options = {});

// The dataset layout rule: InputError at `where` when `s` (called `label`) has other marker_names
// or joint_names than `first` (called `first_label`), naming both and the first difference.
void check_same_layout(const Session& first, const std::string& first_label, const Session& s,
                       const std::string& label, const std::string& where);
// The first difference of `got` from `expected` ("name 2 is 'X' instead of 'Y'", "8 names
// instead of 9"), "" when equal: for layout messages.
std::string first_name_difference(const std::vector<std::string>& expected, const std::vector<std::string>& got);

}  // namespace fingertrack::io
