#include "fingertrack/fusion/fuse.h"

#include <chrono>
#include <cmath>
#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/fusion/glove_angles.h"
#include "fingertrack/fusion/import.h"
#include "fingertrack/fusion/input.h"

namespace fingertrack::fusion {

AngleError angle_error(const std::vector<float>& est, const std::vector<float>& truth, int J,
                       const std::vector<uint8_t>* mask) {
  AngleError e;
  FT_ASSERT(est.size() == truth.size() && J > 0 && est.size() % size_t(J) == 0,
            "angle arrays differ in size");
  const size_t T = est.size() / size_t(J);
  double se = 0, ae = 0, mx = 0;
  int64_t n = 0;
  std::vector<double> joint_se(size_t(J), 0.0);
  for (size_t t = 0; t < T; ++t) {
    if (mask && !(*mask)[t]) continue;
    for (int j = 0; j < J; ++j) {
      const double d = core::wrap_angle(double(est[t * size_t(J) + size_t(j)]) - double(truth[t * size_t(J) + size_t(j)]));
      se += d * d;
      joint_se[size_t(j)] += d * d;
      ae += std::abs(d);
      mx = std::max(mx, std::abs(d));
    }
    ++e.frames;
    n += J;
  }
  if (n == 0) return e;
  e.available = true;
  e.rmse_deg = std::sqrt(se / double(n)) * core::kDegPerRad;
  e.mae_deg = ae / double(n) * core::kDegPerRad;
  e.max_deg = mx * core::kDegPerRad;
  for (double v : joint_se) e.joint_rmse_deg.push_back(std::sqrt(v / double(e.frames)) * core::kDegPerRad);
  return e;
}

std::string summary_path(const std::string& session_path) {
  std::filesystem::path p(session_path);
  if (p.extension() == ".h5" || p.extension() == ".hdf5") p.replace_extension("");
  return p.string() + ".fusion.json";
}

int64_t fusion_work_frames(const io::Session& session, const FusionOptions& options) {
  const bool ik = options.compare && session.has_truth() && session.num_sensors() > 0;
  return session.num_frames * (ik ? 2 : 1);
}

FusionInput prepare_fusion(const io::Session& s, const hand::HandModel& model, const FusionOptions& options,
                           const std::string& where, FusionSummary* summary, const ImportResult* imported) {
  options.validate();
  FusionSummary& sum = *summary;
  sum.session = s.session;
  sum.subject = s.subject;
  sum.source = to_string(s.source);
  sum.hand_model = model.name();
  sum.frames = s.num_frames;
  sum.fps = s.fps;
  sum.joints = model.num_dofs();
  if (!s.joint_names.empty() && s.joint_names != model.joint_names()) {
    const std::vector<std::string> m = model.joint_names();
    size_t i = 0;
    while (i < m.size() && i < s.joint_names.size() && m[i] == s.joint_names[i]) ++i;
    throw core::InputError(where, "the session's joint names (" + std::to_string(s.joint_names.size()) +
                                ") differ from hand model '" + model.name() + "' (" + std::to_string(m.size()) +
                                ") at angle " + std::to_string(i) + ": '" +
                                (i < s.joint_names.size() ? s.joint_names[i] : std::string("(none)")) + "' vs '" +
                                (i < m.size() ? m[i] : std::string("(none)")) + "'");
  }
  FusionInput in =
      make_fusion_input(s, model, where, options.calibration.enabled && options.calibration.use_pose);
  sum.markers = in.num_markers;
  sum.sensors = in.num_sensors;
  sum.glove = in.has_glove();

  // The glove offset is estimated once per take: an import has put the glove on the marker
  // clock already. Otherwise the session may hold a glove latency its recording did not remove.
  const int hand_sensor = model.root_sensor();
  if (imported && in.has_glove()) {
    sum.offset_estimated = imported->offset_estimated;
    sum.offset_applied = imported->offset_estimated;
    sum.offset = imported->offset;
  } else if (options.estimate_offset && in.has_glove() && hand_sensor >= 0 &&
      model.alignment_markers().size() >= 3) {
    MarkerStream ms;
    ms.time = in.time;
    ms.num_markers = in.num_markers;
    ms.p_W = in.p_W;
    ms.visible = in.visible;
    OrientationStream gs;
    gs.time = in.time;
    gs.num_sensors = in.num_sensors;
    gs.q_WS = in.q_WS;
    sum.offset = estimate_time_offset(ms, model.alignment_markers(), gs, hand_sensor, options.offset);
    sum.offset_estimated = true;
    if (sum.offset.ok && std::abs(sum.offset.offset_s) > options.apply_offset_above_s) {
      shift_glove(&in, sum.offset.offset_s);
      sum.offset_applied = true;
      core::log_info(where, ": glove stream shifted by ", sum.offset.offset_s * 1000.0, " ms");
    } else if (!sum.offset.ok) {
      core::log_warn(where, ": time offset not estimated: ", sum.offset.message);
    }
  }
  return in;
}

void finish_fusion(io::Session* session, const FusionInput& in, const hand::HandModel& model,
                   const FusionOptions& options, const std::string& where, CalibrationResult calibration,
                   FusionSummary* summary, const ProgressFn& progress) {
  const auto clock0 = std::chrono::steady_clock::now();
  io::Session& s = *session;
  FusionSummary& sum = *summary;
  sum.calibration = std::move(calibration);
  core::log_debug(where, ": ", sum.calibration.message);
  FT_CHECK_INPUT(sum.calibration.scale_on_bound == 0.0, where, "calibration put a bone scale on its bound (",
                 sum.calibration.scale_on_bound, "): the markers do not fit hand model '", model.name(),
                 "'; check the marker units, the mapping and the hand model");
  const TrackResult tr = track_session(in, model, sum.calibration, options, true, progress);
  sum.valid_frames = tr.valid_frames;
  sum.invalid = tr.reason_counts;
  sum.invalid[0] = 0;
  sum.marker_rms_mm = tr.marker_rms_m * core::kMmPerM;
  sum.glove_rms_deg = tr.glove_rms_rad * core::kDegPerRad;
  sum.mean_iterations = s.num_frames > 0 ? double(tr.iterations) / double(s.num_frames) : 0.0;
  sum.tracking_time_s = tr.time_s;
  sum.frames_per_s = tr.time_s > 0 ? double(s.num_frames) / tr.time_s : 0.0;

  if (options.compare && s.has_truth()) {
    const int J = model.num_dofs();
    FT_CHECK_INPUT(s.truth_angles.size() == size_t(s.num_frames) * size_t(J), where,
                   "/truth/angles has ", s.truth_angles.size(), " values, expected ",
                   s.num_frames, " x ", J);
    sum.fused = angle_error(tr.angles, s.truth_angles, J, &tr.valid);
    if (in.has_glove()) {
      std::vector<Eigen::Quaterniond> nominal;
      for (const hand::SensorSpec& sp : model.sensors()) nominal.push_back(sp.R_BS);
      GloveAngleSolver gs(model, nominal);
      std::vector<float> glove(s.truth_angles.size());
      std::vector<double> a(static_cast<size_t>(J));
      for (int64_t t = 0; t < s.num_frames; ++t) {
        gs.solve(in.glove(t), a.data());
        for (int j = 0; j < J; ++j) glove[size_t(t) * size_t(J) + size_t(j)] = float(a[size_t(j)]);
      }
      sum.glove_only = angle_error(glove, s.truth_angles, J, &tr.valid);
      const TrackResult ik = track_session(in, model, sum.calibration, options, false, progress);
      sum.ik = angle_error(ik.angles, s.truth_angles, J, &tr.valid);
      sum.ik_time_s = ik.time_s;
    }
  }

  s.joint_names = model.joint_names();
  s.fused_angles = tr.angles;
  s.fused_X_WH = tr.X_WH;
  s.fused_valid = tr.valid;
  s.fused_residual = tr.residual;
  sum.total_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - clock0).count();
}

FusionSummary fuse_session(io::Session* session, const hand::HandModel& model, const FusionOptions& options,
                           const std::string& where, const ProgressFn& progress, const ImportResult* imported) {
  const auto clock0 = std::chrono::steady_clock::now();
  FusionSummary sum;
  const FusionInput in = prepare_fusion(*session, model, options, where, &sum, imported);
  CalibrationResult calibration = calibrate(in, model, options);
  // Recordings (fuse --markers) only; dataset build warns per subject itself.
  const std::string misfit = calibration_misfit(calibration);
  if (!misfit.empty() && imported != nullptr)
    core::log_warn(where, ": the hand model '", model.name(), "' does not fit this hand: ", misfit,
                   "; the session keeps the model's geometry, and a model trained on it rejects markers beyond "
                   "its reach when tracking: fit the subject's model (fingertrack model fit) and fuse with it (--hand)");
  sum.total_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock0).count();
  finish_fusion(session, in, model, options, where, std::move(calibration), &sum, progress);
  return sum;
}

void write_fused_session(const std::string& path, const io::Session& session, FusionSummary* summary) {
  // A fusion with no usable frame is a wrong input (units, mapping, hand model), not a
  // result: it must not replace what the file holds.
  FT_CHECK_INPUT(summary->frames == 0 || summary->valid_frames > 0, path, "no frame passed the validity rule (RMS marker residual ",
                 summary->marker_rms_mm, " mm over ", summary->frames, " frames); nothing written: check the marker units, the mapping and the hand model");
  summary->file = path;
  const std::string json = summary->to_json();
  // Both writes are atomic renames; the session goes first, so a summary never describes
  // a fusion that is not in the file.
  io::write_session(path, session);
  core::write_text_file_atomic(summary_path(path), json);
}

FusionSummary fuse_session_file(const std::string& path, const FusionOptions& options,
                                const FuseFileOptions& fo, const ProgressFn& progress) {
  options.validate();
  io::Session s = io::read_session(path);
  hand::HandModel model = [&] {
    if (!fo.hand_config.empty()) return hand::HandModel::load(fo.hand_config);
    FT_CHECK_INPUT(!s.hand_model.empty(), path, "the session stores no hand model; give one with --hand");
    return hand::HandModel::parse(s.hand_model, path + " (attribute hand_model)");
  }();
  FusionSummary sum = fuse_session(&s, model, options, path, progress);
  if (s.hand_model.empty()) s.hand_model = model.config_text();
  write_fused_session(path, s, &sum);
  return sum;
}

}  // namespace fingertrack::fusion
