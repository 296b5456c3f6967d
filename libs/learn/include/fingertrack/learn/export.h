#pragma once
// From a training run to the runtime's model: the best checkpoints of both networks with
// their normalization, and the run's metadata (marker / joint names, template, alignment
// markers, hand model text, training config text, dataset). Torch-free header.
#include <string>

#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::learn {

// Reads RUN/run.toml, RUN/config.toml, RUN/hand_model.toml, RUN/dataset_manifest.toml and
// the best.pt of every model the run trained. A run trained with --model marker gives a
// marker-only bundle (no joint net, no joint names: ModelBundle::has_joints() is false); a
// run without a marker predictor is refused. Throws InputError naming the file for a
// missing or inconsistent part (e.g. a model the run has not finished). The result is
// validated (ModelBundle::validate); created_by is left for the caller.
runtime::ModelBundle bundle_from_run(const std::string& run_dir);

// "" for a run whose every model finished training; otherwise what its model file would
// lack, one sentence naming the run ("has not finished training (...): ..."): an
// interrupted run's best checkpoint so far, without the classical blend fitted at the end.
std::string unfinished_run_note(const std::string& run_dir);

// A model from a path the user gives: a training run folder (bundle_from_run) or a model
// file (load_model_file). What the CLI hands eval as its ModelLoader (eval/evaluate.h).
// Warns (unfinished_run_note) when the run has not finished.
runtime::ModelBundle load_model_path(const std::string& path);

}  // namespace fingertrack::learn
