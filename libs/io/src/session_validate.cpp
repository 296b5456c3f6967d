// Session consistency rules (documented at validate_session in session.h) and resize.
#include <cmath>
#include <limits>
#include <set>

#include "fingertrack/core/error.h"
#include "session_internal.h"

namespace fingertrack::io {
namespace {

using core::detail::concat;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kUnitQuatTolerance = 1e-3;

void check_names(const std::vector<std::string>& names, const char* attr,
                 const std::string& where) {
  std::set<std::string> seen;
  for (size_t i = 0; i < names.size(); ++i) {
    FT_CHECK_INPUT(!names[i].empty(), where, "attribute ", attr, ": name ", i, " is empty");
    FT_CHECK_INPUT(seen.insert(names[i]).second, where, "attribute ", attr, ": name '",
                   names[i], "' appears more than once");
  }
}

// `dims` is the expected shape with symbolic names, e.g. "T x M x 3".
template <typename V>
void check_size(const V& v, int64_t expected, const char* path, const char* dims,
                const std::string& where) {
  FT_CHECK_INPUT(int64_t(v.size()) == expected, where, path, ": ", v.size(),
                 " values, expected ", dims, " = ", expected);
}

void check_flags(const std::vector<uint8_t>& v, const char* path, int64_t width,
                 const std::string& where) {
  for (size_t i = 0; i < v.size(); ++i) {
    FT_CHECK_INPUT(v[i] <= 1, where, path, ": frame ", int64_t(i) / width,
                   (width > 1 ? concat(" column ", int64_t(i) % width) : std::string()),
                   " holds ", int(v[i]), ", expected 0 or 1");
  }
}

bool unit_quaternion(const float* q) {
  double n2 = 0.0;
  for (int k = 0; k < 4; ++k) {
    if (!std::isfinite(q[k])) return false;
    n2 += double(q[k]) * q[k];
  }
  return std::abs(std::sqrt(n2) - 1.0) <= kUnitQuatTolerance;
}

// Checks an angles [T,J] + X_WH [T,7] pair; frames where `required(t)` is false may hold
// anything (NaN included).
template <typename Required>
void check_angles_pose(const Session& s, const std::vector<float>& angles,
                       const std::vector<float>& X_WH, const char* group,
                       const std::string& where, Required required) {
  const int64_t T = s.num_frames, J = s.num_joints();
  for (int64_t t = 0; t < T; ++t) {
    if (!required(t)) continue;
    for (int64_t j = 0; j < J; ++j) {
      FT_CHECK_INPUT(std::isfinite(angles[t * J + j]), where, "/", group, "/angles: frame ", t,
                     " angle ", s.joint_names[j], " is not finite");
    }
    const float* X = &X_WH[t * 7];
    FT_CHECK_INPUT(std::isfinite(X[0]) && std::isfinite(X[1]) && std::isfinite(X[2]), where,
                   "/", group, "/X_WH: frame ", t, " position is not finite");
    FT_CHECK_INPUT(unit_quaternion(X + 3), where, "/", group, "/X_WH: frame ", t,
                   " quaternion (w, x, y, z) = (", X[3], ", ", X[4], ", ", X[5], ", ", X[6],
                   ") is not a finite unit quaternion");
  }
}

void validate_markers(const Session& s, const std::string& where) {
  const int64_t T = s.num_frames, M = s.num_markers();
  check_size(s.time, T, "/time", "T", where);
  check_size(s.markers_p_W, T * M * 3, "/markers/p_W", "T x M x 3", where);
  check_size(s.markers_visible, T * M, "/markers/visible", "T x M", where);
  for (int64_t t = 0; t < T; ++t) {
    FT_CHECK_INPUT(std::isfinite(s.time[t]), where, "/time: frame ", t, " is not finite");
    FT_CHECK_INPUT(t == 0 || s.time[t] >= s.time[t - 1], where, "/time: frame ", t, " (",
                   s.time[t], " s) is earlier than frame ", t - 1, " (", s.time[t - 1],
                   " s); time must not decrease");
  }
  check_flags(s.markers_visible, "/markers/visible", M, where);
  const bool filled_ok = s.pred_filled.size() == s.markers_visible.size();
  for (int64_t t = 0; t < T; ++t) {
    for (int64_t m = 0; m < M; ++m) {
      const float* p = &s.markers_p_W[(t * M + m) * 3];
      if (s.markers_visible[t * M + m]) {
        FT_CHECK_INPUT(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]), where,
                       "/markers/p_W: frame ", t, " marker ", s.marker_names[m],
                       " is visible but its position is not finite");
      } else if (filled_ok && s.pred_filled[t * M + m]) {
        // A prediction session (track --h5): hidden in the input, position filled by the
        // runtime (or NaN where it had no estimate), never half of each.
        const bool finite = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
        const bool nan = std::isnan(p[0]) && std::isnan(p[1]) && std::isnan(p[2]);
        FT_CHECK_INPUT(finite || nan, where, "/markers/p_W: frame ", t, " marker ",
                       s.marker_names[m], " is flagged in /pred/filled but its position is ",
                       "neither finite nor NaN in all 3 coordinates");
      } else {
        FT_CHECK_INPUT(std::isnan(p[0]) && std::isnan(p[1]) && std::isnan(p[2]), where,
                       "/markers/p_W: frame ", t, " marker ", s.marker_names[m],
                       " is not visible but its position is not NaN (a hidden marker must be "
                       "NaN in all 3 coordinates)");
      }
    }
  }
}

void validate_imu(const Session& s, const std::string& where) {
  const int64_t T = s.num_frames, S = s.num_sensors();
  check_size(s.imu_q_WS, T * S * 4, "/imu/q_WS", "T x S x 4", where);
  for (int64_t t = 0; t < T; ++t) {
    for (int64_t k = 0; k < S; ++k) {
      const float* q = &s.imu_q_WS[(t * S + k) * 4];
      FT_CHECK_INPUT(unit_quaternion(q), where, "/imu/q_WS: frame ", t, " sensor ",
                     s.sensor_names[k], " (w, x, y, z) = (", q[0], ", ", q[1], ", ", q[2], ", ",
                     q[3], ") is not a finite unit quaternion");
    }
  }
}

void check_group_needs_joints(const Session& s, const char* group, const std::string& where) {
  FT_CHECK_INPUT(s.num_joints() > 0, where, "group /", group,
                 " is present but attribute joint_names is empty");
}

void validate_truth(const Session& s, const std::string& where) {
  if (s.truth_angles.empty() && s.truth_X_WH.empty()) return;
  check_group_needs_joints(s, "truth", where);
  const int64_t T = s.num_frames, J = s.num_joints();
  check_size(s.truth_angles, T * J, "/truth/angles", "T x J", where);
  check_size(s.truth_X_WH, T * 7, "/truth/X_WH", "T x 7", where);
  check_angles_pose(s, s.truth_angles, s.truth_X_WH, "truth", where, [](int64_t) { return true; });
}

void validate_fused(const Session& s, const std::string& where) {
  if (s.fused_angles.empty() && s.fused_X_WH.empty() && s.fused_valid.empty() &&
      s.fused_residual.empty())
    return;
  check_group_needs_joints(s, "fused", where);
  const int64_t T = s.num_frames, J = s.num_joints();
  check_size(s.fused_angles, T * J, "/fused/angles", "T x J", where);
  check_size(s.fused_X_WH, T * 7, "/fused/X_WH", "T x 7", where);
  check_size(s.fused_valid, T, "/fused/valid", "T", where);
  check_size(s.fused_residual, T * 2, "/fused/residual", "T x 2", where);
  check_flags(s.fused_valid, "/fused/valid", 1, where);
  const auto valid = [&](int64_t t) { return s.fused_valid[t] == 1; };
  check_angles_pose(s, s.fused_angles, s.fused_X_WH, "fused", where, valid);
  for (int64_t t = 0; t < T; ++t) {
    if (!valid(t)) continue;
    for (int k = 0; k < 2; ++k) {
      const float r = s.fused_residual[t * 2 + k];
      FT_CHECK_INPUT(std::isfinite(r) && r >= 0.0f, where, "/fused/residual: frame ", t,
                     " column ", k, " is ", r, ", expected a finite value >= 0 on a valid frame");
    }
  }
}

void validate_pred(const Session& s, const std::string& where) {
  if (s.pred_angles.empty() && s.pred_X_WH.empty() && s.pred_filled.empty()) return;
  // No joint check: a marker-only model fills markers and predicts no angles (J = 0).
  const int64_t T = s.num_frames, J = s.num_joints(), M = s.num_markers();
  check_size(s.pred_angles, T * J, "/pred/angles", "T x J", where);
  check_size(s.pred_X_WH, T * 7, "/pred/X_WH", "T x 7", where);
  check_size(s.pred_filled, T * M, "/pred/filled", "T x M", where);
  check_flags(s.pred_filled, "/pred/filled", M, where);
}

}  // namespace

namespace detail {

void validate_session_attributes(const Session& s, const std::string& where) {
  FT_CHECK_INPUT(s.format_version >= kOldestSessionFormatVersion && s.format_version <= kSessionFormatVersion,
                 where, "attribute format_version is ", s.format_version, ", this fingertrack reads versions ",
                 kOldestSessionFormatVersion, " to ", kSessionFormatVersion);
  FT_CHECK_INPUT(!s.subject.empty(), where, "attribute subject is empty");
  FT_CHECK_INPUT(!s.session.empty(), where, "attribute session is empty");
  FT_CHECK_INPUT(s.hand == "left" || s.hand == "right", where, "attribute hand is '", s.hand,
                 "', expected 'left' or 'right'");
  FT_CHECK_INPUT(std::isfinite(s.fps) && s.fps > 0.0 && s.fps <= 10000.0, where, "attribute fps is ", s.fps,
                 ", expected a value in (0, 10000] Hz");
  if (s.has_calibration_pose())
    FT_CHECK_INPUT(std::isfinite(s.calibration_pose_begin_s) && std::isfinite(s.calibration_pose_end_s) &&
                       s.calibration_pose_begin_s < s.calibration_pose_end_s,
                   where, "attributes calibration_pose_begin_s / _end_s are ", s.calibration_pose_begin_s, " / ",
                   s.calibration_pose_end_s, ", expected finite values with begin < end");
  FT_CHECK_INPUT(s.num_frames >= 0, where, "num_frames is ", s.num_frames, ", expected >= 0");
  check_names(s.marker_names, "marker_names", where);
  check_names(s.sensor_names, "sensor_names", where);
  check_names(s.joint_names, "joint_names", where);
}

void validate_session_parts(const Session& s, const std::string& where, const SessionParts& parts) {
  validate_session_attributes(s, where);
  if (parts.markers) validate_markers(s, where);
  if (parts.imu) validate_imu(s, where);
  if (parts.truth) validate_truth(s, where);
  if (parts.fused) validate_fused(s, where);
  if (parts.pred) validate_pred(s, where);
}

}  // namespace detail

void validate_session(const Session& s, const std::string& where) {
  detail::validate_session_parts(s, where, detail::SessionParts{});
}

void Session::resize(int64_t frames) {
  FT_ASSERT(frames >= 0, "Session::resize to ", frames, " frames");
  FT_ASSERT(std::isfinite(fps) && fps > 0.0, "Session::resize needs fps > 0, not ", fps);
  const int64_t M = num_markers(), S = num_sensors();
  num_frames = frames;
  time.resize(size_t(frames));
  for (int64_t t = 0; t < frames; ++t) time[t] = double(t) / fps;
  markers_p_W.assign(size_t(frames * M * 3), kNaN);
  markers_visible.assign(size_t(frames * M), 0);
  imu_q_WS.assign(size_t(frames * S * 4), 0.0f);
  for (int64_t i = 0; i < frames * S; ++i) imu_q_WS[i * 4] = 1.0f;
  for (auto* v : {&truth_angles, &truth_X_WH, &fused_angles, &fused_X_WH, &fused_residual,
                  &pred_angles, &pred_X_WH})
    v->clear();
  fused_valid.clear();
  pred_filled.clear();
}

}  // namespace fingertrack::io
