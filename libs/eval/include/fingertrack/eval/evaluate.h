#pragma once
// `fingertrack evaluate`: the model (through the runtime's Tracker), the classical baselines
// and, when the dataset has the reference layout, the reference's own pretrained models, all
// through the same seeded occlusion scenarios on a dataset split; then a report.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fingertrack/eval/pca_filler.h"
#include "fingertrack/eval/runner.h"
#include "fingertrack/occlusion/scenario.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/tracker.h"

namespace fingertrack::eval {

// Reads a model path that is not a reference folder. eval does not train, so it reads model
// files only (load_model_file) unless its caller gives more: the CLI gives learn's
// load_model_path, which also reads a training run folder.
using ModelLoader = std::function<runtime::ModelBundle(const std::string& path)>;

// --model, --compare and a report's model: a folder with the reference's .bin files (read
// with the dataset's hand model, load_reference_bundle), else load(path) (empty: model files
// only). source (may be null): "reference pretrained .bin models", "training run" (a folder) or
// "model file". Throws InputError for a path that is not there.
runtime::ModelBundle load_any_model(const std::string& path, const ModelLoader& load, const std::string& hand_model_text,
                           std::string* source, std::vector<std::string>* notes);

struct EvaluateOptions {
  std::string model;       // run directory, model .pt, or a folder with the reference .bin files
  // How model and compare are read (load_any_model); empty = model files and reference
  // folders only, the CLI adds training run folders.
  ModelLoader load_model;
  // More models (run directories or model .pt of the same layout) scored side by side as rows
  // "<name> (<marker net kind>, tracker)" and "... no temporal offsets)", named by their run
  // folder or file (compare_label); MethodResult::model numbers them from 2.
  std::vector<std::string> compare;
  std::string dataset;     // manifest file or its folder: the in-distribution data
  // Datasets of unfamiliar motion (prior shift; the model's marker / joint layout), scored on
  // the same split by the same methods (their train splits are never used: the PCA baseline
  // is fitted on `dataset`'s). The report compares "in distribution" (`dataset`) with
  // "shifted" (each set, and pooled over them).
  std::vector<std::string> shifted;
  std::string out_dir;     // report folder: created, or existing and empty
  // Scenario names (occlusion/scenario.h); empty = the default set (default_scenarios()).
  std::vector<std::string> scenarios;
  uint64_t seed = 1;
  std::string split = "test";
  std::string angles = "auto";  // joint truth: auto | truth | fused
  // Folder with the reference's marker_model.bin, joint_model.bin, hand.csv: evaluated as an
  // external row when the dataset has its marker layout. "" = skip.
  std::string reference_dir;
  int threads = 2;              // methods run in parallel (each single-threaded)
  int ma_window = 20;           // moving-average baseline window (frames)
  bool ik = true;               // markers-only IK joint baseline
  bool ik_calibrate = true;
  bool figures = true;          // run the plotting script (PNG)
  std::string plot_script;      // default: default_plot_script()
  std::string python = "/usr/bin/python3";
  // The runtime configuration being evaluated: the model row runs with it, the ablation rows
  // (no temporal offsets, no post-processing) and the reference row start from it.
  runtime::TrackerOptions tracker;
  PcaOptions pca;               // alignment_markers are taken from the model
  occlusion::ScenarioOptions scenario;  // seed is overwritten by `seed`; recorded_shifts by:
  // Scenario `recorded`: replays of each session, each with its own time shift, scores pooled.
  // 0 = per dataset, enough replays for kRecordedMinSamples hidden samples (marker-frames), at
  // most kRecordedMaxShifts: the score is dominated by a few long gaps, and a short take may
  // have one.
  int recorded_shifts = 0;
  static constexpr int kRecordedMinSamples = 10000, kRecordedMaxShifts = 64;
  RunOptions run;
  bool quiet = false;           // no progress line
  bool force = false;           // write into an existing non-empty out_dir
  bool view = false;            // also view.html: the worst windows of each scenario (eval/view.h)
  // Throws InputError("evaluate options", ...) naming the field, its value and the rule.
  void validate() const;
};

// reference-mix, per-frame-k1..k4, none, temporal-0-3s, recorded.
std::vector<std::string> default_scenarios();
// The reference models among the data files (data_file("reference/pavllo2018"), see
// core/data_files.h), or "" when they are not there.
std::string default_reference_dir();
// data_file("scripts/plot_report.py").
std::string default_plot_script();

// "gru" for runs/gru or runs/gru/, "ref.pt" for models/ref.pt: how a compared model's rows are
// named.
std::string compare_label(const std::string& path);

struct EvaluatedDataset {
  std::string path;         // as given
  std::string name;         // its folder's name (the report's label; the path when two share one)
  bool shifted = false;     // a --shifted set
  std::vector<std::string> sessions;
  int64_t frames = 0, complete_frames = 0;
  // Scenario `recorded`: the split's recorded gaps (runs of frames one marker was not
  // seen), their frames, and how many times each session was replayed (0 = not evaluated).
  int64_t recorded_gaps = 0, recorded_samples = 0;
  int recorded_shifts = 0;
};

struct EvaluationSummary {
  std::string model, model_source, dataset, split;
  uint64_t seed = 1;
  std::vector<std::string> scenarios;       // evaluated
  occlusion::ScenarioOptions scenario_options;  // what their masks were drawn with
  std::vector<std::string> sessions;        // evaluated sessions
  int64_t frames = 0, complete_frames = 0;  // per pass over the split
  std::string angle_source;
  std::string tracker_settings;             // the evaluated TrackerOptions, one line
  // [0] = dataset (in distribution), then the shifted sets; sessions / frames above are [0]'s.
  std::vector<EvaluatedDataset> datasets;
  std::vector<MethodResult> results;        // every (dataset, scenario, method), dataset order
  std::vector<std::string> notes;           // skipped rows and why, calibration, PCA fit...
  std::vector<std::string> files;           // written, relative to out_dir
  double seconds = 0.0;
};

// The reference's pretrained models with the dataset's hand model for post-processing when
// it fits (markers and joints in the reference order), else without one (a note says why).
runtime::ModelBundle load_reference_bundle(const std::string& dir, const std::string& hand_model_text,
                                  std::vector<std::string>* notes);

// Runs the evaluation and writes the report. Throws InputError for bad input (model and
// dataset layouts that differ, no complete frames, unknown scenario, non-empty output folder)
// before anything is written.
EvaluationSummary run_evaluation(const EvaluateOptions& options);

// "temporal offsets on (re-entry decay 0.25 m/s, cap 0.1 m, held while hidden), finger
// post-processing on": what the model row ran with, for the report.
std::string describe(const runtime::TrackerOptions& o);

}  // namespace fingertrack::eval
