#pragma once
// Training data from a dataset manifest: the usable frames of the train and val sessions,
// in object space, in contiguous float arrays (the trainer wraps them as tensors without
// copying). Torch-free.
//
// A frame is usable when every marker is visible with finite coordinates, its target
// angles are finite, its fused frame is valid (targets = "fused"), and the markers align
// on the alignment markers. With targets = "none" (TargetSource::kNone, a marker-only dataset: no /fused or
// /truth needed) only the markers count and no angles are kept: such a dataset trains the
// marker predictor only. Stored per frame:
//   markers_O: the complete markers aligned on the ALIGNMENT markers (the joint predictor
//              input, DESIGN.md). The marker predictor re-aligns them on whichever markers
//              its augmentation leaves visible (alignment is rigid, so re-aligning these
//              equals re-aligning the world positions).
//   angles:    the targets, radians.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "fingertrack/learn/train_options.h"

namespace fingertrack::io {
struct Session;
}

namespace fingertrack::learn {

struct SplitData {
  std::string name;                // "train" / "val"
  int64_t frames = 0;
  std::vector<float> markers_O;    // [frames, 3M]
  std::vector<float> angles;       // [frames, J]; empty when targets = "none"
  std::vector<int32_t> session;    // [frames] index into TrainingSet::sessions
};

// A recorded visibility pattern (M bytes, 1 = visible) and how many frames had it.
struct VisibilityPattern {
  std::vector<uint8_t> visible;
  int64_t frames = 0;
};

struct SessionUsage {
  std::string name;                // session attribute
  std::string path;
  std::string subject;
  std::string split;
  // The manifest entry's time range on the session's /time ([start_s, end_s), NaN = open).
  double start_s = std::numeric_limits<double>::quiet_NaN();
  double end_s = std::numeric_limits<double>::quiet_NaN();
  int64_t frames = 0;              // in the file (in its time range)
  int64_t used = 0;                // usable frames kept (after stride)
  int64_t occluded = 0;            // left out: a marker missing or non-finite
  int64_t invalid = 0;             // left out: /fused/valid = 0
  int64_t bad_target = 0;          // left out: non-finite target angles
  int64_t bad_alignment = 0;       // left out: degenerate alignment markers
};

struct TrainingSet {
  std::string name;                // manifest name
  std::string manifest_path;
  std::string manifest_text;
  TargetSource targets = TargetSource::kFused;
  bool has_angles() const { return targets != TargetSource::kNone; }
  // Layout (shared by every session).
  std::string hand = "left";
  std::vector<std::string> marker_names;
  std::vector<std::string> joint_names;
  std::vector<int> alignment_markers;
  Eigen::Matrix3Xf template_H;     // 3 x M rest-pose markers (object space)
  std::string hand_model_text;

  SplitData train, val;
  std::vector<VisibilityPattern> train_visibility;  // from every frame of the train sessions
  std::vector<SessionUsage> sessions;

  int num_markers() const { return int(marker_names.size()); }
  int num_joints() const { return int(joint_names.size()); }
  // Layout plus per-session usage: resume refuses a dataset whose fingerprint changed.
  std::string fingerprint() const;
  // Multi-line human summary (frames per split, what was left out and why).
  std::string describe() const;
};

// `path`: a manifest file or a folder holding manifest.toml. Throws InputError for: a
// missing file; an empty train or val split; sessions with different marker / joint
// layouts (naming the odd session); a session without /fused (targets = "fused"; naming
// it); a split without usable frames.
TrainingSet load_training_set(const std::string& path, const DataOptions& options);

// The same from sessions in memory (tests, benchmarks): `splits[i]` is "train", "val" or
// "test" (test sessions are checked but not kept). `where` names the source in errors.
TrainingSet make_training_set(const std::vector<const io::Session*>& sessions,
                     const std::vector<std::string>& splits, const DataOptions& options,
                     const std::string& where);

}  // namespace fingertrack::learn
