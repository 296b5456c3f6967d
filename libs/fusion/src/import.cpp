#include "fingertrack/fusion/import.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/c3d.h"
#include "fingertrack/io/marker_stream.h"

namespace fingertrack::fusion {

namespace {
io::MarkerStreamOptions stream_options(const ImportOptions& o, const std::string& mapping) {
  io::MarkerStreamOptions so;
  so.file = o.marker_file;
  so.mapping = mapping;
  so.start_s = o.start_s;
  so.end_s = o.end_s;
  so.range_name = o.range_name;
  return so;
}
}  // namespace

void ImportOptions::validate() const {
  const std::string where = "import options";
  FT_CHECK_INPUT(std::isfinite(fps) && fps >= 0 && fps <= 10000, where, "fps = ", fps,
                 ": must be in [0, 10000] Hz (0 = the marker rate)");
  FT_CHECK_INPUT(std::isnan(offset_s) || std::isfinite(offset_s), where, "offset_s = ", offset_s,
                 ": must be finite (or unset to estimate it)");
  FT_CHECK_INPUT(!subject.empty(), where, "subject must not be empty");
  if (!std::isnan(calibration_pose_begin_s) || !std::isnan(calibration_pose_end_s))
    FT_CHECK_INPUT(std::isfinite(calibration_pose_begin_s) && std::isfinite(calibration_pose_end_s) &&
                       calibration_pose_begin_s < calibration_pose_end_s,
                   where, "calibration pose ", calibration_pose_begin_s, " to ", calibration_pose_end_s,
                   " s: expected finite times with begin < end");
  offset.validate();
  stream_options(*this, "").validate();
}

namespace {

// `mapped`: the markers in the model's order (apply_marker_mapping / read_marker_stream);
// `mapping` still names the glove joints.
ImportResult import_stream(const io::MarkerRecording& mapped, const io::GloveRecording* glove,
                           const io::RecordingMapping& mapping, const hand::HandModel& model,
                           const ImportOptions& options) {
  const std::string mwhere = mapped.source.empty() ? "markers" : mapped.source;
  MarkerStream ms;
  ms.time = mapped.time;
  ms.num_markers = mapped.num_markers();
  ms.p_W.resize(mapped.p.size());
  for (size_t i = 0; i < mapped.p.size(); ++i) ms.p_W[i] = double(mapped.p[i]);
  ms.visible = mapped.visible;
  validate_stream(ms, mwhere);

  ImportResult res;
  res.marker_rate_hz = mapped.rate_hz > 0 ? mapped.rate_hz : mean_rate_hz(ms.time);
  if (!ms.time.empty()) {
    res.markers_begin_s = ms.time.front();
    res.markers_end_s = ms.time.back();
  }
  const double fps = options.fps > 0 ? options.fps : res.marker_rate_hz;
  OrientationStream gs;
  const bool with_glove = glove != nullptr && model.num_sensors() > 0;
  std::string gwhere = "glove";
  if (glove && model.num_sensors() == 0)
    core::log_warn("hand model '", model.name(), "' has no glove sensors: the glove recording is not used");
  if (with_glove) {
    gwhere = glove->source.empty() ? "glove" : glove->source;
    io::validate_glove_recording(*glove, gwhere);
    const std::vector<float> q = io::glove_sensor_orientations(*glove, mapping, model.sensor_names());
    gs.time = glove->time;
    gs.num_sensors = model.num_sensors();
    gs.q_WS.assign(q.begin(), q.end());
    validate_stream(gs, gwhere);
    res.glove_rate_hz = mean_rate_hz(gs.time);
    if (std::isnan(options.offset_s)) {
      const int hs = model.root_sensor();
      FT_CHECK_INPUT(hs >= 0 && model.alignment_markers().size() >= 3, gwhere,
                     "the time offset cannot be estimated: the model needs a sensor on the hand "
                     "and 3 alignment markers; give the offset explicitly");
      res.offset = estimate_time_offset(ms, model.alignment_markers(), gs, hs, options.offset);
      res.offset_estimated = true;
      FT_CHECK_INPUT(res.offset.ok, gwhere, "the time offset to ", mwhere,
                     " could not be estimated: ", res.offset.message,
                     " (check that both recordings show the same motion, or give the offset)");
      res.offset_used_s = res.offset.offset_s;
    } else {
      res.offset_used_s = options.offset_s;
    }
  }
  const std::vector<double> t =
      overlap_timeline(ms.time, with_glove ? gs.time : std::vector<double>{}, res.offset_used_s, fps,
                       mwhere + (with_glove ? " + " + gwhere : std::string()));
  const MarkerStream rm = resample_markers(ms, t);
  io::Session& s = res.session;
  s.subject = options.subject;
  s.session = options.session.empty() ? std::filesystem::path(mwhere).stem().string() : options.session;
  s.hand = model.hand_side();
  s.fps = fps;
  s.source = io::SessionSource::kRecorded;
  s.marker_names = model.marker_names();
  if (with_glove) s.sensor_names = model.sensor_names();
  s.joint_names = model.joint_names();
  s.hand_model = model.config_text();
  s.created_by = options.created_by;
  s.resize(int64_t(t.size()));
  const size_t T = t.size(), M = size_t(model.num_markers());
  for (size_t i = 0; i < T; ++i) s.time[i] = t[i] - t[0];
  if (!std::isnan(options.calibration_pose_begin_s)) {
    FT_CHECK_INPUT(options.calibration_pose_end_s > t.front() && options.calibration_pose_begin_s < t.back(),
                   mwhere, "the calibration pose (", options.calibration_pose_begin_s, " to ",
                   options.calibration_pose_end_s, " s) lies outside the imported time span (", t.front(),
                   " to ", t.back(), " s on the marker clock)");
    s.calibration_pose_begin_s = std::max(options.calibration_pose_begin_s, t.front()) - t[0];
    s.calibration_pose_end_s = options.calibration_pose_end_s - t[0];
  }
  for (size_t i = 0; i < T * M; ++i) s.markers_visible[i] = rm.visible[i];
  for (size_t i = 0; i < T * M * 3; ++i) s.markers_p_W[i] = float(rm.p_W[i]);
  if (with_glove) {
    const ResampledOrientations ro = resample_orientations(gs, t, res.offset_used_s);
    const size_t S = size_t(gs.num_sensors);
    for (size_t i = 0; i < T * S * 4; ++i) s.imu_q_WS[i] = float(ro.stream.q_WS[i]);
  }
  io::validate_session(s, mwhere);
  return res;
}

}  // namespace

ImportResult import_recordings(const io::MarkerRecording& markers, const io::GloveRecording* glove,
                               const io::RecordingMapping& mapping, const hand::HandModel& model,
                               const ImportOptions& options) {
  options.validate();
  io::validate_marker_recording(markers, markers.source.empty() ? "markers" : markers.source);
  return import_stream(io::apply_marker_mapping(markers, mapping, model.marker_names()), glove, mapping, model, options);
}

void parse_time_interval(const std::string& text, const std::string& where, double* begin, double* end) {
  const size_t colon = text.find(':');
  const std::string a = text.substr(0, colon);
  const std::string b = colon == std::string::npos ? std::string() : text.substr(colon + 1);
  const bool plain = text.find_first_not_of("0123456789+-.eE:") == std::string::npos;
  char* end_a = nullptr;
  char* end_b = nullptr;
  *begin = std::strtod(a.c_str(), &end_a);
  *end = std::strtod(b.c_str(), &end_b);
  FT_CHECK_INPUT(plain && !a.empty() && !b.empty() && *end_a == '\0' && *end_b == '\0' && std::isfinite(*begin) &&
                     std::isfinite(*end) && *begin < *end,
                 where, "expected BEGIN:END in seconds with BEGIN < END, not '", text, "'");
}

ImportResult import_files(const RecordingFiles& files, const hand::HandModel& model, const ImportOptions& options) {
  options.validate();
  FT_CHECK_INPUT(!files.markers.empty(), "import", "no marker file given");
  const io::RecordingMapping mapping = files.mapping.empty() ? io::RecordingMapping{} : io::read_mapping(files.mapping);
  const io::MarkerRecording markers =
      io::read_marker_stream(files.markers, model.marker_names(), stream_options(options, files.mapping));
  io::GloveRecording glove;
  if (!files.glove.empty()) glove = io::read_bvh(files.glove);
  return import_stream(markers, files.glove.empty() ? nullptr : &glove, mapping, model, options);
}

std::string ImportResult::to_text() const {
  char buf[256];
  std::string s = "imported " + session.session + ": ";
  std::snprintf(buf, sizeof buf, "%lld frames at %.1f Hz (markers %.1f Hz", (long long)session.num_frames,
                session.fps, marker_rate_hz);
  s += buf;
  if (!session.sensor_names.empty()) {
    std::snprintf(buf, sizeof buf, ", glove %.1f Hz, offset %.1f ms %s", glove_rate_hz, offset_used_s * 1000.0,
                  offset_estimated ? "estimated" : "given");
    s += buf;
    if (offset_estimated) {
      std::snprintf(buf, sizeof buf, " (correlation %.2f)", offset.correlation);
      s += buf;
    }
  }
  return s + ")\n";
}

}  // namespace fingertrack::fusion
