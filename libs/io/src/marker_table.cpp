// Shared pieces of the marker-table readers, and the reader chosen by file extension.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"
#include "fingertrack/io/c3d.h"
#include "fingertrack/io/marker_table.h"
#include "marker_table_text.h"

namespace fingertrack::io {
namespace table {

std::vector<Line> split_lines(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  std::vector<Line> lines;
  lines.reserve(size_t(std::count(text.begin(), text.end(), '\n')) + 1);
  size_t pos = 0;
  int number = 1;
  while (pos < text.size()) {
    size_t e = text.find('\n', pos);
    if (e == std::string_view::npos) e = text.size();
    std::string_view l = text.substr(pos, e - pos);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    lines.push_back({l, number++});
    pos = e + 1;
  }
  return lines;
}

void split_fields(std::string_view line, char delimiter, std::vector<std::string_view>* out) {
  out->clear();
  size_t pos = 0;
  for (;;) {
    const size_t e = line.find(delimiter, pos);
    if (e == std::string_view::npos) {
      out->push_back(line.substr(pos));
      return;
    }
    out->push_back(line.substr(pos, e - pos));
    pos = e + 1;
  }
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::string_view unquote(std::string_view s) {
  s = trim(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = trim(s.substr(1, s.size() - 2));
  return s;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

bool is_blank(std::string_view s) { return trim(s).empty(); }

void Layout::add_coordinate(const std::string& name, int axis, int col, const std::string& where) {
  size_t m = size_t(std::find(names.begin(), names.end(), name) - names.begin());
  if (m == names.size()) {
    names.push_back(name);
    cols.push_back({-1, -1, -1});
  }
  const std::string label = size_t(col) < column_names.size() ? column_names[size_t(col)] : name;
  FT_CHECK_INPUT(cols[m][size_t(axis)] < 0, where, "column ", col + 1, " ('", label,
                 "') repeats a coordinate of marker '", name, "'");
  cols[m][size_t(axis)] = col;
}

void Layout::check_complete(const std::string& where) const {
  for (size_t m = 0; m < names.size(); ++m)
    for (int k = 0; k < 3; ++k)
      FT_CHECK_INPUT(cols[m][size_t(k)] >= 0, where, "marker '", names[m], "' has no ",
                     char('X' + k), " column");
}

Cell parse_cell(std::string_view s, double* value) {
  s = unquote(s);
  if (s.empty() || iequals(s, "nan") || iequals(s, "-nan") || iequals(s, "null")) return Cell::kMissing;
  if (s.front() == '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, *value);
  if (r.ec == std::errc::result_out_of_range) return Cell::kNotFinite;
  if (r.ec != std::errc() || r.ptr != end) return Cell::kBad;
  return std::isfinite(*value) ? Cell::kNumber : Cell::kNotFinite;
}

bool split_coordinate_column(std::string_view column, std::string* name, int* axis) {
  column = unquote(column);
  // "<name>[X]" / "<name>(X)" (blanks allowed inside the brackets and before them).
  if (column.size() >= 4 && (column.back() == ']' || column.back() == ')')) {
    const char open = column.back() == ']' ? '[' : '(';
    const size_t o = column.rfind(open);
    if (o == std::string_view::npos || o == 0) return false;
    const std::string_view inner = trim(column.substr(o + 1, column.size() - o - 2));
    if (inner.size() != 1) return false;
    const char a = char(std::tolower(static_cast<unsigned char>(inner[0])));
    const std::string_view n = trim(column.substr(0, o));
    if (a < 'x' || a > 'z' || n.empty()) return false;
    *name = std::string(n);
    *axis = a - 'x';
    return true;
  }
  if (column.size() < 3) return false;
  const char a = char(std::tolower(static_cast<unsigned char>(column.back())));
  const char sep = column[column.size() - 2];
  if (a < 'x' || a > 'z') return false;
  if (sep != ' ' && sep != '_' && sep != '.' && sep != ':' && sep != '-' && sep != '/') return false;
  const std::string_view n = trim(column.substr(0, column.size() - 2));
  if (n.empty()) return false;
  *name = std::string(n);
  *axis = a - 'x';
  return true;
}

double metres_per_unit(const std::string& units) {
  if (units == "mm") return 1e-3;
  if (units == "cm") return 1e-2;
  if (units == "m") return 1.0;
  return 0.0;
}

bool read_rows(const std::vector<Line>& lines, size_t first, const Layout& layout,
               const RowOptions& options, const std::string& source, MarkerRecording* rec) {
  FT_ASSERT(layout.time_col >= 0 || options.rate_hz > 0, "read_rows needs a time column or a rate");
  const size_t M = layout.names.size();
  rec->names = layout.names;
  std::vector<std::string_view> f;
  // A copy or an export cut short ends in a partial row: without strict, the rows before it.
  size_t end = lines.size();
  while (end > first && is_blank(lines[end - 1].text)) --end;
  bool cut = false;
  if (!options.strict && end > first + 1) {
    split_fields(lines[end - 1].text, options.delimiter, &f);
    if (f.size() == size_t(layout.width) + 1 && is_blank(f.back())) f.pop_back();
    if (f.size() < size_t(layout.width)) {
      core::log_warn(source, ":", lines[end - 1].number, ": the last row has ", f.size(), " of ", layout.width,
                     " fields (the file was cut); reading the complete rows before it (strict refuses such a file)");
      --end;
      cut = true;
    }
  }
  size_t rows = 0;
  for (size_t i = first; i < end; ++i) rows += is_blank(lines[i].text) ? 0 : 1;
  rec->time.clear();
  rec->time.reserve(rows);
  rec->p.clear();
  rec->p.reserve(rows * M * 3);
  rec->visible.clear();
  rec->visible.reserve(rows * M);
  auto column = [&](int c) {
    std::string s = "column " + std::to_string(c + 1);
    if (size_t(c) < layout.column_names.size() && !layout.column_names[size_t(c)].empty())
      s += " ('" + layout.column_names[size_t(c)] + "')";
    return s;
  };
  auto fail = [&](const Line& l, const std::string& msg) {
    throw core::InputError(source + ":" + std::to_string(l.number), msg);
  };
  auto cell_error = [&](const Line& l, int c, std::string_view text, Cell kind) {
    fail(l, column(c) + ": '" + std::string(text.substr(0, 40)) + "' " +
                (kind == Cell::kNotFinite ? "is not a finite number" : "is not a number"));
  };
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  double prev_time = -std::numeric_limits<double>::infinity();
  for (size_t i = first; i < end; ++i) {
    const Line& l = lines[i];
    if (is_blank(l.text)) continue;
    split_fields(l.text, options.delimiter, &f);
    if (f.size() == size_t(layout.width) + 1 && is_blank(f.back())) f.pop_back();
    if (f.size() != size_t(layout.width))
      fail(l, "row has " + std::to_string(f.size()) + " fields; expected " +
                  std::to_string(layout.width) + " (as many as the header / the first row)");
    double v = 0;
    if (layout.frame_col >= 0) {
      const Cell c = parse_cell(f[size_t(layout.frame_col)], &v);
      if (c != Cell::kNumber) cell_error(l, layout.frame_col, f[size_t(layout.frame_col)], c);
    }
    double t = double(rec->time.size()) / options.rate_hz;
    if (layout.time_col >= 0) {
      const Cell c = parse_cell(f[size_t(layout.time_col)], &t);
      if (c != Cell::kNumber) cell_error(l, layout.time_col, f[size_t(layout.time_col)], c);
      if (!(t > prev_time))
        fail(l, column(layout.time_col) + ": time " + std::to_string(t) +
                    " s does not increase after the previous row's " + std::to_string(prev_time) + " s");
      prev_time = t;
    }
    rec->time.push_back(t);
    for (size_t m = 0; m < M; ++m) {
      double x[3];
      bool missing = false;
      for (int k = 0; k < 3; ++k) {
        const int c = layout.cols[m][size_t(k)];
        const Cell kind = parse_cell(f[size_t(c)], &x[k]);
        if (kind == Cell::kMissing) missing = true;
        else if (kind != Cell::kNumber) cell_error(l, c, f[size_t(c)], kind);
      }
      if (!missing && options.zero_is_missing && x[0] == 0 && x[1] == 0 && x[2] == 0) missing = true;
      for (int k = 0; k < 3; ++k) {
        const double xm = x[k] * options.metres_per_unit;
        if (!missing && !(std::abs(xm) < 3e38))
          cell_error(l, layout.cols[m][size_t(k)], f[size_t(layout.cols[m][size_t(k)])], Cell::kNotFinite);
        rec->p.push_back(missing ? kNaN : float(xm));
      }
      rec->visible.push_back(missing ? 0 : 1);
    }
  }
  return cut;
}

}  // namespace table

void MarkerFileOptions::validate() const {
  FT_CHECK_INPUT(units.empty() || table::metres_per_unit(units) > 0, "marker file options", "units is '",
                 units, "'; expected mm, cm or m");
  FT_CHECK_INPUT(std::isfinite(rate_hz) && rate_hz >= 0 && rate_hz <= 10000, "marker file options",
                 "marker rate is ", rate_hz, " Hz; expected 0 (from the file) up to 10000 Hz");
}

MarkerRecording read_marker_file(const std::string& path, const MarkerFileOptions& options) {
  options.validate();
  std::string ext;
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of('/');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) ext = path.substr(dot + 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  FT_CHECK_INPUT(options.units.empty() || ext == "csv", path,
                 "--units applies to CSV tables only (C3D and Qualisys TSV state their own units)");
  FT_CHECK_INPUT(!options.ignore_unknown_columns || ext == "csv", path,
                 "--ignore-unknown-columns applies to CSV tables only");
  if (ext == "c3d") {
    C3dReadOptions o;
    o.strict = options.strict;
    return read_c3d(path, o).markers;
  }
  if (ext == "tsv") {
    QualisysTsvOptions o;
    o.rate_hz = options.rate_hz;
    o.strict = options.strict;
    return read_qualisys_tsv(path, o);
  }
  if (ext == "csv") {
    CsvReadOptions o;
    o.strict = options.strict;
    if (!options.units.empty()) o.units = options.units;
    o.rate_hz = options.rate_hz;
    o.ignore_unknown_columns = options.ignore_unknown_columns;
    return read_marker_csv(path, o);
  }
  throw core::InputError(path, "unknown marker file type '." + ext + "'; expected .c3d, .tsv (Qualisys) or .csv");
}

}  // namespace fingertrack::io
