#include "fingertrack/sim/replay.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/core/toml_reader.h"

namespace fingertrack::sim {

ReplayMapping parse_replay_mapping(const std::string& toml_text, const std::string& source) {
  const toml::table root = core::parse_toml_text(toml_text, source);
  core::TomlReader r(root, source, "");
  ReplayMapping m;
  m.source = source;
  const toml::array* arr = r.array("channel");
  r.finish();
  if (!arr || arr->empty()) throw core::InputError(source, "no [[channel]] entries");
  int i = 0;
  for (const toml::node& n : *arr) {
    const std::string prefix = "channel[" + std::to_string(i++) + "]";
    const toml::table* t = n.as_table();
    if (!t) throw core::InputError(source, "'" + prefix + "' must be a table ([[channel]])");
    core::TomlReader c(*t, source, prefix);
    ChannelMap e;
    e.joint = c.get_string("joint", "");
    e.channel = c.get_string("channel", "");
    e.dof = c.get_string("dof", "");
    e.sign = c.get_double("sign", 1.0);
    e.offset_deg = c.get_double("offset_deg", 0.0);
    if (e.joint.empty()) c.fail("joint", "must be set");
    if (e.channel != "Xrotation" && e.channel != "Yrotation" && e.channel != "Zrotation")
      c.fail("channel", "must be Xrotation, Yrotation or Zrotation, not '" + e.channel + "'");
    if (e.dof.empty()) c.fail("dof", "must be set");
    if (e.sign == 0.0) c.fail("sign", "must not be 0");
    c.finish();
    m.channels.push_back(e);
  }
  return m;
}

ReplayMapping load_replay_mapping(const std::string& path) {
  return parse_replay_mapping(core::read_text_file(path), path);
}

AngleTable angle_table_from_glove(const io::GloveRecording& g) {
  AngleTable t;
  t.source = g.source;
  t.fps = g.rate_hz();
  t.num_frames = g.num_frames();
  struct Col {
    int joint;
    core::EulerOrder order;
    int slot[3];  // column of each decomposed angle, -1 if the joint lacks that channel
  };
  std::vector<Col> cols;
  for (int j = 0; j < g.num_joints(); ++j) {
    const io::GloveJoint& joint = g.joints[size_t(j)];
    std::vector<int> axes;
    for (io::BvhChannel c : joint.channels)
      if (io::is_rotation(c)) axes.push_back(io::channel_axis(c));
    if (axes.empty()) continue;
    // Joints with fewer than three rotation channels: complete the order with the missing
    // axes (their angles are ~0 for rotations such a joint can hold).
    for (int a = 0; a < 3 && axes.size() < 3; ++a)
      if (std::find(axes.begin(), axes.end(), a) == axes.end()) axes.push_back(a);
    Col col{j, core::euler_order_from_axes(axes[0], axes[1], axes[2]), {-1, -1, -1}};
    int k = 0;
    for (io::BvhChannel c : joint.channels) {
      if (!io::is_rotation(c)) continue;
      col.slot[k++] = int(t.columns.size());
      t.columns.push_back(joint.name + "." + to_string(c));
    }
    cols.push_back(col);
  }
  const size_t C = t.columns.size();
  t.values_deg.assign(size_t(t.num_frames) * C, 0.0);
  for (int64_t f = 0; f < t.num_frames; ++f) {
    for (const Col& c : cols) {
      const Eigen::Vector3d e =
          core::matrix_to_euler(g.rotation(f, c.joint).toRotationMatrix(), c.order);
      for (int k = 0; k < 3; ++k)
        if (c.slot[k] >= 0) t.values_deg[size_t(f) * C + size_t(c.slot[k])] = e[k] * core::kDegPerRad;
    }
  }
  return t;
}

MappedAngles map_angles(const AngleTable& table, const ReplayMapping& mapping,
                        const hand::HandModel& model) {
  std::map<std::string, int> column;
  for (size_t c = 0; c < table.columns.size(); ++c) column[table.columns[c]] = int(c);
  struct Link {
    int col, dof;
    double sign, offset_rad;
  };
  std::vector<Link> links;
  std::vector<int> used(size_t(model.num_dofs()), -1);
  for (size_t i = 0; i < mapping.channels.size(); ++i) {
    const ChannelMap& e = mapping.channels[i];
    const std::string where = mapping.source;
    const std::string entry = "channel[" + std::to_string(i) + "] ";
    const int dof = model.dof_index(e.dof);
    if (dof < 0)
      throw core::InputError(where, entry + "dof '" + e.dof + "' is not a DoF of hand model '" +
                                  model.name() + "'");
    const auto it = column.find(e.joint + "." + e.channel);
    if (it == column.end())
      throw core::InputError(where, entry + "'" + e.joint + "." + e.channel + "' is not a channel of " +
                                  (table.source.empty() ? std::string("the recording") : table.source));
    if (used[size_t(dof)] >= 0)
      throw core::InputError(where, entry + "dof '" + e.dof + "' is already fed by channel[" +
                                  std::to_string(used[size_t(dof)]) + "]");
    used[size_t(dof)] = int(i);
    links.push_back({it->second, dof, e.sign, e.offset_deg * core::kRadPerDeg});
  }
  MappedAngles out;
  out.fps = table.fps;
  out.num_frames = table.num_frames;
  const int J = model.num_dofs();
  const size_t C = table.columns.size();
  out.angles.assign(size_t(table.num_frames) * size_t(J), 0.0);
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  for (int64_t f = 0; f < table.num_frames; ++f) {
    double* q = out.angles.data() + size_t(f) * size_t(J);
    for (const Link& l : links) {
      double v = l.sign * table.values_deg[size_t(f) * C + size_t(l.col)] * core::kRadPerDeg + l.offset_rad;
      if (!std::isfinite(v))
        throw core::InputError(table.source, "frame " + std::to_string(f) + ": channel '" +
                                           table.columns[size_t(l.col)] + "' is not finite");
      if (v < lo[l.dof] || v > hi[l.dof]) {
        ++out.clamped_values;
        v = std::clamp(v, lo[l.dof], hi[l.dof]);
      }
      q[l.dof] = v;
    }
    model.clamp_to_limits(q);
  }
  return out;
}

ReplaySource::ReplaySource(const MappedAngles& angles, int num_dofs, double fps, double start_s)
    : data_(angles), J_(num_dofs), dt_(1.0 / fps), t_(start_s) {
  FT_ASSERT(angles.num_frames >= 1 && angles.fps > 0.0, "replay needs frames and a rate");
  FT_ASSERT(int64_t(angles.angles.size()) == angles.num_frames * num_dofs, "replay angle table size");
}

void sample_ping_pong(const double* angles, int64_t T, int J, double fps, double t_s, double* q) {
  if (T == 1) {
    for (int d = 0; d < J; ++d) q[d] = angles[d];
    return;
  }
  const double period = 2.0 * double(T - 1);
  double x = std::fmod(t_s * fps, period);
  if (x > double(T - 1)) x = period - x;
  const int64_t i = std::min<int64_t>(int64_t(x), T - 2);
  const double a = x - double(i);
  const double* q0 = angles + size_t(i) * size_t(J);
  const double* q1 = q0 + J;
  for (int d = 0; d < J; ++d) q[d] = (1.0 - a) * q0[d] + a * q1[d];
}

void ReplaySource::next(double* q) {
  sample_ping_pong(data_.angles.data(), data_.num_frames, J_, data_.fps, t_, q);
  t_ += dt_;
}

}  // namespace fingertrack::sim
