#pragma once
// From a training run to the runtime's model: the best checkpoints of both networks with
// their normalization, and the run's metadata (marker / joint names, template, alignment
// markers, hand model text, training config text, dataset). Torch-free header.
#include <string>

#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack {

// Reads RUN/run.toml, RUN/config.toml, RUN/hand_model.toml, RUN/dataset_manifest.toml and
// RUN/{marker,joint}/best.pt. Throws InputError naming the file for a missing or
// inconsistent part (e.g. a run trained with --model marker has no joint predictor). The
// result is validated (ModelBundle::validate); created_by is left for the caller.
ModelBundle bundle_from_run(const std::string& run_dir);

}  // namespace fingertrack
