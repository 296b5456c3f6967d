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
//
// Unknown keys are rejected, naming the key and the file.
#include <string>
#include <vector>

namespace fingertrack {

struct ManifestEntry {
  std::string file;     // as written in the manifest
  std::string path;     // resolved against the manifest's folder
  std::string subject;
  std::string split;    // "train", "val" or "test"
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
// Opens every session's attributes and checks the files exist and share one marker /
// joint layout; throws InputError naming the odd session.
void check_manifest_sessions(const Manifest& manifest);

}  // namespace fingertrack
