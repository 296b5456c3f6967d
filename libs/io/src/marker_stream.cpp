#include "fingertrack/io/marker_stream.h"

#include <cctype>
#include <filesystem>
#include <utility>

#include "fingertrack/core/error.h"

namespace fingertrack::io {

void MarkerStreamOptions::validate() const {
  const std::string where = "marker stream options";
  file.validate();
  FT_CHECK_INPUT(std::isnan(start_s) || std::isfinite(start_s), where, "start_s = ", start_s,
                 ": must be finite (or unset for the first frame)");
  FT_CHECK_INPUT(std::isnan(end_s) || std::isfinite(end_s), where, "end_s = ", end_s,
                 ": must be finite (or unset for the last frame)");
  FT_CHECK_INPUT(std::isnan(start_s) || std::isnan(end_s) || start_s < end_s, where, "start_s = ", start_s,
                 " and end_s = ", end_s, ": expected start_s < end_s");
}

MarkerRecording marker_stream(const MarkerRecording& rec, const std::vector<std::string>& names,
                              const MarkerStreamOptions& options, std::vector<std::string>* missing) {
  options.validate();
  if (missing) missing->clear();
  const std::string where = rec.source.empty() ? "markers" : rec.source;
  const MarkerRecording piece = slice_recording(rec, options.start_s, options.end_s, where, options.range_name);
  if (!options.mapping.empty()) return apply_marker_mapping(piece, read_mapping(options.mapping), names);
  if (!missing) return apply_marker_mapping(piece, RecordingMapping{}, names);
  std::vector<int> source_of(names.size(), -1);
  for (size_t k = 0; k < names.size(); ++k) {
    source_of[k] = piece.marker_index(names[k]);
    if (source_of[k] < 0) missing->push_back(names[k]);
  }
  return select_markers(piece, source_of, names);
}

MarkerRecording read_marker_stream(const std::string& path, const std::vector<std::string>& names,
                                   const MarkerStreamOptions& options, std::vector<std::string>* missing) {
  options.validate();
  const MarkerRecording rec = read_marker_file(path, options.file);
  validate_marker_recording(rec, path);
  return marker_stream(rec, names, options, missing);
}

MarkerRecording session_markers(const Session& s, const std::string& where) {
  MarkerRecording r;
  r.names = s.marker_names;
  r.rate_hz = s.fps;
  r.time = s.time;
  r.p = s.markers_p_W;
  r.visible = s.markers_visible;
  r.source = where;
  return r;
}

Session recording_session(MarkerRecording rec, const std::string& session) {
  Session s;
  s.session = session;
  s.fps = rec.rate_hz;
  s.marker_names = std::move(rec.names);
  s.num_frames = rec.num_frames();
  s.time = std::move(rec.time);
  s.markers_p_W = std::move(rec.p);
  s.markers_visible = std::move(rec.visible);
  return s;
}

namespace {
std::string extension_lower(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}
}  // namespace

bool is_session_path(const std::string& path) {
  const std::string e = extension_lower(path);
  return e == ".h5" || e == ".hdf5";
}

bool is_marker_recording_path(const std::string& path) {
  const std::string e = extension_lower(path);
  return e == ".c3d" || e == ".tsv" || e == ".csv";
}

}  // namespace fingertrack::io
