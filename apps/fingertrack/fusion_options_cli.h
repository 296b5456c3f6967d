#pragma once
// One binding of the fusion's options (fusion::FusionOptions, in the units a user speaks:
// mm, degrees) to command-line options, shared by `fuse` and `model fit`.
#include <CLI/CLI.hpp>
#include <string>

#include "fingertrack/fusion/options.h"

namespace fingertrack::cli {

struct FusionOptionsCli {
  double marker_sigma_mm, glove_sigma_deg, marker_loss_mm;
  std::string solver, scale_mode;
  int iterations, calib_frames;
  bool no_calibration = false, no_compare = false, no_offset = false, no_pose = false;
  FusionOptionsCli();  // defaults from FusionOptions
  fusion::FusionOptions options() const;  // validated
};

// Adds --marker-sigma-mm, --glove-sigma-deg, --marker-loss-mm, --scale-mode,
// --calib-frames and --no-calibration-pose, and unless `calibration_only` also --solver,
// --iterations, --no-calibration, --no-compare and --no-offset (o must outlive the parse).
void add_fusion_options(CLI::App* app, FusionOptionsCli* o, bool calibration_only = false);

}  // namespace fingertrack::cli
