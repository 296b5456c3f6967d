#pragma once
// `fingertrack dataset build RECIPE --out DIR`: every take imported (or simulated), calibrated
// per subject over all of its takes (or alone, Recipe::calibration), fused, and written as
//   DIR/sessions/<take>.h5 + <take>.fusion.json   one session per take
//   DIR/.build/takes/<take>.toml                  what made it: input key, output hash
//   DIR/manifest.toml, DIR/card.md, card.json, figures/   (not by a shard: see merge)
//
// Incremental: a take's key hashes the content of every file it reads (markers, glove,
// hand model, mapping), its recipe fields, the fusion options and, with per-subject
// calibration, the keys of the subject's other takes. A take whose state file holds its
// key and whose session exists is not redone. Each take's outputs are written atomically
// and its state last, so a killed build resumes where it stopped.
//
// Sharding (a job array): --shard K/N builds the takes i with i % N == K - 1 (recipe
// order); a subject's calibration is computed by every shard that needs it (deterministic,
// so the shards agree). `merge` gathers shard folders into one and writes the manifest and
// card; the result equals a single build's.
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/dataset/recipe.h"

namespace fingertrack::dataset {

struct BuildOptions {
  std::string out_dir;
  int jobs = 0;              // worker threads; 0 = all cores
  int shard_index = 1;       // K of --shard K/N, 1-based
  int shard_count = 1;       // N
  bool card = true;          // write the card (figures need python3 + matplotlib)
  bool progress = true;
  std::string created_by = "fingertrack";
  void validate() const;     // throws InputError("--shard", ...) / ("--jobs", ...)
};

struct TakeReport {
  std::string name, subject, split;
  bool built = false;        // false: up to date (skipped) or another shard's
  bool mine = true;          // in this shard
  int64_t frames = 0, valid_frames = 0;
  double seconds = 0.0;      // wall time of its import + fusion (0 when skipped)
  double marker_rms_mm = 0.0;
};

struct BuildSummary {
  std::string out_dir, manifest_path;
  std::vector<TakeReport> takes;
  int built = 0, skipped = 0;
  int calibrations = 0;      // calibration solves run
  double calibration_s = 0.0;
  double wall_s = 0.0;
  bool finalized = false;    // manifest (+ card) written or up to date
  bool card = false;
  std::string to_text() const;
};

// Parses the recipe first and refuses a bad one before writing anything.
BuildSummary build_dataset(const Recipe& recipe, const BuildOptions& options);

// Copies the takes built in `shard_dirs` into options.out_dir (those already there with
// the right key stay), then writes the manifest and the card. Every take of the recipe
// must be built by some shard, with the key the recipe gives it now.
BuildSummary merge_dataset(const Recipe& recipe, const std::vector<std::string>& shard_dirs,
                           const BuildOptions& options);

// 64-bit FNV-1a of a file's bytes, as 16 hex digits (InputError when it cannot be read).
std::string file_hash(const std::string& path);
std::string text_hash(const std::string& text);

}  // namespace fingertrack::dataset
