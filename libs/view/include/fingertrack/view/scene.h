#pragma once
// What a session viewer page shows (viewer/README.md): clips of frames, each with the
// markers (seen, hidden from the tracker, filled by the model), the skeleton of every angle
// source the data has (truth, fused, glove-only, predicted) as bone joint positions from the
// hand model's forward kinematics, the wrist frame of each source and per-frame error series.
// Everything in metres, radians and seconds; the page converts to cm / deg for display.
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "fingertrack/io/session.h"

namespace fingertrack::view {

// Per frame and marker, a combination of these bits.
enum MarkerFlag : uint8_t {
  kSeen = 1,         // observed (the tracker saw it)
  kHiddenTruth = 2,  // hidden from the tracker by an occlusion scenario, yet recorded:
                     // ViewClip::p_W holds the recorded position (the truth)
  kFilled = 4,       // the model's estimate is in ViewClip::filled_p_W
};

struct SkeletonSource {
  std::string name;                 // "truth", "fused", "glove-only", "predicted", ...
  std::string kind;                 // truth | fused | glove | predicted (the page's colours)
  std::vector<float> joints_p_W;    // [T, B, 3] bone joint positions; empty = no skeleton
                                    // (no hand model, or a marker-only model: wrist only)
  std::vector<float> X_WH;          // [T, 7] wrist pose, position + (w, x, y, z); NaN = unknown
};

struct ErrorSeries {
  std::string name;                 // "predicted vs truth: joint angles (RMS)"
  std::string unit;                 // "deg" or "cm"
  std::string source;               // SkeletonSource::name it scores, or "markers"
  std::vector<float> values;        // [T] in `unit`; NaN = undefined in that frame
};

struct ViewClip {
  std::string name;                 // selector label, e.g. "S4_t1" or "temporal-0-3s: worst markers"
  std::string description;          // one line: file, frames, time range
  std::string anchor;               // page URL hash selecting this clip ("" = none)
  double source_fps = 0.0;          // frame rate of the data
  int stride = 1;                   // every stride-th source frame is kept (decimation)
  int64_t first_source_frame = 0;   // source frame of clip frame 0
  std::string up_axis = "z";        // world up axis: "y" or "z"

  std::vector<double> time;         // [T] seconds (the session's /time)
  std::vector<std::string> marker_names;  // M
  std::vector<float> p_W;           // [T, M, 3] recorded positions, NaN where unknown
  std::vector<float> filled_p_W;    // [T, M, 3] model estimates; empty = none in this clip
  std::vector<uint8_t> marker_flags;  // [T, M] MarkerFlag bits

  std::vector<std::string> bone_names;  // B: the skeleton of the clip's hand model
  std::vector<int> bone_parent;         // B, -1 for the root
  std::vector<SkeletonSource> sources;
  std::vector<ErrorSeries> series;
  int default_series = -1;          // plotted when the clip opens (-1 = the first)
  int64_t first_frame = 0;          // shown when the clip opens
  std::vector<std::string> notes;   // what is missing and why, decimation

  int64_t num_frames() const { return int64_t(time.size()); }
  int num_markers() const { return int(marker_names.size()); }
  int num_bones() const { return int(bone_names.size()); }
  // Index of the named source / bone / marker, -1 when absent.
  int source_index(const std::string& name) const;
  int bone_index(const std::string& name) const;
  int marker_index(const std::string& name) const;
  // Throws InternalError when the arrays do not have the sizes above.
  void check() const;
};

struct ClipOptions {
  // Time range on the session's /time, [start_s, end_s); NaN = open.
  double start_s = std::numeric_limits<double>::quiet_NaN();
  double end_s = std::numeric_limits<double>::quiet_NaN();
  // More frames than this are decimated to every N-th (the smallest N that fits); the error
  // series then hold the largest value of each N frames, so a spike is never lost.
  int64_t max_frames = 36000;
  bool glove_only = true;           // glove-only angles from /imu (model mountings)
  std::string up_axis = "z";
  // Throws InputError("view options", ...) naming the field, its value and the rule.
  void validate() const;
};

// A clip from a session file's contents: `base` is any session (markers only, with truth,
// fused, glove, or a `track --h5` output); `prediction` (may be null) a `track --h5` output
// of the same recording (same frames and times), whose predicted pose and filled markers are
// added, markers seen in `base` but hidden in it marked kHiddenTruth. Sources:
//  - truth (/truth), fused (/fused, its valid frames), glove-only (/imu through the hand
//    model's sensor mountings, placed at the fused or true wrist pose), predicted (/pred);
//  - skeletons from the session's own hand model (HandModel::forward_kinematics); without
//    one (or with a marker-only model's output) only the wrist frame and a note.
// Error series against the truth, else the fused angles: joint angle RMS (deg) and mean
// joint position error (cm) of each other source, the filled markers against the recorded
// ones (cm RMS over the hidden samples), and the fusion's marker residual when present.
// Throws InputError naming `where` when the prediction does not fit the base (frames, times,
// markers) or the time range holds no frame.
ViewClip clip_from_session(const io::Session& base, const io::Session* prediction, const std::string& where,
                           const ClipOptions& options = {});

}  // namespace fingertrack::view
