// Source adapters of retargeting: a BVH, a hand model's angles (a session, an angle table)
// -> joint positions (SourceMotion, see retarget.h).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "fingertrack/sim/retarget.h"
#include "hand_frame.h"

namespace fingertrack::sim {
namespace {

const char* const kEndSuffix = "/end";

}  // namespace

using detail::anatomical_frame;
using detail::chirality_of_model;
using detail::finger_rank;

int SourceMotion::joint_index(const std::string& name) const {
  for (size_t i = 0; i < joint_names.size(); ++i)
    if (joint_names[i] == name) return int(i);
  return -1;
}

SourceMotion source_motion_from_glove(const io::GloveRecording& g) {
  SourceMotion s;
  s.source = g.source;
  s.fps = g.rate_hz();
  s.time = g.time;
  const int J = g.num_joints();
  std::vector<int> end_of(size_t(J), -1);
  std::vector<Eigen::Vector3d> end_P(static_cast<size_t>(J), Eigen::Vector3d::Zero());
  for (int j = 0; j < J; ++j) s.joint_names.push_back(g.joints[size_t(j)].name);
  for (int j = 0; j < J; ++j)
    if (!g.joints[size_t(j)].end_sites_P.empty()) {
      end_of[size_t(j)] = int(s.joint_names.size());
      s.joint_names.push_back(g.joints[size_t(j)].name + kEndSuffix);
      end_P[size_t(j)] = g.joints[size_t(j)].end_sites_P[0];
      if (end_P[size_t(j)].norm() < kZeroEndSiteM && g.joints[size_t(j)].offset_P.norm() >= kZeroEndSiteM) {
        end_P[size_t(j)] = g.joints[size_t(j)].offset_P;
        s.zero_length_end_sites.push_back(s.joint_names.back());
      }
    }
  const size_t N = s.joint_names.size();
  const int64_t T = g.num_frames();
  s.p.assign(size_t(T) * N * 3, 0.0);
  std::vector<Eigen::Matrix3d> R(static_cast<size_t>(J));
  std::vector<Eigen::Vector3d> p(static_cast<size_t>(J));
  for (int64_t t = 0; t < T; ++t) {
    for (int j = 0; j < J; ++j) {
      const int par = g.joints[size_t(j)].parent;
      const Eigen::Matrix3d Rl = g.rotation(t, j).toRotationMatrix();
      const Eigen::Vector3d tl = g.translation(t, j);
      if (par < 0) {
        R[size_t(j)] = Rl;
        p[size_t(j)] = tl;
      } else {
        R[size_t(j)] = R[size_t(par)] * Rl;
        p[size_t(j)] = p[size_t(par)] + R[size_t(par)] * tl;
      }
      double* out = s.p.data() + (size_t(t) * N + size_t(j)) * 3;
      for (int k = 0; k < 3; ++k) out[k] = p[size_t(j)][k];
      if (end_of[size_t(j)] >= 0) {
        const Eigen::Vector3d e = p[size_t(j)] + R[size_t(j)] * end_P[size_t(j)];
        double* oe = s.p.data() + (size_t(t) * N + size_t(end_of[size_t(j)])) * 3;
        for (int k = 0; k < 3; ++k) oe[k] = e[k];
      }
    }
  }
  return s;
}

SourceMotion source_motion_from_angles(const hand::HandModel& model, const std::vector<double>& time,
                                       const std::vector<float>& angles, const std::vector<uint8_t>& valid,
                                       const std::string& source, int flexion_axis) {
  SourceMotion s;
  s.source = source;
  s.hand = model.hand_side();
  const size_t J = size_t(model.num_dofs()), B = size_t(model.num_bones());
  const int64_t T = int64_t(time.size());
  FT_ASSERT(angles.size() == size_t(T) * J, "angle table size");
  for (const hand::BoneSpec& b : model.bones()) s.joint_names.push_back(b.name);
  hand::HandData d = model.make_data();
  std::vector<double> q(J);
  for (int64_t t = 0; t < T; ++t) {
    if (!valid.empty() && !valid[size_t(t)]) continue;
    if (!s.time.empty() && !(time[size_t(t)] > s.time.back())) continue;  // keep time increasing
    bool finite = true;
    for (size_t j = 0; j < J; ++j) {
      q[j] = angles[size_t(t) * J + j];
      finite = finite && std::isfinite(q[j]);
    }
    if (!finite) continue;
    model.forward_kinematics(Eigen::Isometry3d::Identity(), q.data(), &d);
    s.time.push_back(time[size_t(t)]);
    for (size_t b = 0; b < B; ++b)
      for (int k = 0; k < 3; ++k) s.p.push_back(d.X_WB[b].translation()[k]);
  }
  // Median frame interval as the nominal rate (frames may have been left out).
  if (s.time.size() >= 2) {
    std::vector<double> dt;
    for (size_t i = 1; i < s.time.size(); ++i) dt.push_back(s.time[i] - s.time[i - 1]);
    std::nth_element(dt.begin(), dt.begin() + long(dt.size() / 2), dt.end());
    s.fps = 1.0 / dt[dt.size() / 2];
  }
  // A model knows its chirality: the side its fingers flex to.
  hand::HandData rest = model.make_data();
  std::vector<double> zero(J, 0.0);
  model.forward_kinematics(Eigen::Isometry3d::Identity(), zero.data(), &rest);
  std::vector<Eigen::Vector3d> knuckles;
  int near = -1, far = -1;
  for (size_t b = 0; b < B; ++b) {
    const hand::BoneSpec& bs = model.bones()[b];
    const int rank = finger_rank(bs.finger);
    if (rank < 0 || bs.parent < 0 || !model.bones()[size_t(bs.parent)].finger.empty()) continue;
    knuckles.push_back(rest.X_WB[b].translation());
    if (near < 0 || rank < finger_rank(model.bones()[size_t(near)].finger)) near = int(b);
    if (far < 0 || rank > finger_rank(model.bones()[size_t(far)].finger)) far = int(b);
  }
  Eigen::Matrix3d R;
  if (near >= 0 && near != far &&
      anatomical_frame(rest.X_WB[0].translation(), knuckles, rest.X_WB[size_t(near)].translation(),
                       rest.X_WB[size_t(far)].translation(), &R))
    s.chirality = chirality_of_model(model, flexion_axis, R);
  return s;
}

SourceMotion source_motion_from_session(const io::Session& session, const std::string& path, int flexion_axis,
                                        hand::HandModel* source_model) {
  FT_CHECK_INPUT(!session.hand_model.empty(), path,
                 "attribute hand_model is empty: the session does not say which hand model its angles are of");
  const hand::HandModel model = hand::HandModel::parse(session.hand_model, path + " attribute hand_model");
  FT_CHECK_INPUT(model.joint_names() == session.joint_names, path,
                 "attribute joint_names differs from the DoFs of its own hand_model '", model.name(), "'");
  const bool fused = session.has_fused();
  FT_CHECK_INPUT(fused || session.has_truth(), path, "has neither a /fused nor a /truth group: no angles to import");
  SourceMotion s = source_motion_from_angles(model, session.time, fused ? session.fused_angles : session.truth_angles,
                                             fused ? session.fused_valid : std::vector<uint8_t>{},
                                             path + (fused ? " /fused" : " /truth"), flexion_axis);
  s.hand = session.hand;
  FT_CHECK_INPUT(s.num_frames() >= 1, path, "/fused/valid: no valid frame to import");
  if (source_model) *source_model = model;
  return s;
}

SourceMotion source_motion_from_angle_table(const std::string& path, const hand::HandModel& model, double fps,
                                            bool degrees, int flexion_axis) {
  const std::string text = core::read_text_file(path);
  std::istringstream in(text);
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> out;
    std::string cell;
    std::istringstream ls(l);
    while (std::getline(ls, cell, ',')) {
      const size_t a = cell.find_first_not_of(" \t\r"), b = cell.find_last_not_of(" \t\r");
      out.push_back(a == std::string::npos ? std::string() : cell.substr(a, b - a + 1));
    }
    return out;
  };
  FT_CHECK_INPUT(std::getline(in, line), path, "empty file, expected a header of DoF names");
  const std::vector<std::string> header = split(line);
  const bool has_time = !header.empty() && header[0] == "time";
  std::vector<int> dof_of_col(header.size(), -1);
  for (size_t c = has_time ? 1 : 0; c < header.size(); ++c) {
    dof_of_col[c] = model.dof_index(header[c]);
    FT_CHECK_INPUT(dof_of_col[c] >= 0, path + ":1", "column '", header[c], "' is not a DoF of hand model '",
                   model.name(), "'");
  }
  FT_CHECK_INPUT(has_time || fps > 0, path, "no 'time' column: give the frame rate (--fps)");
  const size_t J = size_t(model.num_dofs());
  std::vector<double> time;
  std::vector<float> angles;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> cells = split(line);
    FT_CHECK_INPUT(cells.size() == header.size(), path + ":" + std::to_string(line_no), cells.size(), " values, the header has ",
                   header.size());
    std::vector<float> q(J, 0.0f);
    double t = double(time.size()) / (fps > 0 ? fps : 1.0);
    for (size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      const double v = std::strtod(cells[c].c_str(), &end);
      FT_CHECK_INPUT(end && *end == '\0' && !cells[c].empty() && std::isfinite(v),
                     path + ":" + std::to_string(line_no), "column '", header[c], "' = '", cells[c], "' is not a finite number");
      if (has_time && c == 0)
        t = v;
      else
        q[size_t(dof_of_col[c])] = float(degrees ? v * core::kRadPerDeg : v);
    }
    time.push_back(t);
    angles.insert(angles.end(), q.begin(), q.end());
  }
  FT_CHECK_INPUT(!time.empty(), path, "no rows after the header");
  SourceMotion s = source_motion_from_angles(model, time, angles, {}, path, flexion_axis);
  if (!has_time) s.fps = fps;
  return s;
}

}  // namespace fingertrack::sim
