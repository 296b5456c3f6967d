// Session files: the HDF5 schema of DESIGN.md ("Session file (HDF5), format version 2").
#include "fingertrack/io/session.h"

#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "hdf5_util.h"
#include "session_internal.h"

namespace fingertrack::io {
namespace {

using h5::Elem;
using Dims = std::vector<hsize_t>;

// Root attributes and T. Version first: a newer file should say so, not fail on a shape.
void read_attributes(const h5::Reader& r, Session* s) {
  const std::string& file = r.file();
  if (!r.has_attribute("format_version"))
    throw core::InputError(file, "not a fingertrack session file: root attribute format_version is missing");
  const double version = r.attr_number("format_version");
  FT_CHECK_INPUT(version >= kOldestSessionFormatVersion && version <= kSessionFormatVersion &&
                     version == std::floor(version),
                 file, "attribute format_version: this file has version ", version,
                 ", this fingertrack reads versions ", kOldestSessionFormatVersion, " to ", kSessionFormatVersion);
  s->format_version = int(version);
  s->subject = r.attr_string("subject");
  s->session = r.attr_string("session");
  s->hand = r.attr_string("hand");
  s->fps = r.attr_number("fps");
  s->source = parse_session_source(r.attr_string("source"), file + ": attribute source");
  s->marker_names = r.attr_strings("marker_names");
  s->sensor_names = r.attr_strings("sensor_names");
  s->joint_names = r.attr_strings("joint_names");
  // Provenance only: absent in files made by other tools.
  s->hand_model = r.has_attribute("hand_model") ? r.attr_string("hand_model") : std::string();
  s->created_by = r.has_attribute("created_by") ? r.attr_string("created_by") : std::string();
  if (r.has_attribute("calibration_pose_begin_s") || r.has_attribute("calibration_pose_end_s")) {
    FT_CHECK_INPUT(r.has_attribute("calibration_pose_begin_s") && r.has_attribute("calibration_pose_end_s"),
                   file, "attributes calibration_pose_begin_s / calibration_pose_end_s: only one is present");
    s->calibration_pose_begin_s = r.attr_number("calibration_pose_begin_s");
    s->calibration_pose_end_s = r.attr_number("calibration_pose_end_s");
  }
  s->num_frames = int64_t(r.array_shape("/time", Elem::kFloat64, 1)[0]);
  detail::validate_session_attributes(*s, file);
}

// Checks a dataset's shape against T (from /time) and a name list before reading it, so
// the message says which attribute disagrees with which dimension.
void check_names_dim(const h5::Reader& r, const std::string& path, const Dims& dims, size_t axis,
                     size_t expected, const char* attr) {
  FT_CHECK_INPUT(dims[axis] == expected, r.file(), "dataset ", path, " has ", dims[axis],
                 " entries along dimension ", axis, " (shape ", h5::shape_string(dims),
                 ") but attribute ", attr, " lists ", expected, " names");
}

void check_frames_dim(const h5::Reader& r, const std::string& path, const Dims& dims, int64_t T) {
  FT_CHECK_INPUT(dims[0] == hsize_t(T), r.file(), "dataset ", path, " has ", dims[0],
                 " frames (shape ", h5::shape_string(dims), ") but /time has ", T);
}

void check_last_dim(const h5::Reader& r, const std::string& path, const Dims& dims, hsize_t n) {
  FT_CHECK_INPUT(dims.back() == n, r.file(), "dataset ", path, " has shape ", h5::shape_string(dims),
                 ", its last dimension must be ", n);
}

// `angles_optional`: /pred of a marker-only model (J = 0) has no angles dataset.
void read_angles_pose(const h5::Reader& r, const std::string& group, const Session& s,
                      std::vector<float>* angles, std::vector<float>* X_WH, bool angles_optional = false) {
  const int64_t T = s.num_frames;
  const std::string pa = group + "/angles", px = group + "/X_WH";
  if (!angles_optional || !s.joint_names.empty() || r.exists(pa)) {
    Dims da = r.array_shape(pa, Elem::kFloat32, 2);
    check_frames_dim(r, pa, da, T);
    check_names_dim(r, pa, da, 1, s.joint_names.size(), "joint_names");
    r.read(pa, da, angles);
  }
  Dims dx = r.array_shape(px, Elem::kFloat32, 2);
  check_frames_dim(r, px, dx, T);
  check_last_dim(r, px, dx, 7);
  r.read(px, dx, X_WH);
}

void read_flags(const h5::Reader& r, const std::string& path, int64_t T, const Session& s,
                int width_names, std::vector<uint8_t>* out) {
  Dims d = r.array_shape(path, Elem::kUInt8, width_names ? 2 : 1);
  check_frames_dim(r, path, d, T);
  if (width_names) check_names_dim(r, path, d, 1, s.marker_names.size(), "marker_names");
  r.read(path, d, out);
}

void read_arrays(const h5::Reader& r, const SessionReadOptions& opt, Session* s) {
  const int64_t T = s->num_frames;
  const std::string& file = r.file();
  if (opt.markers) {
    r.read("/time", {hsize_t(T)}, &s->time);
    Dims dp = r.array_shape("/markers/p_W", Elem::kFloat32, 3);
    check_frames_dim(r, "/markers/p_W", dp, T);
    check_names_dim(r, "/markers/p_W", dp, 1, s->marker_names.size(), "marker_names");
    check_last_dim(r, "/markers/p_W", dp, 3);
    r.read("/markers/p_W", dp, &s->markers_p_W);
    read_flags(r, "/markers/visible", T, *s, 1, &s->markers_visible);
  }
  if (opt.imu) {
    // A markers-only recording (S = 0) may leave the group out.
    if (r.exists("/imu/q_WS") || !s->sensor_names.empty()) {
      Dims dq = r.array_shape("/imu/q_WS", Elem::kFloat32, 3);
      check_frames_dim(r, "/imu/q_WS", dq, T);
      check_names_dim(r, "/imu/q_WS", dq, 1, s->sensor_names.size(), "sensor_names");
      check_last_dim(r, "/imu/q_WS", dq, 4);
      r.read("/imu/q_WS", dq, &s->imu_q_WS);
    }
  }
  if (opt.truth && r.exists("/truth")) read_angles_pose(r, "/truth", *s, &s->truth_angles, &s->truth_X_WH);
  if (opt.fused && r.exists("/fused")) {
    read_angles_pose(r, "/fused", *s, &s->fused_angles, &s->fused_X_WH);
    read_flags(r, "/fused/valid", T, *s, 0, &s->fused_valid);
    Dims dr = r.array_shape("/fused/residual", Elem::kFloat32, 2);
    check_frames_dim(r, "/fused/residual", dr, T);
    check_last_dim(r, "/fused/residual", dr, 2);
    r.read("/fused/residual", dr, &s->fused_residual);
  }
  if (opt.pred && r.exists("/pred")) {
    read_angles_pose(r, "/pred", *s, &s->pred_angles, &s->pred_X_WH, /*angles_optional=*/true);
    read_flags(r, "/pred/filled", T, *s, 1, &s->pred_filled);
  }
  // Markers without /pred: the filled hidden markers of a track output still need their
  // flags to validate; they are dropped again below.
  const bool filled_for_markers = opt.markers && !opt.pred && r.exists("/pred/filled");
  if (filled_for_markers) read_flags(r, "/pred/filled", T, *s, 1, &s->pred_filled);
  detail::SessionParts parts;
  parts.markers = opt.markers;
  parts.imu = opt.imu;
  parts.truth = opt.truth;
  parts.fused = opt.fused;
  parts.pred = opt.pred;
  detail::validate_session_parts(*s, file, parts);
  if (filled_for_markers) s->pred_filled.clear();
}

}  // namespace

const char* to_string(SessionSource source) {
  switch (source) {
    case SessionSource::kSimulated: return "simulated";
    case SessionSource::kRecorded: return "recorded";
  }
  return "?";
}

SessionSource parse_session_source(const std::string& text, const std::string& where) {
  for (SessionSource s : {SessionSource::kSimulated, SessionSource::kRecorded})
    if (text == to_string(s)) return s;
  throw core::InputError(where, "'" + text + "', expected 'simulated' or 'recorded'");
}

Session read_session(const std::string& path, const SessionReadOptions& options) {
  h5::Reader r(path);
  Session s;
  read_attributes(r, &s);
  read_arrays(r, options, &s);
  return s;
}

Session read_session_info(const std::string& path) {
  h5::Reader r(path);
  Session s;
  read_attributes(r, &s);
  return s;
}

Session slice_session_time(const Session& s, double start_s, double end_s) {
  const auto inside = [&](double t) { return !(t < start_s) && !(t >= end_s); };  // NaN compares false: open
  Session o = s;
  int64_t n = 0;
  for (int64_t t = 0; t < int64_t(s.time.size()); ++t) n += inside(s.time[size_t(t)]);
  o.num_frames = s.time.empty() ? s.num_frames : n;
  if (s.time.empty()) return o;  // only the attributes were read
  // Keeps rows of `width` values of the frames inside; an unloaded (empty) group stays empty.
  const auto keep = [&](auto* v, size_t width) {
    if (v->empty()) return;
    auto src = *v;
    v->clear();
    for (size_t t = 0; t < s.time.size(); ++t)
      if (inside(s.time[t])) v->insert(v->end(), src.begin() + long(t * width), src.begin() + long((t + 1) * width));
  };
  const size_t M = size_t(s.num_markers()), S = size_t(s.num_sensors()), J = size_t(s.num_joints());
  keep(&o.time, 1);
  keep(&o.markers_p_W, M * 3);
  keep(&o.markers_visible, M);
  keep(&o.imu_q_WS, S * 4);
  keep(&o.truth_angles, J);
  keep(&o.truth_X_WH, 7);
  keep(&o.fused_angles, J);
  keep(&o.fused_X_WH, 7);
  keep(&o.fused_valid, 1);
  keep(&o.fused_residual, 2);
  keep(&o.pred_angles, J);
  keep(&o.pred_X_WH, 7);
  keep(&o.pred_filled, M);
  return o;
}

void write_session(const std::string& path, const Session& s) {
  validate_session(s, path);
  const hsize_t T = hsize_t(s.num_frames), M = hsize_t(s.num_markers()),
                S = hsize_t(s.num_sensors()), J = hsize_t(s.num_joints());
  core::AtomicOutput out(path);
  {
    h5::Writer w(out.temp_path(), path);
    w.attr_int("format_version", kSessionFormatVersion);
    w.attr_string("subject", s.subject);
    w.attr_string("session", s.session);
    w.attr_string("hand", s.hand);
    w.attr_double("fps", s.fps);
    w.attr_string("source", to_string(s.source));
    w.attr_strings("marker_names", s.marker_names);
    w.attr_strings("sensor_names", s.sensor_names);
    w.attr_strings("joint_names", s.joint_names);
    w.attr_string("hand_model", s.hand_model);
    w.attr_string("created_by", s.created_by);
    if (s.has_calibration_pose()) {
      w.attr_double("calibration_pose_begin_s", s.calibration_pose_begin_s);
      w.attr_double("calibration_pose_end_s", s.calibration_pose_end_s);
    }

    w.array("/time", {T}, s.time.data());
    w.group("/markers");
    w.array("/markers/p_W", {T, M, 3}, s.markers_p_W.data());
    w.array("/markers/visible", {T, M}, s.markers_visible.data());
    if (S > 0) {  // a markers-only session (no glove) leaves the group out
      w.group("/imu");
      w.array("/imu/q_WS", {T, S, 4}, s.imu_q_WS.data());
    }
    if (s.has_truth()) {
      w.group("/truth");
      w.array("/truth/angles", {T, J}, s.truth_angles.data());
      w.array("/truth/X_WH", {T, 7}, s.truth_X_WH.data());
    }
    if (s.has_fused()) {
      w.group("/fused");
      w.array("/fused/angles", {T, J}, s.fused_angles.data());
      w.array("/fused/X_WH", {T, 7}, s.fused_X_WH.data());
      w.array("/fused/valid", {T}, s.fused_valid.data());
      w.array("/fused/residual", {T, 2}, s.fused_residual.data());
    }
    if (s.has_pred()) {
      w.group("/pred");
      if (J > 0) w.array("/pred/angles", {T, J}, s.pred_angles.data());  // none from a marker-only model
      w.array("/pred/X_WH", {T, 7}, s.pred_X_WH.data());
      w.array("/pred/filled", {T, M}, s.pred_filled.data());
    }
    w.close();
  }
  out.commit();
}

}  // namespace fingertrack::io
