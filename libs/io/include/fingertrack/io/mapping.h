#pragma once
// Mapping config: which recording name feeds which hand-model name, for optical markers
// and glove joints / sensors. TOML:
//
//   [markers]                  # recording marker = model marker
//   hand_top = "hand_top"
//   LMIF = "index_tip"
//   ignore = ["right_elbow", "back_*"]   # recording markers left out; '*' matches any text
//
//   [glove]                    # BVH joint = model glove sensor
//   LeftHandIndex1 = "LeftHandIndex1"
//   ignore = ["Hips", "Spine*"]
//
// A missing [markers] / [glove] table means "names are the same in both" (recording names
// the model lacks are then skipped, as there is no table to list them in). Unknown tables
// and values of the wrong type are errors naming the key and the file. Applying a mapping
// checks everything at once and lists ALL problems in one message: recording names
// neither mapped nor ignored, mapped names absent from the recording, targets that are not
// model names, model names nothing maps to, and model names mapped twice.
#include <string>
#include <utility>
#include <vector>

#include "fingertrack/io/recording.h"

namespace fingertrack::io {

struct NameMapping {
  bool present = false;  // the config had this table; absent = identity by name
  std::vector<std::pair<std::string, std::string>> pairs;  // recording -> model, file order
  std::vector<std::string> ignore;                          // patterns, '*' wildcards
  bool ignores(const std::string& recording_name) const;
};

struct RecordingMapping {
  NameMapping markers;
  NameMapping glove;
  std::string source;  // config file it came from
};

RecordingMapping read_mapping(const std::string& path);
RecordingMapping parse_mapping(const std::string& toml_text, const std::string& source);

// For each model name, the index of the recording name feeding it. Throws InputError(where,
// ...) listing every problem (see above). `kind` words the message ("marker", "glove joint").
std::vector<int> resolve_mapping(const NameMapping& mapping, const std::vector<std::string>& recording_names,
                                 const std::vector<std::string>& model_names, const std::string& kind,
                                 const std::string& where);

// The recording reordered and renamed to the model's markers (model order).
MarkerRecording apply_marker_mapping(const MarkerRecording& rec, const RecordingMapping& mapping,
                                     const std::vector<std::string>& model_marker_names);

// The recording's markers source_of[k] as markers names[k] (names.size() == source_of.size());
// source_of[k] < 0 gives a marker never visible (NaN, 0).
MarkerRecording select_markers(const MarkerRecording& rec, const std::vector<int>& source_of,
                               const std::vector<std::string>& names);

// World orientations q_WS of the model's glove sensors, [T, S, 4] (w, x, y, z), from the
// BVH joints the mapping assigns to them (forward through the BVH hierarchy).
std::vector<float> glove_sensor_orientations(const GloveRecording& glove, const RecordingMapping& mapping,
                                             const std::vector<std::string>& model_sensor_names);

// Simple glob: '*' matches any run of characters (also empty); everything else literally.
bool glob_match(const std::string& pattern, const std::string& text);

}  // namespace fingertrack::io
