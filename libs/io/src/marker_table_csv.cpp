// Generic marker CSV: reader (header-driven layout) and writer.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/marker_table.h"
#include "marker_table_text.h"

namespace fingertrack::io {

namespace {

using table::iequals;

bool is_time_name(std::string_view c) {
  for (const char* n : {"time", "t", "time_s", "time (s)", "time[s]", "time_sec", "timestamp", "seconds"})
    if (iequals(c, n)) return true;
  return false;
}

bool is_frame_name(std::string_view c) {
  for (const char* n : {"frame", "frames", "frame#", "frame_index", "frame index", "frame number",
                        "frame_number", "index"})
    if (iequals(c, n)) return true;
  return false;
}

char detect_delimiter(std::string_view header) {
  if (header.find('\t') != std::string_view::npos) return '\t';
  const auto semis = std::count(header.begin(), header.end(), ';');
  const auto commas = std::count(header.begin(), header.end(), ',');
  return semis > commas ? ';' : ',';
}

bool valid_delimiter(char d) { return d == ',' || d == ';' || d == '\t'; }

}  // namespace

void CsvReadOptions::validate() const {
  FT_CHECK_INPUT(delimiter == 0 || valid_delimiter(delimiter) || delimiter == ' ' ||
                     delimiter == '|',
                 "CsvReadOptions", "delimiter is '", delimiter,
                 "'; expected 0 (detect), ',', ';', tab, ' ' or '|'");
  FT_CHECK_INPUT(table::metres_per_unit(units) > 0, "CsvReadOptions", "units is '", units,
                 "'; expected \"mm\", \"cm\" or \"m\"");
  FT_CHECK_INPUT(std::isfinite(rate_hz) && rate_hz >= 0, "CsvReadOptions", "rate_hz is ", rate_hz,
                 "; expected 0 (from the time column) or a positive rate");
}

void CsvWriteOptions::validate() const {
  FT_CHECK_INPUT(valid_delimiter(delimiter), "CsvWriteOptions", "delimiter is '", delimiter,
                 "'; expected ',', ';' or tab");
}

MarkerRecording marker_csv_from_string(const std::string& text, const std::string& source,
                                       const CsvReadOptions& options) {
  options.validate();
  const std::vector<table::Line> lines = table::split_lines(text);
  size_t h = 0;
  while (h < lines.size() &&
         (table::is_blank(lines[h].text) || table::trim(lines[h].text).front() == '#'))
    ++h;
  FT_CHECK_INPUT(h < lines.size(), source + ":1", "no header row; expected column names such as "
                 "'time,LMIF.x,LMIF.y,LMIF.z'");
  const table::Line& hl = lines[h];
  const std::string hwhere = source + ":" + std::to_string(hl.number);
  table::RowOptions ro;
  ro.delimiter = options.delimiter ? options.delimiter : detect_delimiter(hl.text);
  ro.metres_per_unit = table::metres_per_unit(options.units);
  ro.zero_is_missing = options.zero_is_missing;

  std::vector<std::string_view> f;
  table::split_fields(hl.text, ro.delimiter, &f);
  if (f.size() > 1 && table::is_blank(f.back())) f.pop_back();
  table::Layout layout;
  layout.width = int(f.size());
  for (size_t c = 0; c < f.size(); ++c) {
    const std::string_view col = table::unquote(f[c]);
    layout.column_names.emplace_back(col);
    const std::string cname = "column " + std::to_string(c + 1) + " ('" + std::string(col) + "')";
    std::string name;
    int axis = 0;
    const bool time = options.time_column.empty() ? is_time_name(col) : col == options.time_column;
    if (time) {
      FT_CHECK_INPUT(layout.time_col < 0, hwhere, cname, " is a second time column");
      layout.time_col = int(c);
    } else if (is_frame_name(col)) {
      FT_CHECK_INPUT(layout.frame_col < 0, hwhere, cname, " is a second frame column");
      layout.frame_col = int(c);
    } else if (table::split_coordinate_column(col, &name, &axis)) {
      layout.add_coordinate(name, axis, int(c), hwhere);
    } else if (!options.ignore_unknown_columns) {
      throw core::InputError(hwhere, cname + " is neither a time, frame nor marker coordinate column (" +
                                   kCsvColumnForms + "); skip such columns with --ignore-unknown-columns");
    }
  }
  FT_CHECK_INPUT(options.time_column.empty() || layout.time_col >= 0, hwhere, "no column named '",
                 options.time_column, "' (CsvReadOptions::time_column)");
  FT_CHECK_INPUT(!layout.names.empty(), hwhere,
                 "no marker columns; expected ", kCsvColumnForms);
  layout.check_complete(hwhere);
  FT_CHECK_INPUT(layout.time_col >= 0 || options.rate_hz > 0, hwhere,
                 "no time column; give the frame rate (--marker-rate)");

  MarkerRecording rec;
  rec.source = source;
  ro.rate_hz = options.rate_hz;
  ro.strict = options.strict;
  table::read_rows(lines, h + 1, layout, ro, source, &rec);
  rec.rate_hz = options.rate_hz;
  if (rec.rate_hz == 0) {
    const int64_t T = rec.num_frames();
    FT_CHECK_INPUT(T >= 2, hwhere, "cannot derive the frame rate from ", T,
                   " row(s); give the frame rate (--marker-rate)");
    const double span = rec.time.back() - rec.time.front();
    rec.rate_hz = double(T - 1) / span;
    FT_CHECK_INPUT(std::isfinite(rec.rate_hz) && rec.rate_hz > 0, hwhere,
                   "cannot derive a frame rate from the time column; give the frame rate (--marker-rate)");
  }
  return rec;
}

MarkerRecording read_marker_csv(const std::string& path, const CsvReadOptions& options) {
  return marker_csv_from_string(core::read_text_file(path), path, options);
}

std::string marker_csv_to_string(const MarkerRecording& rec, const CsvWriteOptions& options,
                                 const std::string& where) {
  options.validate();
  validate_marker_recording(rec, where);
  const char d = options.delimiter;
  // Names may hold none of the delimiters the reader detects, so the file reads back.
  for (const std::string& n : rec.names)
    FT_CHECK_INPUT(n.find_first_of(",;\t\"\r\n") == std::string::npos && n == table::trim(n),
                   where, "marker name '", n,
                   "' holds a delimiter (, ; tab), a quote, a line break or edge blanks; CSV cannot "
                   "store it");
  std::string out = "time";
  for (const std::string& n : rec.names) {
    for (const char* axis : {".x", ".y", ".z"}) {
      out += d;
      out += n;
      out += axis;
    }
  }
  out += '\n';
  const size_t M = rec.names.size();
  char buf[64];
  for (int64_t t = 0; t < rec.num_frames(); ++t) {
    auto r = std::to_chars(buf, buf + sizeof buf, rec.time[size_t(t)]);
    out.append(buf, r.ptr);
    for (size_t m = 0; m < M; ++m) {
      const size_t i = size_t(t) * M + m;
      for (int k = 0; k < 3; ++k) {
        out += d;
        if (!rec.visible[i]) continue;
        r = std::to_chars(buf, buf + sizeof buf, rec.p[i * 3 + size_t(k)]);
        out.append(buf, r.ptr);
      }
    }
    out += '\n';
  }
  return out;
}

void write_marker_csv(const std::string& path, const MarkerRecording& rec, const CsvWriteOptions& options) {
  core::write_text_file_atomic(path, marker_csv_to_string(rec, options, path));
}

}  // namespace fingertrack::io
