#include "fingertrack/fusion/input.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/core/strings.h"
#include "fingertrack/fusion/stream_alignment.h"

namespace fingertrack::fusion {
namespace {

int find(const std::vector<std::string>& names, const std::string& n) {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == n) return int(i);
  return -1;
}

}  // namespace

FusionInput make_fusion_input(const io::Session& s, const hand::HandModel& model, const std::string& where,
                              bool with_pose) {
  FT_CHECK_INPUT(s.num_frames >= 2, where, "the session has ", s.num_frames,
                 " frames; fusion needs at least 2");
  FT_CHECK_INPUT(std::isfinite(s.fps) && s.fps > 0, where, "fps = ", s.fps, ": must be positive");
  FusionInput in;
  in.num_frames = s.num_frames;
  in.num_markers = model.num_markers();
  in.fps = s.fps;
  const int M = in.num_markers, SM = s.num_markers();
  std::vector<int> marker_src(static_cast<size_t>(M));
  std::vector<std::string> missing;
  for (int m = 0; m < M; ++m) {
    marker_src[size_t(m)] = find(s.marker_names, model.markers()[size_t(m)].name);
    if (marker_src[size_t(m)] < 0) missing.push_back(model.markers()[size_t(m)].name);
  }
  FT_CHECK_INPUT(missing.empty(), where, "model '", model.name(), "' marker(s) ",
                 core::join(missing), " are not in the session (its markers: ",
                 core::join(s.marker_names), "); check the mapping");
  std::vector<int> sensor_src;
  if (s.num_sensors() > 0 && model.num_sensors() > 0) {
    for (int j = 0; j < model.num_sensors(); ++j) {
      const int k = find(s.sensor_names, model.sensors()[size_t(j)].name);
      if (k < 0) missing.push_back(model.sensors()[size_t(j)].name);
      sensor_src.push_back(k);
    }
    FT_CHECK_INPUT(missing.empty(), where, "model '", model.name(), "' glove sensor(s) ",
                   core::join(missing), " are not in the session (its sensors: ",
                   core::join(s.sensor_names), "); check the mapping");
    in.num_sensors = model.num_sensors();
  }
  const size_t T = size_t(s.num_frames);
  FT_CHECK_INPUT(s.time.size() == T && s.markers_p_W.size() == T * size_t(SM) * 3 &&
                     s.markers_visible.size() == T * size_t(SM),
                 where, "marker arrays do not match ", T, " frames x ", SM, " markers");
  in.time = s.time;
  if (with_pose && s.has_calibration_pose()) {
    const auto first_at = [&](double t_s) {
      return int64_t(std::lower_bound(s.time.begin(), s.time.end(), t_s) - s.time.begin());
    };
    in.pose_begin = first_at(s.calibration_pose_begin_s);
    in.pose_end = first_at(s.calibration_pose_end_s);
    FT_CHECK_INPUT(in.has_pose(), where, "the calibration pose (", s.calibration_pose_begin_s, " to ",
                   s.calibration_pose_end_s, " s) covers no frame of the session (", s.time.front(), " to ",
                   s.time.back(), " s)");
  }
  in.p_W.assign(T * size_t(M) * 3, std::numeric_limits<double>::quiet_NaN());
  in.visible.assign(T * size_t(M), 0);
  for (size_t t = 0; t < T; ++t) {
    FT_CHECK_INPUT(std::isfinite(s.time[t]), where, "time of frame ", t, " is not finite");
    for (int m = 0; m < M; ++m) {
      const size_t src = t * size_t(SM) + size_t(marker_src[size_t(m)]);
      if (!s.markers_visible[src]) continue;
      const float* p = &s.markers_p_W[src * 3];
      FT_CHECK_INPUT(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]), where,
                     "frame ", t, ": marker ", model.markers()[size_t(m)].name,
                     " is visible but its position is not finite");
      double* d = &in.p_W[(t * size_t(M) + size_t(m)) * 3];
      for (int c = 0; c < 3; ++c) d[c] = double(p[c]);
      in.visible[t * size_t(M) + size_t(m)] = 1;
    }
  }
  if (in.num_sensors > 0) {
    const int S = in.num_sensors, SS = s.num_sensors();
    FT_CHECK_INPUT(s.imu_q_WS.size() == T * size_t(SS) * 4, where,
                   "/imu/q_WS does not match ", T, " frames x ", SS, " sensors");
    in.q_WS.resize(T * size_t(S) * 4);
    for (size_t t = 0; t < T; ++t) {
      for (int j = 0; j < S; ++j) {
        const float* q = &s.imu_q_WS[(t * size_t(SS) + size_t(sensor_src[size_t(j)])) * 4];
        double n2 = 0;
        for (int c = 0; c < 4; ++c) n2 += double(q[c]) * double(q[c]);
        FT_CHECK_INPUT(std::isfinite(n2) && n2 > 0.5 && n2 < 1.5, where, "frame ", t, ": sensor ",
                       model.sensors()[size_t(j)].name,
                       " has a quaternion that is not finite or not unit");
        const double inv = 1.0 / std::sqrt(n2);
        for (int c = 0; c < 4; ++c) in.q_WS[(t * size_t(S) + size_t(j)) * 4 + c] = double(q[c]) * inv;
      }
    }
  }
  return in;
}

void shift_glove(FusionInput* in, double shift_s) {
  if (!in->has_glove()) return;
  OrientationStream g;
  g.time = in->time;
  g.num_sensors = in->num_sensors;
  g.q_WS = in->q_WS;
  const ResampledOrientations r = resample_orientations(g, in->time, shift_s);
  const size_t S = size_t(in->num_sensors), T = size_t(in->num_frames);
  // Nearest covered frame for the ends the shifted stream leaves uncovered.
  int64_t first = -1, last = -1;
  for (size_t t = 0; t < T; ++t)
    if (r.covered[t]) { if (first < 0) first = int64_t(t); last = int64_t(t); }
  FT_ASSERT(first >= 0, "a glove shift of ", shift_s, " s leaves no frame covered");
  for (size_t t = 0; t < T; ++t) {
    const size_t src = r.covered[t] ? t : (int64_t(t) < first ? size_t(first) : size_t(last));
    for (size_t k = 0; k < S * 4; ++k) in->q_WS[t * S * 4 + k] = r.stream.q_WS[src * S * 4 + k];
  }
}

}  // namespace fingertrack::fusion
