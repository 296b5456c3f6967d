#include "fingertrack/io/recording.h"

#include <cmath>
#include <limits>
#include <set>

#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"

namespace fingertrack::io {

namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
}

int MarkerRecording::marker_index(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return int(i);
  return -1;
}

void MarkerRecording::resize(int64_t frames) {
  FT_ASSERT(frames >= 0, "negative frame count ", frames);
  FT_ASSERT(rate_hz > 0, "MarkerRecording::resize needs rate_hz, got ", rate_hz);
  const size_t M = names.size();
  time.resize(size_t(frames));
  for (int64_t t = 0; t < frames; ++t) time[size_t(t)] = double(t) / rate_hz;
  p.assign(size_t(frames) * M * 3, kNaN);
  visible.assign(size_t(frames) * M, 0);
}

void MarkerRecording::set(int64_t t, int m, const Eigen::Vector3f& p_W) {
  const size_t i = size_t(t) * names.size() + size_t(m);
  for (int k = 0; k < 3; ++k) p[i * 3 + k] = p_W[k];
  visible[i] = 1;
}

void MarkerRecording::set_missing(int64_t t, int m) {
  const size_t i = size_t(t) * names.size() + size_t(m);
  for (int k = 0; k < 3; ++k) p[i * 3 + k] = kNaN;
  visible[i] = 0;
}

Eigen::Vector3f MarkerRecording::position(int64_t t, int m) const {
  const size_t i = (size_t(t) * names.size() + size_t(m)) * 3;
  return Eigen::Vector3f(p[i], p[i + 1], p[i + 2]);
}

void validate_marker_recording(const MarkerRecording& r, const std::string& where) {
  FT_CHECK_INPUT(std::isfinite(r.rate_hz) && r.rate_hz > 0, where,
                 "rate_hz is ", r.rate_hz, "; expected a positive frame rate");
  std::set<std::string> seen;
  for (const std::string& n : r.names) {
    FT_CHECK_INPUT(!n.empty(), where, "a marker has an empty name");
    FT_CHECK_INPUT(seen.insert(n).second, where, "marker name '", n, "' appears twice");
  }
  const size_t T = r.time.size(), M = r.names.size();
  FT_CHECK_INPUT(r.p.size() == T * M * 3, where, "p has ", r.p.size(), " values; expected T*M*3 = ",
                 T * M * 3, " (T = ", T, ", M = ", M, ")");
  FT_CHECK_INPUT(r.visible.size() == T * M, where, "visible has ", r.visible.size(),
                 " values; expected T*M = ", T * M);
  for (size_t t = 0; t < T; ++t) {
    FT_CHECK_INPUT(std::isfinite(r.time[t]), where, "time of frame ", t, " is not finite");
    FT_CHECK_INPUT(t == 0 || r.time[t] > r.time[t - 1], where, "time of frame ", t, " (",
                   r.time[t], " s) does not increase after frame ", t - 1, " (", r.time[t - 1],
                   " s)");
  }
  for (size_t i = 0; i < T * M; ++i) {
    const uint8_t v = r.visible[i];
    FT_CHECK_INPUT(v <= 1, where, "visible of frame ", i / M, " marker '", r.names[i % M],
                   "' is ", int(v), "; expected 0 or 1");
    for (int k = 0; k < 3; ++k) {
      const float x = r.p[i * 3 + k];
      if (v) {
        FT_CHECK_INPUT(std::isfinite(x), where, "frame ", i / M, " marker '", r.names[i % M],
                       "' is visible but its position is not finite");
      } else {
        FT_CHECK_INPUT(std::isnan(x), where, "frame ", i / M, " marker '", r.names[i % M],
                       "' is not visible but its position is not NaN");
      }
    }
  }
}

MarkerRecording slice_recording(const MarkerRecording& rec, double start_s, double end_s,
                                const std::string& where, const std::string& range) {
  if (std::isnan(start_s) && std::isnan(end_s)) return rec;
  MarkerRecording out = rec;
  out.time.clear();
  out.p.clear();
  out.visible.clear();
  const size_t M = size_t(rec.num_markers());
  for (int64_t t = 0; t < rec.num_frames(); ++t) {
    const double x = rec.time[size_t(t)];
    if ((!std::isnan(start_s) && x < start_s) || (!std::isnan(end_s) && x >= end_s)) continue;
    out.time.push_back(x);
    out.p.insert(out.p.end(), rec.p.begin() + long(size_t(t) * M * 3), rec.p.begin() + long(size_t(t + 1) * M * 3));
    out.visible.insert(out.visible.end(), rec.visible.begin() + long(size_t(t) * M),
                       rec.visible.begin() + long(size_t(t + 1) * M));
  }
  FT_CHECK_INPUT(out.time.size() >= 2, where, range, ": ", std::isnan(start_s) ? 0.0 : start_s, " to ",
                 std::isnan(end_s) ? INFINITY : end_s, " s holds ", out.time.size(), " frames of ", rec.source,
                 " (it spans ", rec.time.empty() ? 0.0 : rec.time.front(), " to ",
                 rec.time.empty() ? 0.0 : rec.time.back(), " s)");
  // An end past the recording's (a file shorter than thought, or of another rate than
  // thought) gives a shorter piece than the range says: not an error, but said.
  const double dt = rec.time.size() >= 2 ? (rec.time.back() - rec.time.front()) / double(rec.time.size() - 1) : 0.0;
  if (!std::isnan(end_s) && end_s > rec.time.back() + 1.5 * dt)
    core::log_warn(where, ": ", range, ": end_s = ", end_s, " s is past the end of ", rec.source, " (its last frame is at ",
                   rec.time.back(), " s): the piece holds ", out.time.front(), " to ", out.time.back(), " s");
  return out;
}

const char* to_string(BvhChannel c) {
  switch (c) {
    case BvhChannel::kXposition: return "Xposition";
    case BvhChannel::kYposition: return "Yposition";
    case BvhChannel::kZposition: return "Zposition";
    case BvhChannel::kXrotation: return "Xrotation";
    case BvhChannel::kYrotation: return "Yrotation";
    case BvhChannel::kZrotation: return "Zrotation";
  }
  return "?";
}

bool GloveJoint::has_position_channels() const {
  for (BvhChannel c : channels)
    if (!is_rotation(c)) return true;
  return false;
}

int GloveJoint::num_rotation_channels() const {
  int n = 0;
  for (BvhChannel c : channels) n += is_rotation(c) ? 1 : 0;
  return n;
}

int GloveRecording::joint_index(const std::string& name) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return int(i);
  return -1;
}

std::vector<std::string> GloveRecording::joint_names() const {
  std::vector<std::string> out;
  out.reserve(joints.size());
  for (const GloveJoint& j : joints) out.push_back(j.name);
  return out;
}

void GloveRecording::resize(int64_t frames) {
  FT_ASSERT(frames >= 0, "negative frame count ", frames);
  const size_t J = joints.size();
  time.resize(size_t(frames));
  for (int64_t t = 0; t < frames; ++t) time[size_t(t)] = double(t) * frame_time_s;
  q_PJ.assign(size_t(frames) * J * 4, 0.0);
  p_PJ.assign(size_t(frames) * J * 3, 0.0);
  for (size_t t = 0; t < size_t(frames); ++t) {
    for (size_t j = 0; j < J; ++j) {
      q_PJ[(t * J + j) * 4] = 1.0;
      for (int k = 0; k < 3; ++k) p_PJ[(t * J + j) * 3 + k] = joints[j].offset_P[k];
    }
  }
}

Eigen::Quaterniond GloveRecording::rotation(int64_t t, int j) const {
  const double* q = &q_PJ[(size_t(t) * joints.size() + size_t(j)) * 4];
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
}

Eigen::Vector3d GloveRecording::translation(int64_t t, int j) const {
  const double* p = &p_PJ[(size_t(t) * joints.size() + size_t(j)) * 3];
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

void validate_glove_recording(const GloveRecording& g, const std::string& where) {
  FT_CHECK_INPUT(std::isfinite(g.frame_time_s) && g.frame_time_s > 0, where, "frame time is ",
                 g.frame_time_s, " s; expected a positive number");
  FT_CHECK_INPUT(!g.joints.empty(), where, "the skeleton has no joints");
  std::set<std::string> seen;
  for (size_t j = 0; j < g.joints.size(); ++j) {
    const GloveJoint& jt = g.joints[j];
    FT_CHECK_INPUT(!jt.name.empty(), where, "joint ", j, " has an empty name");
    FT_CHECK_INPUT(seen.insert(jt.name).second, where, "joint name '", jt.name, "' appears twice");
    FT_CHECK_INPUT(jt.parent >= -1 && jt.parent < int(j), where, "joint '", jt.name,
                   "' has parent index ", jt.parent, "; parents must come before children");
    FT_CHECK_INPUT(jt.offset_P.allFinite(), where, "joint '", jt.name, "' has a non-finite OFFSET");
    for (const Eigen::Vector3d& e : jt.end_sites_P)
      FT_CHECK_INPUT(e.allFinite(), where, "End Site of joint '", jt.name, "' is not finite");
    int used[6] = {0, 0, 0, 0, 0, 0};
    for (BvhChannel c : jt.channels) {
      FT_CHECK_INPUT(++used[int(c)] == 1, where, "joint '", jt.name, "' lists channel ",
                     to_string(c), " twice");
    }
  }
  const size_t T = g.time.size(), J = g.joints.size();
  FT_CHECK_INPUT(g.q_PJ.size() == T * J * 4, where, "q_PJ has ", g.q_PJ.size(),
                 " values; expected T*J*4 = ", T * J * 4);
  FT_CHECK_INPUT(g.p_PJ.size() == T * J * 3, where, "p_PJ has ", g.p_PJ.size(),
                 " values; expected T*J*3 = ", T * J * 3);
  for (size_t t = 0; t < T; ++t) {
    FT_CHECK_INPUT(std::isfinite(g.time[t]) && (t == 0 || g.time[t] > g.time[t - 1]), where,
                   "time of frame ", t, " is not finite and increasing");
    for (size_t j = 0; j < J; ++j) {
      const double* q = &g.q_PJ[(t * J + j) * 4];
      const double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
      FT_CHECK_INPUT(std::isfinite(n2) && std::abs(n2 - 1.0) < 1e-6, where, "frame ", t,
                     " joint '", g.joints[j].name, "': rotation is not a unit quaternion");
      const double* p = &g.p_PJ[(t * J + j) * 3];
      FT_CHECK_INPUT(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]), where,
                     "frame ", t, " joint '", g.joints[j].name, "': translation is not finite");
    }
  }
}

std::vector<double> glove_world_rotations(const GloveRecording& g) {
  const size_t T = g.time.size(), J = g.joints.size();
  std::vector<double> out(T * J * 4);
  std::vector<Eigen::Quaterniond> q_WJ(J);
  for (size_t t = 0; t < T; ++t) {
    for (size_t j = 0; j < J; ++j) {
      const Eigen::Quaterniond q_PJ = g.rotation(int64_t(t), int(j));
      const int parent = g.joints[j].parent;
      FT_ASSERT(parent < int(j), "joint ", j, " comes before its parent ", parent);
      q_WJ[j] = parent < 0 ? q_PJ : (q_WJ[size_t(parent)] * q_PJ).normalized();
      Eigen::Quaterniond q = q_WJ[j];
      if (q.w() < 0) q.coeffs() = -q.coeffs();
      double* o = &out[(t * J + j) * 4];
      o[0] = q.w();
      o[1] = q.x();
      o[2] = q.y();
      o[3] = q.z();
    }
  }
  return out;
}

}  // namespace fingertrack::io
