#include "fingertrack/hand/model_toml.h"

#include <cmath>
#include <cstdio>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"
#include "fingertrack/core/rotation.h"

namespace fingertrack::hand {
namespace {

constexpr double kDeg = core::kDegPerRad;

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", std::abs(v) < 1e-15 ? 0.0 : v);
  std::string s = buf;
  // TOML floats need a '.' or an exponent to stay floats (integers are accepted too, but
  // a float reads more plainly).
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string vec(const Eigen::Vector3d& v, double scale = 1.0) {
  return "[" + num(v.x() * scale) + ", " + num(v.y() * scale) + ", " + num(v.z() * scale) + "]";
}

std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

std::string euler_deg(const Eigen::Quaterniond& q) {
  return vec(core::matrix_to_euler(q.normalized().toRotationMatrix(), core::EulerOrder::XYZ), kDeg);
}

}  // namespace

std::string hand_model_to_toml(const HandModel& m, const HandModelTomlOptions& o) {
  const char* where = "hand model TOML";
  FT_CHECK_INPUT(o.offset_P.empty() || int(o.offset_P.size()) == m.num_bones(), where, o.offset_P.size(),
                 " bone offsets for ", m.num_bones(), " bones");
  FT_CHECK_INPUT(o.p_BM.empty() || int(o.p_BM.size()) == m.num_markers(), where, o.p_BM.size(),
                 " marker positions for ", m.num_markers(), " markers");
  FT_CHECK_INPUT(o.R_BS.empty() || int(o.R_BS.size()) == m.num_sensors(), where, o.R_BS.size(),
                 " sensor mountings for ", m.num_sensors(), " sensors");
  FT_CHECK_INPUT(o.R_PB_rest.empty() || int(o.R_PB_rest.size()) == m.num_bones(), where, o.R_PB_rest.size(),
                 " rest rotations for ", m.num_bones(), " bones");
  FT_CHECK_INPUT(o.limits.empty() || int(o.limits.size()) == m.num_dofs(), where, o.limits.size(), " limits for ",
                 m.num_dofs(), " DoFs");
  FT_CHECK_INPUT(o.hand.empty() || o.hand == "left" || o.hand == "right", where, "hand '", o.hand,
                 "': expected left or right");
  std::string s;
  if (!o.comment.empty()) {
    size_t pos = 0;
    while (pos <= o.comment.size()) {
      const size_t e = std::min(o.comment.find('\n', pos), o.comment.size());
      s += "# " + o.comment.substr(pos, e - pos) + "\n";
      pos = e + 1;
    }
    s += "\n";
  }
  s += "[model]\nname = " + quoted(o.name.empty() ? m.name() : o.name) + "\n";
  s += "hand = " + quoted(o.hand.empty() ? m.hand_side() : o.hand) + "\nformat_version = 1\n";
  if (!o.description.empty()) s += "description = " + quoted(o.description) + "\n";
  s += "\n[shape]\nlength_axis = " + vec(o.length_axis_H.value_or(m.length_axis_H())) +
       "\nwidth_axis = " + vec(o.width_axis_H.value_or(m.width_axis_H())) + "\n";
  static const char* kAxis[3] = {"x", "y", "z"};
  for (int b = 0; b < m.num_bones(); ++b) {
    const BoneSpec& bs = m.bones()[size_t(b)];
    s += "\n[[bone]]\nname = " + quoted(bs.name) + "\n";
    if (bs.parent < 0) continue;  // the root holds only its name
    s += "parent = " + quoted(m.bones()[size_t(bs.parent)].name) + "\n";
    s += "finger = " + quoted(bs.finger) + "\n";
    s += "offset = " + vec(o.offset_P.empty() ? bs.offset_P : o.offset_P[size_t(b)]) + "\n";
    const Eigen::Quaterniond& rest = o.R_PB_rest.empty() ? bs.R_PB_rest : o.R_PB_rest[size_t(b)];
    if (rest.angularDistance(Eigen::Quaterniond::Identity()) > 1e-15)
      s += "rest_euler_deg = " + euler_deg(rest) + "\n";
    if (bs.num_dofs > 0) {
      std::string axes, limits;
      for (int k = 0; k < bs.num_dofs; ++k) {
        const int j = bs.first_dof + k;
        const DofSpec& d = m.dofs()[size_t(j)];
        const double lo = o.limits.empty() ? d.lower : o.limits[size_t(j)].x();
        const double hi = o.limits.empty() ? d.upper : o.limits[size_t(j)].y();
        axes += std::string(k ? ", " : "") + "\"" + kAxis[d.axis] + "\"";
        limits += std::string(k ? ", " : "") + "[" + num(lo * kDeg) + ", " + num(hi * kDeg) + "]";
      }
      s += "dofs = [" + axes + "]\nlimits_deg = [" + limits + "]\n";
    }
    if (bs.radius > 0) s += "radius = " + num(bs.radius) + "\n";
  }
  for (int i = 0; i < m.num_markers(); ++i) {
    const MarkerSpec& mk = m.markers()[size_t(i)];
    s += "\n[[marker]]\nname = " + quoted(mk.name) + "\nbone = " + quoted(m.bones()[size_t(mk.bone)].name) + "\n";
    s += "position = " + vec(o.p_BM.empty() ? mk.p_BM : o.p_BM[size_t(i)]) + "\n";
    if (mk.alignment) s += "alignment = true\n";
  }
  for (int i = 0; i < m.num_sensors(); ++i) {
    const SensorSpec& ss = m.sensors()[size_t(i)];
    s += "\n[[sensor]]\nname = " + quoted(ss.name) + "\nbone = " + quoted(m.bones()[size_t(ss.bone)].name) + "\n";
    s += "mount_euler_deg = " + euler_deg(o.R_BS.empty() ? ss.R_BS : o.R_BS[size_t(i)]) + "\n";
  }
  return s;
}

}  // namespace fingertrack::hand
