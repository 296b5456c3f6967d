// Qualisys TSV reader (QTM 3D export).
#include <cctype>
#include <cmath>
#include <map>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/io/marker_table.h"
#include "marker_table_text.h"

namespace fingertrack::io {

namespace {

using table::Line;

// Header keys are one upper-case word (NO_OF_FRAMES, MARKER_NAMES, EVENT, ...).
bool is_header_key(std::string_view s) {
  if (s.empty() || !std::isupper(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s)
    if (!(std::isupper(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_'))
      return false;
  return true;
}

struct Header {
  std::map<std::string, std::vector<std::string>> values;  // key -> fields after it
  std::map<std::string, int> line_of;
  bool has(const std::string& k) const { return values.count(k) != 0; }
};

int64_t header_count(const Header& h, const std::string& key, const std::string& source) {
  const auto& v = h.values.at(key);
  const std::string where = source + ":" + std::to_string(h.line_of.at(key));
  double x = 0;
  FT_CHECK_INPUT(!v.empty() && table::parse_cell(v[0], &x) == table::Cell::kNumber && x >= 0 &&
                     x == std::floor(x) && x < 1e12,
                 where, key, " is '", v.empty() ? "" : v[0], "'; expected a whole number >= 0");
  return int64_t(x);
}

std::string where_of(const Header& h, const std::string& source, const std::string& key) {
  return source + ":" + std::to_string(h.line_of.at(key));
}

// Header lines up to the column header or the first data row; *i is left there.
Header read_header(const std::vector<Line>& lines, size_t* i_out) {
  std::vector<std::string_view> f;
  Header h;
  size_t& i = *i_out;
  for (; i < lines.size(); ++i) {
    if (table::is_blank(lines[i].text)) continue;
    table::split_fields(lines[i].text, '\t', &f);
    const std::string_view key = table::trim(f[0]);
    if (table::iequals(key, "Frame") || !is_header_key(key)) break;  // column header or data
    std::vector<std::string> vals;
    for (size_t k = 1; k < f.size(); ++k) vals.emplace_back(table::trim(f[k]));
    while (!vals.empty() && vals.back().empty()) vals.pop_back();  // trailing tabs
    if (key == "EVENT") continue;  // events are kept by QTM, not needed here
    h.values[std::string(key)] = vals;
    h.line_of[std::string(key)] = lines[i].number;
  }
  return h;
}

// The header's marker names: 3D data, named, each once, as many as NO_OF_MARKERS.
std::vector<std::string> header_marker_names(const Header& h, const std::string& source) {
  const std::string file_where = source + ":1";
  FT_CHECK_INPUT(!h.values.empty(), file_where,
                 "no Qualisys TSV header (NO_OF_FRAMES, FREQUENCY, MARKER_NAMES, ...); "
                 "is this a Qualisys 3D export with 'Include TSV header' on?");
  if (h.has("DATA_INCLUDED")) {
    const auto& v = h.values.at("DATA_INCLUDED");
    FT_CHECK_INPUT(!v.empty() && table::iequals(v[0], "3D"), where_of(h, source, "DATA_INCLUDED"),
                   "DATA_INCLUDED is '", v.empty() ? "" : v[0], "'; expected 3D (marker positions)");
  }
  FT_CHECK_INPUT(h.has("MARKER_NAMES"), file_where, "the header has no MARKER_NAMES line");
  const std::vector<std::string> names = h.values.at("MARKER_NAMES");
  FT_CHECK_INPUT(!names.empty(), where_of(h, source, "MARKER_NAMES"), "MARKER_NAMES lists no markers");
  std::map<std::string, size_t> seen;
  for (size_t m = 0; m < names.size(); ++m) {
    FT_CHECK_INPUT(!names[m].empty(), where_of(h, source, "MARKER_NAMES"), "marker ", m + 1, " has an empty name");
    const auto ins = seen.emplace(names[m], m);
    FT_CHECK_INPUT(ins.second, where_of(h, source, "MARKER_NAMES"), "marker name '", names[m],
                   "' appears twice (markers ", ins.first->second + 1, " and ", m + 1, ")");
  }
  if (h.has("NO_OF_MARKERS")) {
    const int64_t n = header_count(h, "NO_OF_MARKERS", source);
    FT_CHECK_INPUT(n == int64_t(names.size()), where_of(h, source, "NO_OF_MARKERS"), "NO_OF_MARKERS is ", n,
                   " but MARKER_NAMES lists ", names.size(), " names");
  }
  return names;
}

double header_rate(const Header& h, const std::string& source) {
  FT_CHECK_INPUT(h.has("FREQUENCY"), source + ":1",
                 "the header has no FREQUENCY; give the frame rate (--marker-rate)");
  const auto& v = h.values.at("FREQUENCY");
  double hz = 0;
  FT_CHECK_INPUT(!v.empty() && table::parse_cell(v[0], &hz) == table::Cell::kNumber && hz > 0 &&
                     hz < 1e7,
                 where_of(h, source, "FREQUENCY"), "FREQUENCY is '", v.empty() ? "" : v[0],
                 "'; expected a positive rate in Hz (EXT timebase: give the frame rate (--marker-rate))");
  return hz;
}

// Column header row: it decides the layout; its markers must be MARKER_NAMES in order.
table::Layout layout_from_column_header(const Line& hl, const Header& h, const std::vector<std::string>& names,
                                        const std::string& source) {
  table::Layout layout;
  std::vector<std::string_view> f;
  const std::string hwhere = source + ":" + std::to_string(hl.number);
  table::split_fields(hl.text, '\t', &f);
  if (f.size() > 1 && table::is_blank(f.back())) f.pop_back();
  layout.width = int(f.size());
  for (size_t c = 0; c < f.size(); ++c) {
    const std::string_view col = table::trim(f[c]);
    layout.column_names.emplace_back(col);
    std::string name;
    int axis = 0;
    if (table::iequals(col, "Frame")) {
      layout.frame_col = int(c);
    } else if (table::iequals(col, "Time")) {
      layout.time_col = int(c);
    } else if (table::split_coordinate_column(col, &name, &axis)) {
      layout.add_coordinate(name, axis, int(c), hwhere);
    } else {
      throw core::InputError(hwhere, "column " + std::to_string(c + 1) + " ('" + std::string(col) +
                                   "') is neither Frame, Time nor '<marker> X/Y/Z'");
    }
  }
  layout.check_complete(hwhere);
  FT_CHECK_INPUT(layout.names == names, hwhere,
                 "the column header's markers differ from MARKER_NAMES (line ",
                 h.line_of.at("MARKER_NAMES"), "): ", layout.names.size(), " vs ", names.size(),
                 " markers", layout.names.size() == names.size() ? ", in another order" : "");
  return layout;
}

// Older exports: no column header; the width of the first row (line i) tells the layout.
table::Layout layout_from_first_row(const std::vector<Line>& lines, size_t i, const std::vector<std::string>& names,
                                    const std::string& source) {
  table::Layout layout;
  std::vector<std::string_view> f;
  const size_t M = names.size();
  layout.names = names;
  size_t w = 0;
  if (i < lines.size()) {
    table::split_fields(lines[i].text, '\t', &f);
    w = f.size();
    if (w > 0 && table::is_blank(f.back())) --w;
  }
  if (w == 3 * M + 2) {
    layout.frame_col = 0;
    layout.time_col = 1;
  } else if (w != 3 * M && i < lines.size()) {
    throw core::InputError(source + ":" + std::to_string(lines[i].number),
                     "first data row has " + std::to_string(w) + " fields; expected " +
                         std::to_string(3 * M) + " (X, Y, Z of " + std::to_string(M) +
                         " markers) or " + std::to_string(3 * M + 2) + " (with Frame and Time)");
  }
  layout.width = int(w == 0 ? 3 * M : w);
  const int base = layout.time_col >= 0 ? 2 : 0;
  for (size_t m = 0; m < M; ++m)
    layout.cols.push_back({base + int(3 * m), base + int(3 * m) + 1, base + int(3 * m) + 2});
  return layout;
}

}  // namespace

void QualisysTsvOptions::validate() const {
  FT_CHECK_INPUT(table::metres_per_unit(units) > 0, "QualisysTsvOptions", "units is '", units,
                 "'; expected \"mm\", \"cm\" or \"m\"");
  FT_CHECK_INPUT(std::isfinite(rate_hz) && rate_hz >= 0, "QualisysTsvOptions", "rate_hz is ",
                 rate_hz, "; expected 0 (from the file) or a positive rate");
}

MarkerRecording qualisys_tsv_from_string(const std::string& text, const std::string& source,
                                         const QualisysTsvOptions& options) {
  options.validate();
  const std::vector<Line> lines = table::split_lines(text);
  size_t i = 0;
  const Header h = read_header(lines, &i);
  const std::vector<std::string> names = header_marker_names(h, source);

  MarkerRecording rec;
  rec.source = source;
  rec.rate_hz = options.rate_hz;
  if (rec.rate_hz == 0) rec.rate_hz = header_rate(h, source);

  const bool column_header =
      i < lines.size() && table::iequals(table::trim(lines[i].text.substr(0, 5)), "Frame");
  const table::Layout layout = column_header ? layout_from_column_header(lines[i], h, names, source)
                                             : layout_from_first_row(lines, i, names, source);
  const size_t first_data = column_header ? i + 1 : i;

  table::RowOptions ro;
  ro.delimiter = '\t';
  ro.metres_per_unit = table::metres_per_unit(options.units);
  ro.zero_is_missing = options.zero_is_missing;
  ro.rate_hz = rec.rate_hz;
  ro.strict = options.strict;
  const bool cut = table::read_rows(lines, first_data, layout, ro, source, &rec);
  if (h.has("NO_OF_FRAMES")) {
    const int64_t n = header_count(h, "NO_OF_FRAMES", source);
    const int last = lines.empty() ? 1 : lines.back().number;
    const bool fewer = rec.num_frames() < n;
    FT_CHECK_INPUT(n == rec.num_frames() || (fewer && !options.strict && rec.num_frames() > 0),
                   source + ":" + std::to_string(last), "NO_OF_FRAMES (line ", h.line_of.at("NO_OF_FRAMES"), ") is ", n,
                   " but the file has ", rec.num_frames(), " data rows", fewer ? " (truncated?)" : "");
    if (fewer && !cut)
      core::log_warn(source, ": NO_OF_FRAMES (line ", h.line_of.at("NO_OF_FRAMES"), ") is ", n, " but the file has ",
                     rec.num_frames(), " complete rows; reading those (strict refuses such a file)");
    else if (fewer)
      core::log_warn(source, ": ", rec.num_frames(), " of the ", n, " frames NO_OF_FRAMES announces");
  }
  return rec;
}

MarkerRecording read_qualisys_tsv(const std::string& path, const QualisysTsvOptions& options) {
  return qualisys_tsv_from_string(core::read_text_file(path), path, options);
}

}  // namespace fingertrack::io
