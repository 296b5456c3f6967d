#pragma once
// A dataset recipe (datasets/<name>/dataset.toml): the takes of a lab, each a marker file
// (+ optional glove BVH) of one subject, with its hand model, mapping, split and optional
// time range; or a simulator scenario. Paths are relative to the recipe's folder. The
// format is documented in datasets/TEMPLATE/dataset.toml.
//
// read_recipe checks everything that needs no import: known keys, files that exist,
// subjects that are declared, unique take names, splits, time ranges (ordered, and two
// takes of one marker file may not overlap), and leakage (a subject in train and test
// unless allow_subject_overlap). Errors are InputError("<recipe>:<line>", "'<key>' ...").
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "fingertrack/fusion/options.h"

namespace fingertrack::dataset {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct TakeSpec {
  std::string name;          // output session name (sessions/<name>.h5); unique
  std::string markers;       // marker file (.c3d, .csv, .tsv), resolved path; or
  std::string session;       // an existing session file (simulated recipes), resolved path
  std::string glove;         // optional BVH, resolved path
  std::string subject;
  std::string split;         // train | val | test
  std::string hand;          // hand model config, resolved ("" with `session`: the stored one)
  std::string map;           // optional mapping config; "" = model names as recorded
  std::string units;         // marker table units ("" = reader default)
  double marker_rate = 0.0;  // table rate when the file has none
  double fps = 0.0;          // session rate; 0 = the marker rate
  double offset_ms = kNaN;   // glove -> marker clock offset; NaN = estimated
  double start_s = kNaN, end_s = kNaN;            // range on the marker file's clock; NaN = all
  double pose_begin_s = kNaN, pose_end_s = kNaN;  // calibration pose, marker file clock
  std::string where;         // "<recipe>:<line>" of the take, for messages
  std::string key;           // "takes[i]"
  bool has_range() const { return !std::isnan(start_s) || !std::isnan(end_s); }
};

struct SubjectSpec {
  std::string name;
  std::string hand;          // default hand model of the subject's takes, resolved
};

struct SimulateSpec {
  std::string scenario;      // simulator scenario config, resolved
  double minutes = kNaN;     // train minutes (val / test in proportion); NaN = the scenario's
  int64_t seed = -1;         // -1 = the scenario's
};

enum class CalibrationScope {
  kSubject,       // "subject": one calibration per subject over all of its takes (default)
  kTake,          // "take": each take calibrated alone (what `fuse` does)
  // "subject-train": one calibration per subject over its train takes, applied to its val and
  // test takes too, so held-out frames shape no train take's ground truth. A subject without
  // a train take (held out whole) is calibrated over all of its takes.
  kSubjectTrain,
};
const char* to_string(CalibrationScope scope);

struct Recipe {
  std::string path, dir;     // the recipe file and its folder
  std::string name, description;
  bool allow_subject_overlap = false;  // a subject in both train and test
  CalibrationScope calibration = CalibrationScope::kSubject;
  fusion::FusionOptions fusion;        // [fusion] section over FusionOptions' defaults
  std::string fusion_key;              // canonical text of the [fusion] section (hashing)
  std::vector<SubjectSpec> subjects;
  std::vector<TakeSpec> takes;         // in recipe order
  bool simulated = false;
  SimulateSpec simulate;

  const SubjectSpec* subject(const std::string& name) const;
};

// `path` is dataset.toml or the folder holding it.
Recipe read_recipe(const std::string& path);
Recipe parse_recipe(const std::string& text, const std::string& path);

}  // namespace fingertrack::dataset
