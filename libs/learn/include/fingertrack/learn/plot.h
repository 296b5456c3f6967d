#pragma once
// Training-curve figures through scripts/plot_training.py (python3 + matplotlib). Plotting
// fails soft: a missing interpreter, matplotlib or script gives a warning, never an error.
#include <string>

#include "fingertrack/learn/train_options.h"

namespace fingertrack::learn {

// scripts/plot_training.py among the data files (core/data_files.h).
std::string default_plot_script();
// configs/train/reference.toml among the data files (the config used when none is given).
std::string default_train_config();

// Plots `csv_path` (a trainer log.csv) into `png_path` (written atomically). Returns true
// when the figure was written; otherwise logs a warning saying why and returns false.
bool plot_training_curve(const OutputOptions& options, const std::string& csv_path,
                         const std::string& png_path, const std::string& title);

}  // namespace fingertrack::learn
