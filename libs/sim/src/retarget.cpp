// Retargeting by geometry (see retarget.h): joint positions -> anatomical frames -> per
// finger chain least squares on segment directions.
#include "fingertrack/sim/retarget.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/toml_reader.h"
#include "fingertrack/sim/hand_axes.h"

namespace fingertrack::sim {
namespace {

const char* const kEndSuffix = "/end";
// Fingers across the palm from the thumb side: the width axis points from a later one
// to an earlier one (anatomy, not names of joints).
const std::vector<std::string> kFingerOrder{"index", "middle", "ring", "pinky"};

// Regularization of every chain DoF toward 0 (radians): decides only DoFs the geometry
// leaves free (a straight finger's twist); biases the others by ~1e-6 relative.
constexpr double kRegularization = 1e-3;
// A source at a limit (a fusion's bound) solves to within ~1e-4 rad of it: not a clamp.
constexpr double kClampTolerance = 2e-4;

int finger_rank(const std::string& f) {
  for (size_t i = 0; i < kFingerOrder.size(); ++i)
    if (kFingerOrder[i] == f) return int(i);
  return -1;
}

// Columns: length (wrist -> mean knuckle), width (toward the thumb), their cross product.
// nullopt-like: returns false when degenerate.
bool anatomical_frame(const Eigen::Vector3d& wrist, const std::vector<Eigen::Vector3d>& knuckles,
                      const Eigen::Vector3d& thumbward_knuckle, const Eigen::Vector3d& far_knuckle,
                      Eigen::Matrix3d* R) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& k : knuckles) mean += k;
  mean /= double(knuckles.size());
  Eigen::Vector3d l = mean - wrist;
  Eigen::Vector3d w = thumbward_knuckle - far_knuckle;
  if (l.norm() < 1e-12 || w.norm() < 1e-12) return false;
  l.normalize();
  w -= w.dot(l) * l;
  if (w.norm() < 1e-9 * (thumbward_knuckle - far_knuckle).norm()) return false;
  w.normalize();
  R->col(0) = l;
  R->col(1) = w;
  R->col(2) = l.cross(w);
  return true;
}

Eigen::Matrix3d dof_rotation(const HandModel& m, const BoneSpec& b, const double* q) {
  Eigen::Matrix3d R = b.R_PB_rest.toRotationMatrix();
  for (int i = 0; i < b.num_dofs; ++i) R = R * axis_rotation(m.dofs()[size_t(b.first_dof + i)].axis, q[i]);
  return R;
}

struct Chain {
  std::vector<int> bones;        // model bones from the first joint (level 1) to the leaf
  std::vector<int> src;          // per chain bone: source joint index, -1 unmapped
  std::vector<int> dofs;         // model DoF indices of the chain, in order
  std::vector<std::pair<int, int>> segments;  // chain positions (a, c) of consecutive mapped joints
  Eigen::Isometry3d X_H_base = Eigen::Isometry3d::Identity();  // parent of the first bone, rest
};

// Chain FK: joint positions in H of every chain bone for chain angles q.
void chain_positions(const HandModel& m, const Chain& c, const double* q, std::vector<Eigen::Vector3d>* p) {
  Eigen::Isometry3d X = c.X_H_base;
  int k = 0;
  p->resize(c.bones.size());
  for (size_t i = 0; i < c.bones.size(); ++i) {
    const BoneSpec& b = m.bones()[size_t(c.bones[i])];
    X.translate(b.offset_P);
    (*p)[i] = X.translation();
    X.linear() = X.linear() * dof_rotation(m, b, q + k);
    k += b.num_dofs;
  }
}

// Residuals: model segment direction minus source segment direction, then regularization.
void residuals(const HandModel& m, const Chain& c, const double* q, const std::vector<Eigen::Vector3d>& target,
               std::vector<Eigen::Vector3d>* scratch, Eigen::VectorXd* r) {
  chain_positions(m, c, q, scratch);
  const size_t S = c.segments.size(), n = c.dofs.size();
  r->resize(Eigen::Index(3 * S + n));
  for (size_t s = 0; s < S; ++s) {
    const auto [a, b] = c.segments[s];
    const Eigen::Vector3d d = ((*scratch)[size_t(b)] - (*scratch)[size_t(a)]).normalized();
    r->segment<3>(Eigen::Index(3 * s)) = d - target[s];
  }
  for (size_t i = 0; i < n; ++i) (*r)[Eigen::Index(3 * S + i)] = kRegularization * q[i];
}

// Levenberg-Marquardt on the chain angles (few DoFs: a dense numeric Jacobian is enough).
void solve_chain(const HandModel& m, const Chain& c, const std::vector<Eigen::Vector3d>& target, double* q) {
  const int n = int(c.dofs.size());
  std::vector<Eigen::Vector3d> scratch;
  Eigen::VectorXd r, r1;
  residuals(m, c, q, target, &scratch, &r);
  double cost = r.squaredNorm(), mu = 1e-4;
  Eigen::MatrixXd Jm(r.size(), n);
  std::vector<double> qt(q, q + n);
  for (int it = 0; it < 50; ++it) {
    constexpr double h = 1e-7;
    for (int i = 0; i < n; ++i) {
      qt.assign(q, q + n);
      qt[size_t(i)] += h;
      residuals(m, c, qt.data(), target, &scratch, &r1);
      Jm.col(i) = (r1 - r) / h;
    }
    const Eigen::MatrixXd A = Jm.transpose() * Jm;
    const Eigen::VectorXd g = Jm.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::MatrixXd Ad = A;
      Ad.diagonal().array() += mu * (1.0 + A.diagonal().array());
      const Eigen::VectorXd step = -Ad.ldlt().solve(g);
      for (int i = 0; i < n; ++i) qt[size_t(i)] = q[i] + step[i];
      residuals(m, c, qt.data(), target, &scratch, &r1);
      const double c1 = r1.squaredNorm();
      if (c1 < cost) {
        improved = true;
        std::copy(qt.begin(), qt.end(), q);
        const bool done = step.norm() < 1e-10 || cost - c1 < 1e-20;
        cost = c1;
        r = r1;
        mu = std::max(mu * 0.3, 1e-9);
        if (done) return;
      } else {
        mu *= 10.0;
      }
    }
    if (!improved) return;
  }
}

std::string joint_list(const SourceMotion& s) {
  std::ostringstream os;
  const int n = std::min(s.num_joints(), 6);
  for (int i = 0; i < n; ++i) os << (i ? ", " : "") << s.joint_names[size_t(i)];
  if (s.num_joints() > n) os << ", ... (" << s.num_joints() << " joints)";
  return os.str();
}

int chirality_of_model(const HandModel& model, int flexion_axis, const Eigen::Matrix3d& R_HA) {
  const HandAxes axes = hand_axes(model, flexion_axis);
  return axes.dorsal_H.dot(R_HA.col(2)) >= 0 ? 1 : -1;
}

}  // namespace

int SourceMotion::joint_index(const std::string& name) const {
  for (size_t i = 0; i < joint_names.size(); ++i)
    if (joint_names[i] == name) return int(i);
  return -1;
}

BoneCorrespondence parse_bone_correspondence(const std::string& toml_text, const std::string& source) {
  const toml::table root = parse_toml_text(toml_text, source);
  TomlReader r(root, source, "");
  BoneCorrespondence c;
  c.source = source;
  c.hand = r.get_string("hand", "");
  if (!c.hand.empty() && c.hand != "left" && c.hand != "right")
    r.fail("hand", "must be \"left\" or \"right\" (the source skeleton's chirality), not '" + c.hand + "'");
  const toml::table* bones = r.table("bones");
  r.finish();
  if (!bones || bones->empty()) throw InputError(source, "no [bones] table (model bone = \"source joint\")");
  TomlReader br(*bones, source, "bones");
  for (auto&& [k, v] : *bones) {
    const std::string key(k.str());
    const std::string joint = br.get_string(key, "");
    if (joint.empty()) br.fail(key, "must name a source joint");
    c.bones[key] = joint;
  }
  br.finish();
  return c;
}

BoneCorrespondence load_bone_correspondence(const std::string& path) {
  return parse_bone_correspondence(read_text_file(path), path);
}

BoneCorrespondence same_name_correspondence(const HandModel& model, const HandModel& source_model) {
  BoneCorrespondence c;
  c.source = "same bone names as the source model '" + source_model.name() + "'";
  for (const BoneSpec& b : model.bones())
    if (source_model.bone_index(b.name) >= 0) c.bones[b.name] = b.name;
  return c;
}

SourceMotion source_motion_from_glove(const GloveRecording& g) {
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

SourceMotion source_motion_from_angles(const HandModel& model, const std::vector<double>& time,
                                       const std::vector<float>& angles, const std::vector<uint8_t>& valid,
                                       const std::string& source, int flexion_axis) {
  SourceMotion s;
  s.source = source;
  s.hand = model.hand_side();
  const size_t J = size_t(model.num_dofs()), B = size_t(model.num_bones());
  const int64_t T = int64_t(time.size());
  FT_ASSERT(angles.size() == size_t(T) * J, "angle table size");
  for (const BoneSpec& b : model.bones()) s.joint_names.push_back(b.name);
  HandData d = model.make_data();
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
  HandData rest = model.make_data();
  std::vector<double> zero(J, 0.0);
  model.forward_kinematics(Eigen::Isometry3d::Identity(), zero.data(), &rest);
  std::vector<Eigen::Vector3d> knuckles;
  int near = -1, far = -1;
  for (size_t b = 0; b < B; ++b) {
    const BoneSpec& bs = model.bones()[b];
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

SourceMotion source_motion_from_session(const Session& session, const std::string& path, int flexion_axis,
                                        HandModel* source_model) {
  FT_CHECK_INPUT(!session.hand_model.empty(), path,
                 "attribute hand_model is empty: the session does not say which hand model its angles are of");
  const HandModel model = HandModel::parse(session.hand_model, path + " attribute hand_model");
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

SourceMotion source_motion_from_angle_table(const std::string& path, const HandModel& model, double fps,
                                            bool degrees, int flexion_axis) {
  const std::string text = read_text_file(path);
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
        q[size_t(dof_of_col[c])] = float(degrees ? v * kRadPerDeg : v);
    }
    time.push_back(t);
    angles.insert(angles.end(), q.begin(), q.end());
  }
  FT_CHECK_INPUT(!time.empty(), path, "no rows after the header");
  SourceMotion s = source_motion_from_angles(model, time, angles, {}, path, flexion_axis);
  if (!has_time) s.fps = fps;
  return s;
}

void RetargetOptions::validate() const {
  FT_CHECK_INPUT(axis_from_name(flexion_axis) >= 0, "RetargetOptions",
                 "flexion_axis = '" + flexion_axis + "': must be x, y or z");
}

MotionClip retarget(const SourceMotion& motion, const BoneCorrespondence& corr, const HandModel& model,
                    const RetargetOptions& options, RetargetSummary* summary) {
  options.validate();
  const std::string& where = corr.source;
  const int B = model.num_bones(), J = model.num_dofs(), N = motion.num_joints();
  const int64_t T = motion.num_frames();
  FT_CHECK_INPUT(T >= 1, motion.source, "no frames to retarget");
  FT_CHECK_INPUT(int64_t(motion.p.size()) == T * N * 3, motion.source, "positions do not match the joints");

  // Correspondence -> source joint per model bone.
  std::vector<int> src(size_t(B), -1);
  std::map<int, std::string> used;
  for (const auto& [bone, joint] : corr.bones) {
    const int b = model.bone_index(bone);
    FT_CHECK_INPUT(b >= 0, where, "bones.", bone, ": '", bone, "' is not a bone of hand model '", model.name(), "'");
    const int j = motion.joint_index(joint);
    FT_CHECK_INPUT(j >= 0, where, "bones.", bone, ": source joint '", joint, "' is not in ", motion.source,
                   " (it has ", joint_list(motion), ")");
    const auto it = used.find(j);
    FT_CHECK_INPUT(it == used.end(), where, "bones.", bone, ": source joint '", joint, "' is already mapped to bone '",
                   it == used.end() ? std::string() : it->second, "'");
    used[j] = bone;
    src[size_t(b)] = j;
  }
  FT_CHECK_INPUT(src[0] >= 0, where, "bones.", model.bones()[0].name, ": the model's root (wrist) must be mapped");

  // Knuckles (first joints of the fingers other than the thumb) that are mapped.
  std::vector<int> knuckles;
  int near = -1, far = -1;
  for (int b = 0; b < B; ++b) {
    const BoneSpec& bs = model.bones()[size_t(b)];
    const int rank = finger_rank(bs.finger);
    if (rank < 0 || bs.parent < 0 || !model.bones()[size_t(bs.parent)].finger.empty() || src[size_t(b)] < 0) continue;
    knuckles.push_back(b);
    if (near < 0 || rank < finger_rank(model.bones()[size_t(near)].finger)) near = b;
    if (far < 0 || rank > finger_rank(model.bones()[size_t(far)].finger)) far = b;
  }
  FT_CHECK_INPUT(knuckles.size() >= 2 && finger_rank(model.bones()[size_t(near)].finger) !=
                                             finger_rank(model.bones()[size_t(far)].finger),
                 where, "bones: map the first joints (knuckles) of at least two fingers other than the thumb, "
                 "they define the hand's frame");

  // The model's frame at rest.
  HandData rest = model.make_data();
  std::vector<double> zero(size_t(J), 0.0);
  model.forward_kinematics(Eigen::Isometry3d::Identity(), zero.data(), &rest);
  auto rest_p = [&](int b) { return Eigen::Vector3d(rest.X_WB[size_t(b)].translation()); };
  std::vector<Eigen::Vector3d> kp;
  for (int b : knuckles) kp.push_back(rest_p(b));
  Eigen::Matrix3d R_HA;
  FT_ASSERT(anatomical_frame(rest_p(0), kp, rest_p(near), rest_p(far), &R_HA), "model knuckles degenerate");
  const int model_chirality = chirality_of_model(model, axis_from_name(options.flexion_axis), R_HA);

  // Source positions in its own anatomical frame, per frame.
  auto sp = [&](int64_t t, int j) {
    const double* p = motion.p.data() + (size_t(t) * size_t(N) + size_t(j)) * 3;
    return Eigen::Vector3d(p[0], p[1], p[2]);
  };
  std::vector<Eigen::Matrix3d> R_src(static_cast<size_t>(T));
  for (int64_t t = 0; t < T; ++t) {
    std::vector<Eigen::Vector3d> k;
    for (int b : knuckles) k.push_back(sp(t, src[size_t(b)]));
    FT_CHECK_INPUT(anatomical_frame(sp(t, src[0]), k, sp(t, src[size_t(near)]), sp(t, src[size_t(far)]),
                                    &R_src[size_t(t)]),
                   motion.source, "frame ", t, ": the mapped wrist and knuckles coincide or are collinear");
  }

  // Chains.
  std::vector<Chain> chains;
  std::vector<int> children(size_t(B), 0), only_child(size_t(B), -1);
  for (int b = 1; b < B; ++b) {
    const int p = model.bones()[size_t(b)].parent;
    ++children[size_t(p)];
    only_child[size_t(p)] = b;
  }
  for (int b = 1; b < B; ++b) {
    const BoneSpec& bs = model.bones()[size_t(b)];
    if (bs.finger.empty() || !model.bones()[size_t(bs.parent)].finger.empty()) continue;
    Chain c;
    for (int x = b; x >= 0; x = children[size_t(x)] == 1 ? only_child[size_t(x)] : -1) {
      c.bones.push_back(x);
      c.src.push_back(src[size_t(x)]);
      const BoneSpec& xs = model.bones()[size_t(x)];
      for (int i = 0; i < xs.num_dofs; ++i) c.dofs.push_back(xs.first_dof + i);
    }
    int last = -1;
    for (size_t i = 0; i < c.bones.size(); ++i) {
      if (c.src[i] < 0) continue;
      if (last >= 0) c.segments.push_back({last, int(i)});
      last = int(i);
    }
    c.X_H_base = rest.X_WB[size_t(bs.parent)];
    chains.push_back(std::move(c));
  }

  // Chirality of the source: its model's, the file's word, or the motion's bending side.
  int src_chirality = motion.chirality;
  if (src_chirality == 0 && !corr.hand.empty()) src_chirality = corr.hand == "right" ? 1 : -1;
  if (src_chirality == 0) {
    // Fingers curl about the width axis: from the length axis toward the palm, i.e. the
    // curl axis d1 x d2 points toward the thumb for a right hand (palm = -(l x w)).
    double curl = 0.0, total = 0.0;
    int64_t samples = 0;
    for (const Chain& c : chains) {
      if (model.bones()[size_t(c.bones[0])].finger == "thumb") continue;
      for (size_t s = 0; s + 1 < c.segments.size(); ++s) {
        const int a = c.src[size_t(c.segments[s].first)], m = c.src[size_t(c.segments[s].second)],
                  e = c.src[size_t(c.segments[s + 1].second)];
        for (int64_t t = 0; t < T; ++t) {
          const Eigen::Matrix3d& R = R_src[size_t(t)];
          const Eigen::Vector3d d1 = (R.transpose() * (sp(t, m) - sp(t, a))).normalized();
          const Eigen::Vector3d d2 = (R.transpose() * (sp(t, e) - sp(t, m))).normalized();
          const Eigen::Vector3d axis = d1.cross(d2);
          curl += axis.y();
          total += axis.norm();
          ++samples;
        }
      }
    }
    constexpr double kMinMeanBend = 0.035;  // ~2 deg
    FT_CHECK_INPUT(samples > 0 && total > kMinMeanBend * double(samples) && std::abs(curl) > 0.2 * total, where,
                   "cannot tell from ", motion.source, " whether it is a left or a right hand (its fingers "
                   "hardly bend): set hand = \"left\" or \"right\" in the correspondence");
    src_chirality = curl > 0 ? 1 : -1;
  }
  const double flip = src_chirality == model_chirality ? 1.0 : -1.0;
  const Eigen::Matrix3d M = R_HA * Eigen::Vector3d(1, 1, flip).asDiagonal();

  MotionClip clip;
  clip.source = "retargeted from " + motion.source + " (bones: " + where + ")";
  clip.fps = motion.fps;
  clip.hand = model.hand_side();
  clip.joint_names = model.joint_names();
  clip.num_frames = T;
  clip.angles.assign(size_t(T) * size_t(J), 0.0f);
  clip.time.resize(size_t(T));
  for (int64_t t = 0; t < T; ++t) clip.time[size_t(t)] = motion.time[size_t(t)] - motion.time[0];

  RetargetSummary sum;
  sum.frames = T;
  sum.mapped_bones = int(corr.bones.size());
  sum.mirrored = flip < 0;
  sum.source_chirality = src_chirality;
  sum.clamped_per_dof.assign(size_t(J), 0);
  std::vector<bool> observed(size_t(J), false);
  for (const Chain& c : chains) {
    if (c.segments.empty()) continue;
    const int last = c.segments.back().second;
    int k = 0;
    for (int i = 0; i < last; ++i) {
      const BoneSpec& bs = model.bones()[size_t(c.bones[size_t(i)])];
      for (int d = 0; d < bs.num_dofs; ++d) observed[size_t(c.dofs[size_t(k + d)])] = true;
      k += bs.num_dofs;
    }
  }
  for (int j = 0; j < J; ++j)
    if (!observed[size_t(j)]) sum.unobserved_dofs.push_back(model.dofs()[size_t(j)].name);

  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  std::vector<std::vector<double>> warm(chains.size());
  for (size_t i = 0; i < chains.size(); ++i) warm[i].assign(chains[i].dofs.size(), 0.0);
  std::vector<Eigen::Vector3d> target, scratch;
  double err_sq = 0.0;
  int64_t err_n = 0;
  std::vector<std::vector<double>> seg_sq(chains.size());
  for (size_t i = 0; i < chains.size(); ++i) seg_sq[i].assign(chains[i].segments.size(), 0.0);
  for (int64_t t = 0; t < T; ++t) {
    const Eigen::Matrix3d A = M * R_src[size_t(t)].transpose();  // source world -> model H
    float* out = clip.angles.data() + size_t(t) * size_t(J);
    for (size_t ci = 0; ci < chains.size(); ++ci) {
      const Chain& c = chains[ci];
      if (c.segments.empty()) continue;
      target.clear();
      for (const auto& [a, b] : c.segments)
        target.push_back((A * (sp(t, c.src[size_t(b)]) - sp(t, c.src[size_t(a)]))).normalized());
      double* q = warm[ci].data();
      solve_chain(model, c, target, q);
      chain_positions(model, c, q, &scratch);
      for (size_t s = 0; s < c.segments.size(); ++s) {
        const auto [a, b] = c.segments[s];
        const Eigen::Vector3d d = (scratch[size_t(b)] - scratch[size_t(a)]).normalized();
        const double e = std::acos(std::clamp(d.dot(target[s]), -1.0, 1.0)) * kDegPerRad;
        sum.max_direction_error_deg = std::max(sum.max_direction_error_deg, e);
        err_sq += e * e;
        seg_sq[ci][s] += e * e;
        ++err_n;
      }
      for (size_t i = 0; i < c.dofs.size(); ++i) {
        const int d = c.dofs[i];
        double v = q[i];
        if (v < lo[d] - kClampTolerance || v > hi[d] + kClampTolerance) {
          ++sum.clamped_values;
          ++sum.clamped_per_dof[size_t(d)];
        }
        v = std::clamp(v, lo[d], hi[d]);
        out[d] = float(v);
      }
    }
  }
  sum.rms_direction_error_deg = err_n ? std::sqrt(err_sq / double(err_n)) : 0.0;
  for (size_t ci = 0; ci < chains.size(); ++ci)
    for (size_t s = 0; s < chains[ci].segments.size(); ++s) {
      const double rms = std::sqrt(seg_sq[ci][s] / double(T));
      if (rms <= sum.worst_segment_rms_deg && !sum.worst_segment.empty()) continue;
      const auto [a, b] = chains[ci].segments[s];
      sum.worst_segment_rms_deg = rms;
      sum.worst_segment = model.bones()[size_t(chains[ci].bones[size_t(a)])].name + " -> " +
                          model.bones()[size_t(chains[ci].bones[size_t(b)])].name;
    }
  if (summary) *summary = std::move(sum);
  return clip;
}

}  // namespace fingertrack::sim

namespace fingertrack::sim {

void MotionImportOptions::validate() const {
  const char* w = "motion import";
  FT_CHECK_INPUT(!input.empty(), w, "no input recording given");
  FT_CHECK_INPUT(!hand_model_path.empty(), w, "--hand: the hand model to retarget onto must be given");
  FT_CHECK_INPUT(!output.empty(), w, "--out: the motion file to write must be given");
  FT_CHECK_INPUT(std::isfinite(metres_per_unit) && metres_per_unit > 0, w, "--units ", metres_per_unit,
                 ": must be > 0 metres per unit");
  FT_CHECK_INPUT(std::isfinite(fps) && fps >= 0 && fps <= 10000, w, "--fps ", fps, ": must be in [0, 10000]");
  FT_CHECK_INPUT(std::isfinite(max_rms_direction_error_deg) && max_rms_direction_error_deg > 0 &&
                     max_rms_direction_error_deg <= 180,
                 w, "--max-direction-error-deg ", max_rms_direction_error_deg, ": must be in (0, 180]");
  FT_CHECK_INPUT(!same_path(input, output), w, "--out ", output, " names the input");
  retarget.validate();
}

MotionImportSummary import_motion(const MotionImportOptions& o) {
  o.validate();
  check_output_file(o.output, o.force);
  const HandModel model = HandModel::load(o.hand_model_path);
  const int flexion = axis_from_name(o.retarget.flexion_axis);
  auto ends_with = [&](const std::string& ext) {
    std::string lower = o.input;
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return lower.size() >= ext.size() && lower.compare(lower.size() - ext.size(), ext.size(), ext) == 0;
  };
  MotionImportSummary out;
  SourceMotion motion;
  BoneCorrespondence corr;
  if (ends_with(".bvh")) {
    out.kind = "bvh";
    FT_CHECK_INPUT(!o.bones_path.empty(), "motion import", "--bones: a BVH needs a bone correspondence file");
    BvhReadOptions bvh;
    bvh.metres_per_unit = o.metres_per_unit;
    motion = source_motion_from_glove(read_bvh(o.input, bvh));
    corr = load_bone_correspondence(o.bones_path);
  } else if (ends_with(".h5") || ends_with(".hdf5")) {
    out.kind = "session";
    HandModel source_model;
    motion = source_motion_from_session(read_session(o.input), o.input, flexion, &source_model);
    corr = o.bones_path.empty() ? same_name_correspondence(model, source_model) : load_bone_correspondence(o.bones_path);
  } else if (ends_with(".csv")) {
    out.kind = "angle table";
    FT_CHECK_INPUT(!o.source_hand_model_path.empty(), "motion import",
                   "--source-hand: an angle table needs the hand model whose DoFs its columns name");
    const HandModel source_model = HandModel::load(o.source_hand_model_path);
    motion = source_motion_from_angle_table(o.input, source_model, o.fps, o.degrees, flexion);
    corr = o.bones_path.empty() ? same_name_correspondence(model, source_model) : load_bone_correspondence(o.bones_path);
  } else {
    throw InputError(o.input, "unknown kind of recording: expected .bvh, a session .h5 or an angle table .csv");
  }
  FT_CHECK_INPUT(motion.fps > 0, o.input, "cannot tell the frame rate (fewer than 2 frames?)");
  MotionClip clip = retarget(motion, corr, model, o.retarget, &out.retarget);
  out.zero_length_end_sites = motion.zero_length_end_sites;
  if (out.retarget.worst_segment_rms_deg > o.max_rms_direction_error_deg) {
    char buf[160];
    std::snprintf(buf, sizeof buf, " %.1f deg RMS over the frames (all segments %.1f deg), above the %.1f deg limit",
                  out.retarget.worst_segment_rms_deg, out.retarget.rms_direction_error_deg,
                  o.max_rms_direction_error_deg);
    throw InputError(o.input, "the model's segments cannot follow the recording's: " + out.retarget.worst_segment +
                                  buf +
                                  (motion.zero_length_end_sites.empty()
                                       ? std::string()
                                       : "; " + std::to_string(motion.zero_length_end_sites.size()) +
                                             " End Sites have zero length and were placed along their joint's offset") +
                                  "; check the bone correspondence (" + corr.source + ")");
  }
  write_motion_file(o.output, clip);
  const size_t J = size_t(clip.num_joints());
  out.joint_names = clip.joint_names;
  out.duration_s = clip.time.empty() ? 0.0 : clip.time.back() - clip.time.front();
  out.min_angles.assign(J, 0.0f);
  out.max_angles.assign(J, 0.0f);
  for (int64_t t = 0; t < clip.num_frames; ++t)
    for (size_t j = 0; j < J; ++j) {
      const float v = clip.angles[size_t(t) * J + j];
      out.min_angles[j] = t == 0 ? v : std::min(out.min_angles[j], v);
      out.max_angles[j] = t == 0 ? v : std::max(out.max_angles[j], v);
    }
  return out;
}

}  // namespace fingertrack::sim
