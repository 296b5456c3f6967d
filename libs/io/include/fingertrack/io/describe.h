#pragma once
// Human-readable descriptions of the toolkit's files, as `fingertrack inspect` prints them:
// a session file (attributes, groups, occlusion statistics) or a dataset manifest (one line
// per session, totals per split).
#include <ostream>
#include <string>

#include "fingertrack/io/marker_table.h"

namespace fingertrack::io {

struct DescribeOptions {
  std::string path;                 // a session .h5, a manifest .toml or a dataset folder
  double short_threshold_s = 0.36;  // occlusions shorter than this count as short
  MarkerFileOptions file;           // how a marker recording (.c3d, .tsv, .csv) is read
  // Throws InputError("inspect", ...) naming the field, its value and the rule.
  void validate() const;
};

// Writes the description of a session file to `out`. Throws InputError for a file that
// cannot be read (nothing is written then).
void describe_session(const std::string& path, const DescribeOptions& options, std::ostream& out);
// Writes one line per session (ERROR and the reason for a session that cannot be read) and
// the totals, then throws InputError when a session could not be read or the sessions do
// not share one marker / joint layout.
void describe_manifest(const std::string& path, const DescribeOptions& options, std::ostream& out);
// A marker recording as read_marker_file reads it (options.file): rate, duration, its
// markers with their gaps (a recording's, before any mapping onto a hand model).
void describe_recording(const std::string& path, const DescribeOptions& options, std::ostream& out);
// By what options.path is: a marker recording (.c3d, .tsv, .csv) is describe_recording; a folder (with manifest.toml) or a .toml is a manifest, anything
// else a session file. A .toml that is a hand model (tables [model], [[bone]], [[marker]],
// [[sensor]]) is refused with a pointer to `fingertrack model check`.
void describe_path(const DescribeOptions& options, std::ostream& out);

}  // namespace fingertrack::io
