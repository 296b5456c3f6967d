// FusionSummary as JSON (the .fusion.json beside the session) and as terminal text.
#include <nlohmann/json.hpp>

#include <cstdio>

#include "fingertrack/core/units.h"
#include "fingertrack/fusion/fuse.h"

namespace fingertrack::fusion {
namespace {

nlohmann::json angle_json(const AngleError& e) {
  if (!e.available) return nullptr;
  return {{"frames", e.frames}, {"rmse_deg", e.rmse_deg}, {"mae_deg", e.mae_deg}, {"max_deg", e.max_deg}};
}

nlohmann::json calibration_json(const CalibrationResult& c, const FusionSummary& s) {
  nlohmann::json j;
  j["ran"] = c.ran;
  j["message"] = c.message;
  j["scale_mode"] = to_string(c.layout.mode);
  if (!c.ran) return j;
  j["frames"] = c.frames.size();
  j["min_visible_markers"] = c.min_visible_used;
  j["calibration_pose_frames"] = c.pose_frames_used;
  j["marker_rms_mm"] = c.marker_rms_m * core::kMmPerM;
  j["marker_rms_mm_model_geometry"] = c.initial_marker_rms_m * core::kMmPerM;
  if (s.glove) j["glove_rms_deg"] = c.glove_rms_rad * core::kDegPerRad;
  j["iterations"] = c.iterations;
  j["time_s"] = c.time_s;
  if (c.layout.palm) j["palm_scale"] = {{"length", c.palm_length_scale}, {"width", c.palm_width_scale}};
  nlohmann::json scales = nlohmann::json::object();
  for (int g = 0; g < c.layout.num_groups(); ++g) scales[c.layout.group_names[size_t(g)]] = c.group_scales[size_t(g)];
  j["scales"] = scales;
  nlohmann::json offsets = nlohmann::json::array();
  for (const Eigen::Vector3d& d : c.marker_offsets_m)
    offsets.push_back({d.x() * core::kMmPerM, d.y() * core::kMmPerM, d.z() * core::kMmPerM});
  j["marker_offsets_mm"] = offsets;
  if (s.glove) {
    nlohmann::json mounts = nlohmann::json::array();
    for (const Eigen::Vector3d& m : c.mount_rotvec)
      mounts.push_back({m.x() * core::kDegPerRad, m.y() * core::kDegPerRad, m.z() * core::kDegPerRad});
    j["mount_rotvec_deg"] = mounts;
  }
  return j;
}

}  // namespace

std::string FusionSummary::to_json() const {
  nlohmann::json j;
  j["file"] = file;
  j["session"] = session;
  j["subject"] = subject;
  j["source"] = source;
  j["hand_model"] = hand_model;
  j["frames"] = frames;
  j["fps"] = fps;
  j["markers"] = markers;
  j["sensors"] = sensors;
  j["joints"] = joints;
  j["glove"] = glove;
  if (offset_estimated) {
    j["time_offset"] = {{"ok", offset.ok}, {"offset_s", offset.offset_s}, {"correlation", offset.correlation},
                        {"applied", offset_applied}, {"message", offset.message}};
  }
  j["calibration"] = calibration_json(calibration, *this);
  nlohmann::json inv = nlohmann::json::object();
  for (int r = 1; r < kNumInvalidReasons; ++r)
    if (invalid[size_t(r)] > 0) inv[to_string(InvalidReason(r))] = invalid[size_t(r)];
  j["tracking"] = {{"valid_frames", valid_frames},
                   {"invalid_frames", frames - valid_frames},
                   {"invalid_reasons", inv},
                   {"marker_rms_mm", marker_rms_mm},
                   {"glove_rms_deg", glove ? nlohmann::json(glove_rms_deg) : nlohmann::json(nullptr)},
                   {"mean_iterations", mean_iterations},
                   {"time_s", tracking_time_s},
                   {"frames_per_s", frames_per_s}};
  j["angle_error_vs_truth"] = {{"fused", angle_json(fused)},
                               {"glove_only", angle_json(glove_only)},
                               {"markers_only_ik", angle_json(ik)}};
  j["total_time_s"] = total_time_s;
  return j.dump(2) + "\n";
}

std::string FusionSummary::to_text() const {
  char buf[512];
  std::string out;
  std::snprintf(buf, sizeof buf, "%s: %lld frames, %d markers, %d sensors%s\n",
                session.empty() ? file.c_str() : session.c_str(), (long long)frames, markers, sensors,
                glove ? "" : " (markers only)");
  out += buf;
  if (offset_estimated) {
    std::snprintf(buf, sizeof buf, "  time offset glove->markers: %.1f ms (corr %.2f)%s\n",
                  offset.offset_s * 1000.0, offset.correlation,
                  offset_applied ? ", applied" : offset.ok ? "" : (" - " + offset.message).c_str());
    out += buf;
  }
  out += "  " + calibration.message + "\n";
  if (calibration.ran) {
    std::snprintf(buf, sizeof buf, "  calibration: marker RMS %.2f mm (model geometry %.2f mm), %.1f s",
                  calibration.marker_rms_m * core::kMmPerM, calibration.initial_marker_rms_m * core::kMmPerM,
                  calibration.time_s);
    out += buf;
    if (calibration.layout.palm) {
      std::snprintf(buf, sizeof buf, ", palm scale %.3f x %.3f", calibration.palm_length_scale,
                    calibration.palm_width_scale);
      out += buf;
    }
    out += "\n";
  }
  std::snprintf(buf, sizeof buf,
                "  tracking: %lld/%lld valid, marker RMS %.2f mm", (long long)valid_frames,
                (long long)frames, marker_rms_mm);
  out += buf;
  if (glove) {
    std::snprintf(buf, sizeof buf, ", glove RMS %.2f deg", glove_rms_deg);
    out += buf;
  }
  std::snprintf(buf, sizeof buf, ", %.1f it/frame, %.0f frames/s\n", mean_iterations, frames_per_s);
  out += buf;
  for (int r = 1; r < kNumInvalidReasons; ++r) {
    if (invalid[size_t(r)] == 0) continue;
    std::snprintf(buf, sizeof buf, "    invalid: %lld %s\n", (long long)invalid[size_t(r)],
                  to_string(InvalidReason(r)));
    out += buf;
  }
  auto line = [&](const char* name, const AngleError& e) {
    if (!e.available) return;
    std::snprintf(buf, sizeof buf, "  %-16s RMSE %.2f deg, MAE %.2f deg (%lld frames)\n", name, e.rmse_deg,
                  e.mae_deg, (long long)e.frames);
    out += buf;
  };
  if (fused.available) out += "  angle error vs truth:\n";
  line("fused", fused);
  line("glove only", glove_only);
  line("markers-only IK", ik);
  return out;
}

}  // namespace fingertrack::fusion
