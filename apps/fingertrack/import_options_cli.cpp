#include "import_options_cli.h"

namespace fingertrack::cli {

void add_import_options(CLI::App* app, std::string* mapping_path, io::MarkerFileOptions* o) {
  app->add_option("--map,--mapping", *mapping_path,
                  "Mapping config (TOML) naming which recording marker feeds each model marker "
                  "(default: the recording's names are the model's)");
  app->add_option("--units", o->units, "Units of a CSV marker table: mm, cm or m (default m)");
  app->add_option("--marker-rate", o->rate_hz,
                  "Frame rate (Hz) of a marker table without a time column / FREQUENCY");
  app->add_flag("--ignore-unknown-columns", o->ignore_unknown_columns,
                std::string("CSV: skip columns that are neither time, frame nor a marker coordinate; "
                            "coordinate columns are ") +
                    io::kCsvColumnForms);
  app->add_flag("--strict", o->strict,
                "Refuse a file cut short: a C3D or TSV holding fewer frames than its header announces, a "
                "TSV or CSV whose last row is partial (default: read the complete frames, with a warning)");
}

bool import_options_given(const std::string& mapping_path, const io::MarkerFileOptions& o) {
  return !mapping_path.empty() || !o.units.empty() || o.rate_hz != 0.0 || o.ignore_unknown_columns ||
         o.strict;
}

}  // namespace fingertrack::cli
