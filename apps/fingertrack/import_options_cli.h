#pragma once
// One binding of how marker recordings are read (io's MarkerFileOptions) and mapped onto the
// model (--map) to command-line options, shared by every command that imports recordings
// (`fuse --markers`, `track --in REC`, `model fit`), so all speak of the same settings.
#include <CLI/CLI.hpp>
#include <string>

#include "fingertrack/io/marker_table.h"

namespace fingertrack::cli {

// Adds --map (alias --mapping), --units, --marker-rate, --ignore-unknown-columns and
// --strict, writing straight into *mapping_path and *options (which must outlive the parse).
void add_import_options(CLI::App* app, std::string* mapping_path, io::MarkerFileOptions* options);

// Whether any of those options was given (commands refuse them for inputs that are not
// marker recordings).
bool import_options_given(const std::string& mapping_path, const io::MarkerFileOptions& options);

}  // namespace fingertrack::cli
