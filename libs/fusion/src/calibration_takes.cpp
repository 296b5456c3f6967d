// Calibration of one subject over several takes: pool, calibrate once, hand back per take.
#include <algorithm>

#include "fingertrack/core/error.h"
#include "fingertrack/fusion/calibration.h"

namespace fingertrack::fusion {

namespace {

// Seconds between pooled takes: the glove heading walks' weight over it (~0.1 / sqrt(s))
// is negligible, and frame spacing rules never join two takes.
constexpr double kTakeGapS = 1e4;

}  // namespace

std::vector<CalibrationResult> calibrate_takes(const std::vector<const FusionInput*>& takes,
                                               const hand::HandModel& model, const FusionOptions& options) {
  FT_ASSERT(!takes.empty(), "calibrate_takes without takes");
  if (takes.size() == 1) return {calibrate(*takes[0], model, options)};
  FusionInput pooled;
  pooled.num_markers = takes[0]->num_markers;
  pooled.num_sensors = takes[0]->num_sensors;
  pooled.fps = takes[0]->fps;
  std::vector<int64_t> first(takes.size() + 1, 0);
  double t0 = 0.0;
  for (size_t i = 0; i < takes.size(); ++i) {
    const FusionInput& in = *takes[i];
    FT_ASSERT(in.num_markers == pooled.num_markers && in.num_sensors == pooled.num_sensors,
              "takes of one subject differ in markers / sensors");
    first[i] = pooled.num_frames;
    if (in.has_pose() && !pooled.has_pose()) {
      pooled.pose_begin = pooled.num_frames + in.pose_begin;
      pooled.pose_end = pooled.num_frames + in.pose_end;
    }
    const double start = in.time.empty() ? 0.0 : in.time.front();
    for (double t : in.time) pooled.time.push_back(t0 + (t - start));
    pooled.p_W.insert(pooled.p_W.end(), in.p_W.begin(), in.p_W.end());
    pooled.visible.insert(pooled.visible.end(), in.visible.begin(), in.visible.end());
    pooled.q_WS.insert(pooled.q_WS.end(), in.q_WS.begin(), in.q_WS.end());
    pooled.num_frames += in.num_frames;
    t0 = (pooled.time.empty() ? 0.0 : pooled.time.back()) + kTakeGapS;
  }
  first[takes.size()] = pooled.num_frames;
  const CalibrationResult all = calibrate(pooled, model, options);
  std::vector<CalibrationResult> out(takes.size(), all);
  for (size_t i = 0; i < takes.size(); ++i) {
    out[i].frames.clear();
    for (const CalibrationFrame& f : all.frames) {
      if (f.frame < first[i] || f.frame >= first[i + 1]) continue;
      CalibrationFrame g = f;
      g.frame -= first[i];
      out[i].frames.push_back(std::move(g));
    }
    out[i].message = all.message + " (pooled over " + std::to_string(takes.size()) + " takes)";
  }
  return out;
}

}  // namespace fingertrack::fusion
