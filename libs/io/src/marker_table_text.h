#pragma once
// Private to the marker-table readers: lines, fields, cells and the shared data-row loop.
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "fingertrack/io/recording.h"

namespace fingertrack::io::table {

struct Line {
  std::string_view text;  // without the line terminator ('\r' removed)
  int number = 0;         // 1-based
};

// Splits on '\n', dropping '\r' before it and a leading UTF-8 byte order mark.
std::vector<Line> split_lines(std::string_view text);
void split_fields(std::string_view line, char delimiter, std::vector<std::string_view>* out);
std::string_view trim(std::string_view s);
// Removes one pair of surrounding double quotes (after trimming).
std::string_view unquote(std::string_view s);
bool iequals(std::string_view a, std::string_view b);
bool is_blank(std::string_view s);

enum class Cell { kNumber, kMissing, kNotFinite, kBad };
// Empty, "nan" and "null" (any case) are missing; a number parses exactly (C locale).
Cell parse_cell(std::string_view s, double* value);

// A coordinate column (kCsvColumnForms: "<name> X", "<name>-x", "<name>[X]", ...) -> name
// and axis (0, 1, 2).
bool split_coordinate_column(std::string_view column, std::string* name, int* axis);

// Metres per unit for "mm", "cm", "m" (0 for anything else).
double metres_per_unit(const std::string& units);

// Which column holds what; -1 = absent.
struct Layout {
  int frame_col = -1;
  int time_col = -1;
  std::vector<std::string> names;         // markers in column order
  std::vector<std::array<int, 3>> cols;   // their X, Y, Z columns
  std::vector<std::string> column_names;  // for messages ("thumb_tip Y"); may be empty
  int width = 0;                          // fields per row

  // Records column `col` as coordinate `axis` of marker `name` (a new marker goes last).
  // Throws InputError(where, ...) when that coordinate already has a column.
  void add_coordinate(const std::string& name, int axis, int col, const std::string& where);
  // Throws InputError(where, ...) naming the first marker that lacks an X, Y or Z column.
  void check_complete(const std::string& where) const;
};

struct RowOptions {
  char delimiter = '\t';
  double metres_per_unit = 0.001;
  bool zero_is_missing = false;
  double rate_hz = 0.0;  // used for time when the layout has no time column
  // A last row with fewer fields than the layout (a file cut short) is an error, or (false)
  // left out with a warning when other rows precede it.
  bool strict = true;
};

// Reads every non-blank line of `lines` from index `first` as one frame. A row may carry
// one extra empty trailing field. Fills rec.names / p / visible / time; rec.rate_hz must
// be set when the layout has no time column. Returns whether a cut last row was left out.
bool read_rows(const std::vector<Line>& lines, size_t first, const Layout& layout,
               const RowOptions& options, const std::string& source, MarkerRecording* rec);

}  // namespace fingertrack::io::table
