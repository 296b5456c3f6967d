#pragma once
// One binding of the runtime's TrackerOptions to command-line options, shared by `track`
// (which runs them) and `evaluate` (which measures them), so both speak of the same settings.
#include <CLI/CLI.hpp>

#include "fingertrack/runtime/tracker.h"

namespace fingertrack::cli {

// Adds --offset-decay, --offset-cap, --max-gap, --decay-while-occluded, --no-offsets,
// --no-postprocess, the outlier options (--alignment-tolerance, --reach-tolerance,
// --no-outlier-rejection) and --weight-precision, writing straight into *options (which must
// outlive the parse).
void add_tracker_options(CLI::App* app, runtime::TrackerOptions* options);

}  // namespace fingertrack::cli
