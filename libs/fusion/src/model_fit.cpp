#include "fingertrack/fusion/model_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/fusion/input.h"
#include "fingertrack/fusion/tracker.h"
#include "fingertrack/hand/mirror.h"
#include "fingertrack/hand/model_toml.h"
#include "fingertrack/hand/model_view.h"

namespace fingertrack::fusion {
namespace {

// Marker RMS of markers-only IK per frame (each alone, from the rest pose at the alignment
// markers' root pose); frames without a root pose are left out.
std::vector<double> ik_rms(const FusionInput& in, const hand::HandModel& model, const FusionOptions& options,
                           const std::vector<int64_t>& frames) {
  const HandGeometry g = HandGeometry::from_model(model);
  FrameSolver solver(model, g, options, /*use_glove=*/false, in.fps);
  std::vector<double> out;
  for (int64_t t : frames) {
    TrackState s;
    if (!root_from_alignment(model, g, in.markers(t), in.visibility(t), &s.X_WH)) continue;
    s.angles.assign(size_t(model.num_dofs()), 0.0);
    solver.reset(s);
    out.push_back(solver.solve(in.markers(t), in.visibility(t), nullptr).marker_rms_m);
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

HandednessTest test_handedness(const FusionInput& in, const hand::HandModel& tmpl, const FusionOptions& options) {
  HandednessTest h;
  std::vector<int64_t> frames = select_calibration_frames(in, tmpl, options.calibration, nullptr, nullptr);
  if (frames.empty()) return h;
  if (int(frames.size()) > kHandednessFrames) {
    std::vector<int64_t> some;
    for (int k = 0; k < kHandednessFrames; ++k)
      some.push_back(frames[size_t((2 * k + 1) * int64_t(frames.size()) / (2 * kHandednessFrames))]);
    frames = some;
  }
  const std::vector<double> a = ik_rms(in, tmpl, options, frames);
  const std::vector<double> b = ik_rms(in, hand::mirror_hand_model(tmpl).model, options, frames);
  if (a.empty() || a.size() != b.size()) return h;
  h.frames = int(a.size());
  h.template_rms_m = median(a);
  h.mirror_rms_m = median(b);
  return h;
}

int64_t count_flat_hand_frames(const FusionInput& in, const hand::HandModel& model, const HandGeometry& g,
                               int64_t* evaluable, double* closest_rms_m) {
  std::vector<int> fingers, others;
  for (int i = 0; i < model.num_markers(); ++i) {
    const hand::MarkerSpec& mk = model.markers()[size_t(i)];
    if (mk.bone <= 0) continue;
    const std::string& f = model.bones()[size_t(mk.bone)].finger;
    (f.empty() || f == "thumb" ? others : fingers).push_back(i);
  }
  if (fingers.empty()) fingers = others;
  Eigen::Matrix3Xd rest;
  const std::vector<double> zeros(size_t(model.num_dofs()), 0.0);
  geometry_fk(model, g, Eigen::Isometry3d::Identity(), zeros.data(), nullptr, &rest, nullptr);
  int64_t flat = 0, n = 0;
  double closest = std::numeric_limits<double>::infinity();
  for (int64_t t = 0; t < in.num_frames && !fingers.empty(); ++t) {
    const uint8_t* v = in.visibility(t);
    bool ok = true;
    for (int m : fingers) ok = ok && v[m];
    Eigen::Isometry3d X;
    if (!ok || !root_from_alignment(model, g, in.markers(t), v, &X)) continue;
    ++n;
    double sq = 0.0;
    const Eigen::Isometry3d X_HW = X.inverse();
    for (int m : fingers) {
      const double* p = in.markers(t) + 3 * m;
      sq += (X_HW * Eigen::Vector3d(p[0], p[1], p[2]) - rest.col(m)).squaredNorm();
    }
    const double rms = std::sqrt(sq / double(fingers.size()));
    flat += rms <= kFlatHandRmsM;
    closest = std::min(closest, rms);
  }
  if (evaluable) *evaluable = n;
  if (closest_rms_m) *closest_rms_m = closest;
  return flat;
}

void ModelFitOptions::validate() const {
  fusion.validate();
  FT_CHECK_INPUT(fusion.calibration.enabled, "model fit options", "the calibration is disabled: nothing to fit");
  FT_CHECK_INPUT(name.find_first_of("\"\\\n") == std::string::npos, "model fit options", "name '", name,
                 "' holds a quote, backslash or line break");
}

ModelFit fit_hand_model(const io::Session& session, const hand::HandModel& tmpl, const ModelFitOptions& options,
                        const std::string& where) {
  options.validate();
  const FusionInput in = make_fusion_input(session, tmpl, where, options.fusion.calibration.use_pose);
  ModelFit fit;
  fit.handedness = test_handedness(in, tmpl, options.fusion);
  if (fit.handedness.other_hand()) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "median marker RMS %.1f mm vs %.1f mm over %d frames", fit.handedness.mirror_rms_m * 1e3,
                  fit.handedness.template_rms_m * 1e3, fit.handedness.frames);
    const std::string other = tmpl.hand_side() == "left" ? "right" : "left";
    throw core::InputError(where, "the markers show a " + other + " hand, template '" + tmpl.name() + "' is a " +
                                tmpl.hand_side() + " hand (its mirror image fits far better: " + buf +
                                "): use a " + other + "-hand model (fingertrack model mirror TEMPLATE --out OTHER.toml)");
  }
  if (fit.handedness.unclear()) {
    char buf[1200];
    std::snprintf(buf, sizeof buf, "the template and its mirror image fit %s about equally (markers-only IK: %.1f vs "
                  "%.1f mm median RMS): check that template '%s' is a %s hand like the recording",
                  where.c_str(), fit.handedness.template_rms_m * 1e3, fit.handedness.mirror_rms_m * 1e3,
                  tmpl.name().c_str(), tmpl.hand_side().c_str());
    fit.warnings.push_back(buf);
  }
  fit.calibration = calibrate(in, tmpl, options.fusion);
  const CalibrationResult& c = fit.calibration;
  FT_CHECK_INPUT(c.ran, where, "the calibration did not run: ", c.message);
  FT_CHECK_INPUT(c.scale_on_bound == 0.0, where, "the calibration put a bone scale on its bound (", c.scale_on_bound,
                 "): the markers do not look like the template model (check the units, the mapping and the model)");
  hand::HandModelTomlOptions to;
  to.name = options.name.empty() ? tmpl.name() + "-" + session.subject : options.name;
  to.description = "fitted to subject " + session.subject + " from template " + tmpl.name();
  char buf[160];
  std::snprintf(buf, sizeof buf, "marker RMS %.2f mm (template %.2f mm) over %zu frames", c.marker_rms_m * 1e3,
                c.initial_marker_rms_m * 1e3, c.frames.size());
  to.comment = "Written by fingertrack model fit: template " + tmpl.name() + ", subject " + session.subject +
               (options.source.empty() ? std::string() : ", recording " + options.source) + ".\n" + buf +
               ". Format: configs/hand/README.md.";
  to.offset_P = c.geometry.offset_P;
  to.p_BM = c.geometry.p_BM;
  if (in.has_glove()) to.R_BS = c.geometry.R_BS;
  fit.toml = hand::hand_model_to_toml(tmpl, to);
  fit.model = hand::HandModel::parse(fit.toml, "fitted model");
  // Without a flat hand nothing pins the markers' places on their bones against the joint
  // angles: a marker moved along its phalanx and a joint bent a little fit alike.
  fit.declared_pose = in.has_pose();
  fit.flat_hand_frames =
      count_flat_hand_frames(in, tmpl, c.geometry, &fit.evaluable_frames, &fit.closest_flat_rms_m);
  if (!fit.declared_pose && fit.flat_hand_frames == 0) {
    char buf[120];
    std::snprintf(buf, sizeof buf, "%.0f mm", kFlatHandRmsM * 1e3);
    fit.warnings.push_back("no flat-hand frame in " + where + " (no --calibration-pose, and in none of " +
                           std::to_string(fit.evaluable_frames) + " frames do the finger markers lie within " + buf +
                           " RMS of the rest pose): the marker places along the bones are ambiguous; record a few "
                           "seconds of a flat hand (the model's rest pose) and pass them with --calibration-pose "
                           "BEGIN:END");
  }
  for (const std::string& w : hand::check_hand_model(fit.model).warnings) fit.warnings.push_back("fitted model: " + w);
  return fit;
}

std::string ModelFit::to_text() const {
  const CalibrationResult& c = calibration;
  std::string s;
  char buf[256];
  std::snprintf(buf, sizeof buf, "fitted %s: %zu frames (%d of the calibration pose), %d iterations, %.1f s\n",
                model.name().c_str(), c.frames.size(), c.pose_frames_used, c.iterations, c.time_s);
  s += buf;
  std::snprintf(buf, sizeof buf, "  palm scales: length %.3f, width %.3f\n", c.palm_length_scale, c.palm_width_scale);
  s += buf;
  if (c.layout.num_groups() > 0) {
    s += "  bone scales:";
    for (int g = 0; g < c.layout.num_groups(); ++g) {
      std::snprintf(buf, sizeof buf, " %s %.3f", c.layout.group_names[size_t(g)].c_str(), c.group_scales[size_t(g)]);
      s += buf;
    }
    s += "\n";
  }
  double moved = 0, most = 0;
  for (const Eigen::Vector3d& d : c.marker_offsets_m) {
    moved += d.squaredNorm();
    most = std::max(most, d.norm());
  }
  if (!c.marker_offsets_m.empty()) {
    std::snprintf(buf, sizeof buf, "  markers moved on their bones: RMS %.1f mm, at most %.1f mm\n",
                  std::sqrt(moved / double(c.marker_offsets_m.size())) * 1e3, most * 1e3);
    s += buf;
  }
  std::snprintf(buf, sizeof buf, "  marker RMS over those frames: %.2f mm fitted, %.2f mm with the template\n",
                c.marker_rms_m * 1e3, c.initial_marker_rms_m * 1e3);
  s += buf;
  if (handedness.frames > 0) {
    std::snprintf(buf, sizeof buf, "  handedness: %s hand; markers-only IK %.1f mm median RMS, %.1f mm with its mirror (%d frames)\n",
                  model.hand_side().c_str(), handedness.template_rms_m * 1e3, handedness.mirror_rms_m * 1e3,
                  handedness.frames);
    s += buf;
  }
  std::snprintf(buf, sizeof buf, "  flat-hand frames: %lld of %lld (closest %.1f mm RMS)%s\n",
                static_cast<long long>(flat_hand_frames), static_cast<long long>(evaluable_frames),
                closest_flat_rms_m * 1e3, declared_pose ? "; a calibration pose was declared" : "");
  return s + buf;
}

}  // namespace fingertrack::fusion
