#pragma once
// Marker tables: Qualisys TSV exports and generic CSV, read into a MarkerRecording
// (metres, NaN + invisible where missing), and CSV written back. Errors name file:line
// and the column.
//
// Qualisys TSV (QTM "3D data" export): header lines "KEY<tab>value..." (NO_OF_FRAMES,
// FREQUENCY, NO_OF_MARKERS, MARKER_NAMES, optional TRAJECTORY_TYPES, EVENT, ...), then
// either a column header "Frame Time <m> X <m> Y <m> Z ..." or, in older exports, none
// (the data width tells whether Frame and Time columns are present). Millimetres.
// Missing values: an empty cell, "nan" or "null" (any case); a marker at exactly (0, 0, 0)
// too, as older QTM versions write gaps that way.
//
// CSV: one header row with a column per marker coordinate (all three axes per marker), an
// optional time column and an optional frame column; one row per frame. A coordinate
// column is the marker name, a separator and the axis letter (either case): kCsvColumnForms
// lists them ("Marker1 X", "Marker1_X", "Marker1.X", "Marker1:X", "Marker1-X",
// "Marker1/X", "Marker1[X]", "Marker1(X)"). Cells may be quoted, but quoted delimiters are
// not supported. Empty, "nan" and "null" cells are missing. Lines starting with '#' before
// the header are comments.
#include <string>

#include "fingertrack/io/recording.h"

namespace fingertrack::io {

// The accepted coordinate-column forms, for messages and --help.
inline constexpr const char* kCsvColumnForms =
    "'<marker> X', '<marker>_X', '<marker>.X', '<marker>:X', '<marker>-X', '<marker>/X', "
    "'<marker>[X]' or '<marker>(X)' (x/y/z in either case)";

struct QualisysTsvOptions {
  bool zero_is_missing = true;  // (0, 0, 0) is a gap (QTM convention)
  std::string units = "mm";     // "mm", "cm" or "m"; QTM writes millimetres
  double rate_hz = 0.0;         // > 0 overrides FREQUENCY (needed when it says EXT)
  // Refuse a cut file: a last row with fewer fields than the others, or fewer rows than
  // NO_OF_FRAMES. Default: read the complete rows, with a warning (as C3D).
  bool strict = false;
  // Throws InputError("QualisysTsvOptions", ...) naming the field, value and rule.
  void validate() const;
};

MarkerRecording read_qualisys_tsv(const std::string& path, const QualisysTsvOptions& options = {});
MarkerRecording qualisys_tsv_from_string(const std::string& text, const std::string& source,
                                         const QualisysTsvOptions& options = {});

struct CsvReadOptions {
  char delimiter = 0;           // 0: detect from the header row (tab, then ';' or ',')
  std::string units = "m";      // "mm", "cm" or "m"
  double rate_hz = 0.0;         // 0: derived from the time column (mean frame spacing)
  std::string time_column;      // "": detect "time", "t", "time_s", "time (s)", "timestamp"
  bool zero_is_missing = false; // also treat exactly (0, 0, 0) as missing
  bool ignore_unknown_columns = false;  // default: a column that is neither time, frame nor
                                        // a marker coordinate is an error
  // Refuse a last row with fewer fields than the header (a file cut short); default: read
  // the complete rows before it, with a warning.
  bool strict = false;
  void validate() const;
};

MarkerRecording read_marker_csv(const std::string& path, const CsvReadOptions& options = {});
MarkerRecording marker_csv_from_string(const std::string& text, const std::string& source,
                                       const CsvReadOptions& options = {});

struct CsvWriteOptions {
  char delimiter = ',';         // ',', ';' or '\t'
  void validate() const;
};

// Columns "time,<name>.x,<name>.y,<name>.z,..." in metres, shortest exact float text,
// missing markers as empty cells. Writes atomically.
void write_marker_csv(const std::string& path, const MarkerRecording& rec,
                      const CsvWriteOptions& options = {});
std::string marker_csv_to_string(const MarkerRecording& rec, const CsvWriteOptions& options = {},
                                 const std::string& where = "csv");

// What a command line (or a dataset recipe) can say about a marker file that the file
// itself may not. One struct for every command that reads marker files.
struct MarkerFileOptions {
  // Not an aggregate: GCC 12 warns (-Wmaybe-uninitialized, a false positive) on `{}`
  // temporaries of structs holding this one.
  MarkerFileOptions() {}
  std::string units;    // CSV: "mm", "cm" or "m"; "" = CsvReadOptions' default (m)
  double rate_hz = 0.0; // CSV without a time column, TSV without FREQUENCY; 0 = from the file
  bool ignore_unknown_columns = false;  // CSV: skip columns that are not time/frame/coordinate
  // Refuse a file cut short: a C3D or Qualisys TSV holding fewer frames than its header
  // announces, a TSV or CSV whose last row is partial (default: read the complete frames,
  // with a warning).
  bool strict = false;
  // Throws InputError("marker file options", ...) naming the field, value and rule.
  void validate() const;
};

// Chooses the reader by extension (case-insensitive): .c3d, .tsv (Qualisys), .csv. C3D
// carries its own units and rate, so units and rate apply to the tables only; units and
// ignore_unknown_columns to CSV only.
MarkerRecording read_marker_file(const std::string& path, const MarkerFileOptions& options = {});

}  // namespace fingertrack::io
