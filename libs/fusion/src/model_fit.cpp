#include "fingertrack/fusion/model_fit.h"

#include <cmath>
#include <cstdio>

#include "fingertrack/core/error.h"
#include "fingertrack/fusion/input.h"
#include "fingertrack/hand/model_toml.h"

namespace fingertrack::fusion {

void ModelFitOptions::validate() const {
  fusion.validate();
  FT_CHECK_INPUT(fusion.calibration.enabled, "model fit options", "the calibration is disabled: nothing to fit");
  FT_CHECK_INPUT(name.find_first_of("\"\\\n") == std::string::npos, "model fit options", "name '", name,
                 "' holds a quote, backslash or line break");
}

ModelFit fit_hand_model(const Session& session, const HandModel& tmpl, const ModelFitOptions& options,
                        const std::string& where) {
  options.validate();
  const FusionInput in = make_fusion_input(session, tmpl, where, options.fusion.calibration.use_pose);
  ModelFit fit;
  fit.calibration = calibrate(in, tmpl, options.fusion);
  const CalibrationResult& c = fit.calibration;
  FT_CHECK_INPUT(c.ran, where, "the calibration did not run: ", c.message);
  FT_CHECK_INPUT(c.scale_on_bound == 0.0, where, "the calibration put a bone scale on its bound (", c.scale_on_bound,
                 "): the markers do not look like the template model (check the units, the mapping and the model)");
  HandModelTomlOptions to;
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
  fit.toml = hand_model_to_toml(tmpl, to);
  fit.model = HandModel::parse(fit.toml, "fitted model");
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
  return s + buf;
}

}  // namespace fingertrack::fusion
