#pragma once
// Session viewer pages (view/page.h) of what evaluation and tracking produce:
// `fingertrack view INPUT...` (sessions, `track --h5` outputs, evaluate report folders) and
// `evaluate --view` (the worst windows of each scenario, the hidden markers marked).
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/eval/dataset.h"
#include "fingertrack/eval/evaluate.h"
#include "fingertrack/occlusion/scenario.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/view/page.h"
#include "fingertrack/view/scene.h"

namespace fingertrack::eval {

struct WorstWindowOptions {
  double window_s = 4.0;  // length of each window, seconds
  void validate() const;  // window_s in [0.1, 600]
};

// For every scenario (masks[i] belongs to scenario_names[i], one mask per sequence of the
// split, only the first replay used when there are more; an empty masks[i] skips it), the
// model's tracker is replayed on each session under the scenario's mask and two windows are
// kept: the one of the split holding the largest sum of squared hidden-marker errors (what
// weighs most in the scenario's marker RMSE) and the one holding the largest sum of squared
// joint-angle errors (when the model predicts angles and the split has them). Each becomes a clip of the session (truth / fused skeletons,
// glove, markers) with the prediction: markers the scenario hid marked kHiddenTruth beside
// their filled estimates. `split_name` and `split.manifest_path` locate the session files
// again (their /truth/X_WH, /fused, /imu). Each clip opens on the frame where its error
// peaks. Notes say which windows could not be made and why.
struct WorstWindows {
  std::vector<view::ViewClip> clips;  // per scenario: its marker window, then its joint window
  int first = 0;                      // the marker window with the largest RMSE (the page opens on it)
};
WorstWindows worst_window_clips(const runtime::ModelBundle& bundle, const runtime::TrackerOptions& tracker, const LoadedSplit& split,
                                const std::string& split_name, const std::vector<std::string>& scenario_names,
                                const std::vector<std::vector<occlusion::OcclusionMask>>& masks,
                                const WorstWindowOptions& options, std::vector<std::string>* notes);

// The `evaluate --view` hook: worst_window_clips of the evaluation written as
// out_dir/view.html; adds the file and a note linking it to *sum. A page that cannot be made
// (three.js missing) is a note, not a failed evaluation.
void write_evaluation_view(const EvaluateOptions& options, const runtime::ModelBundle& bundle, const LoadedSplit& split,
                           const std::vector<std::vector<occlusion::OcclusionMask>>& masks, EvaluationSummary* sum);

struct ViewOptions {
  // Session files (.h5: a session, a `track --h5` output: a track output right after the
  // session it was made from joins that session's clip) or evaluate report folders.
  std::vector<std::string> inputs;
  std::string out;                        // the page, e.g. view.html
  bool force = false;                     // replace an existing out
  view::ClipOptions clip;                 // time range, decimation, up axis (sessions)
  view::PageOptions page;
  // Report folders: the report's model replayed on its dataset split (worst windows).
  std::vector<std::string> scenarios;     // empty = every scenario of the report
  WorstWindowOptions windows;
  ModelLoader load_model;                 // reads the report's model (EvaluateOptions::load_model)
  runtime::TrackerOptions tracker;                 // the tracker settings to re-run with
  occlusion::ScenarioOptions scenario;    // mask options (seed: the report's)
  // Throws InputError("view", ...) naming the field, its value and the rule.
  void validate() const;
};

struct ViewSummary {
  std::string out;
  std::vector<std::string> clips;         // names
  view::PageSummary page;
  std::vector<std::string> notes;
  // "wrote view.html: 2 clips, 1800 frames (0.5 min), 2.1 MB (1.2 MB of data, 2.4 MB per minute)".
  std::string text() const;
};

// Reads every input before writing anything; InputError naming the input for a file that
// cannot be read (damaged, not a session, a report whose model or dataset is gone).
ViewSummary make_view(const ViewOptions& options);

}  // namespace fingertrack::eval
