// Retargeting by geometry (see retarget.h): joint positions -> anatomical frames -> per
// finger chain least squares on segment directions.
#include "fingertrack/sim/retarget.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "chain_solver.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/sim/hand_axes.h"
#include "hand_frame.h"

namespace fingertrack::sim {
namespace {

using detail::anatomical_frame;
using detail::Chain;
using detail::chain_positions;
using detail::chirality_of_model;
using detail::finger_rank;
using detail::solve_chain;

// A source at a limit (a fusion's bound) solves to within ~1e-4 rad of it: not a clamp.
constexpr double kClampTolerance = 2e-4;

std::string joint_list(const SourceMotion& s) {
  std::ostringstream os;
  const int n = std::min(s.num_joints(), 6);
  for (int i = 0; i < n; ++i) os << (i ? ", " : "") << s.joint_names[size_t(i)];
  if (s.num_joints() > n) os << ", ... (" << s.num_joints() << " joints)";
  return os.str();
}

// Position of source joint j at frame t.
Eigen::Vector3d source_point(const SourceMotion& motion, int64_t t, int j) {
  const double* p = motion.p.data() + (size_t(t) * size_t(motion.num_joints()) + size_t(j)) * 3;
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

// Correspondence -> source joint per model bone (-1 unmapped); each joint feeds one bone.
std::vector<int> source_of_bones(const SourceMotion& motion, const BoneCorrespondence& corr, const hand::HandModel& model) {
  const std::string& where = corr.source;
  std::vector<int> src(size_t(model.num_bones()), -1);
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
  return src;
}

// Knuckles (first joints of the fingers other than the thumb) that are mapped, and the
// ones nearest to and furthest from the thumb: they define both hands' frames.
struct Knuckles {
  std::vector<int> bones;
  int near = -1, far = -1;
};

Knuckles mapped_knuckles(const hand::HandModel& model, const std::vector<int>& src, const std::string& where) {
  Knuckles kn;
  for (int b = 0; b < model.num_bones(); ++b) {
    const hand::BoneSpec& bs = model.bones()[size_t(b)];
    const int rank = finger_rank(bs.finger);
    if (rank < 0 || bs.parent < 0 || !model.bones()[size_t(bs.parent)].finger.empty() || src[size_t(b)] < 0) continue;
    kn.bones.push_back(b);
    if (kn.near < 0 || rank < finger_rank(model.bones()[size_t(kn.near)].finger)) kn.near = b;
    if (kn.far < 0 || rank > finger_rank(model.bones()[size_t(kn.far)].finger)) kn.far = b;
  }
  FT_CHECK_INPUT(kn.bones.size() >= 2 && finger_rank(model.bones()[size_t(kn.near)].finger) !=
                                             finger_rank(model.bones()[size_t(kn.far)].finger),
                 where, "bones: map the first joints (knuckles) of at least two fingers other than the thumb, "
                 "they define the hand's frame");
  return kn;
}

// The source's anatomical frame at every frame.
std::vector<Eigen::Matrix3d> source_frames(const SourceMotion& motion, const std::vector<int>& src,
                                           const Knuckles& kn) {
  const int64_t T = motion.num_frames();
  auto sp = [&](int64_t t, int j) { return source_point(motion, t, j); };
  std::vector<Eigen::Matrix3d> R_src(static_cast<size_t>(T));
  for (int64_t t = 0; t < T; ++t) {
    std::vector<Eigen::Vector3d> k;
    for (int b : kn.bones) k.push_back(sp(t, src[size_t(b)]));
    FT_CHECK_INPUT(anatomical_frame(sp(t, src[0]), k, sp(t, src[size_t(kn.near)]), sp(t, src[size_t(kn.far)]),
                                    &R_src[size_t(t)]),
                   motion.source, "frame ", t, ": the mapped wrist and knuckles coincide or are collinear");
  }
  return R_src;
}

// One chain per finger: from its first bone down the single-child bones, with the
// segments between consecutive mapped joints; based at the rest pose's parent frame.
std::vector<Chain> finger_chains(const hand::HandModel& model, const std::vector<int>& src, const hand::HandData& rest) {
  const int B = model.num_bones();
  std::vector<Chain> chains;
  std::vector<int> children(size_t(B), 0), only_child(size_t(B), -1);
  for (int b = 1; b < B; ++b) {
    const int p = model.bones()[size_t(b)].parent;
    ++children[size_t(p)];
    only_child[size_t(p)] = b;
  }
  for (int b = 1; b < B; ++b) {
    const hand::BoneSpec& bs = model.bones()[size_t(b)];
    if (bs.finger.empty() || !model.bones()[size_t(bs.parent)].finger.empty()) continue;
    Chain c;
    for (int x = b; x >= 0; x = children[size_t(x)] == 1 ? only_child[size_t(x)] : -1) {
      c.bones.push_back(x);
      c.src.push_back(src[size_t(x)]);
      const hand::BoneSpec& xs = model.bones()[size_t(x)];
      for (int i = 0; i < xs.num_dofs; ++i) c.dofs.push_back(xs.first_dof + i);
    }
    int last = -1;
    for (size_t i = 0; i < c.bones.size(); ++i) {
      if (c.src[i] < 0) continue;
      if (last >= 0) c.segments.push_back({last, int(i)});
      last = int(i);
    }
    FT_CHECK_INPUT(int(c.dofs.size()) <= detail::kMaxChainDofs, "hand model '" + model.name() + "'",
                   "the finger chain from bone '", bs.name, "' has ", c.dofs.size(),
                   " DoFs: retargeting solves at most ", detail::kMaxChainDofs, " per chain");
    c.X_H_base = rest.X_WB[size_t(bs.parent)];
    chains.push_back(std::move(c));
  }
  return chains;
}

// Chirality of the source: its model's, the file's word, or the motion's bending side.
int source_chirality(const SourceMotion& motion, const BoneCorrespondence& corr, const hand::HandModel& model,
                     const std::vector<Chain>& chains, const std::vector<Eigen::Matrix3d>& R_src) {
  int src_chirality = motion.chirality;
  if (src_chirality == 0 && !corr.hand.empty()) src_chirality = corr.hand == "right" ? 1 : -1;
  if (src_chirality != 0) return src_chirality;
  const int64_t T = motion.num_frames();
  auto sp = [&](int64_t t, int j) { return source_point(motion, t, j); };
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
  FT_CHECK_INPUT(samples > 0 && total > kMinMeanBend * double(samples) && std::abs(curl) > 0.2 * total, corr.source,
                 "cannot tell from ", motion.source, " whether it is a left or a right hand (its fingers "
                 "hardly bend): set hand = \"left\" or \"right\" in the correspondence");
  return curl > 0 ? 1 : -1;
}

// DoFs no mapped joint constrains: those of bones beyond a chain's last mapped joint.
std::vector<std::string> unobserved_dofs(const hand::HandModel& model, const std::vector<Chain>& chains) {
  const int J = model.num_dofs();
  std::vector<bool> observed(size_t(J), false);
  for (const Chain& c : chains) {
    if (c.segments.empty()) continue;
    const int last = c.segments.back().second;
    int k = 0;
    for (int i = 0; i < last; ++i) {
      const hand::BoneSpec& bs = model.bones()[size_t(c.bones[size_t(i)])];
      for (int d = 0; d < bs.num_dofs; ++d) observed[size_t(c.dofs[size_t(k + d)])] = true;
      k += bs.num_dofs;
    }
  }
  std::vector<std::string> out;
  for (int j = 0; j < J; ++j)
    if (!observed[size_t(j)]) out.push_back(model.dofs()[size_t(j)].name);
  return out;
}

// Solves every frame's chains (warm-started from the previous frame) into clip->angles,
// clamped into the limits; direction errors and clamps go to the summary, each segment's
// summed squared error to seg_sq.
void solve_frames(const SourceMotion& motion, const hand::HandModel& model, const std::vector<Chain>& chains,
                  const std::vector<Eigen::Matrix3d>& R_src, const Eigen::Matrix3d& M, io::MotionClip* clip,
                  RetargetSummary* sum, std::vector<std::vector<double>>* seg_sq) {
  const int J = model.num_dofs();
  const int64_t T = motion.num_frames();
  auto sp = [&](int64_t t, int j) { return source_point(motion, t, j); };
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  std::vector<std::vector<double>> warm(chains.size());
  for (size_t i = 0; i < chains.size(); ++i) warm[i].assign(chains[i].dofs.size(), 0.0);
  std::vector<Eigen::Vector3d> target, scratch;
  double err_sq = 0.0;
  int64_t err_n = 0;
  seg_sq->assign(chains.size(), {});
  for (size_t i = 0; i < chains.size(); ++i) (*seg_sq)[i].assign(chains[i].segments.size(), 0.0);
  for (int64_t t = 0; t < T; ++t) {
    const Eigen::Matrix3d A = M * R_src[size_t(t)].transpose();  // source world -> model H
    float* out = clip->angles.data() + size_t(t) * size_t(J);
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
        const double e = std::acos(std::clamp(d.dot(target[s]), -1.0, 1.0)) * core::kDegPerRad;
        sum->max_direction_error_deg = std::max(sum->max_direction_error_deg, e);
        err_sq += e * e;
        (*seg_sq)[ci][s] += e * e;
        ++err_n;
      }
      for (size_t i = 0; i < c.dofs.size(); ++i) {
        const int d = c.dofs[i];
        double v = q[i];
        if (v < lo[d] - kClampTolerance || v > hi[d] + kClampTolerance) {
          ++sum->clamped_values;
          ++sum->clamped_per_dof[size_t(d)];
        }
        v = std::clamp(v, lo[d], hi[d]);
        out[d] = float(v);
      }
    }
  }
  sum->rms_direction_error_deg = err_n ? std::sqrt(err_sq / double(err_n)) : 0.0;
}

// The segment with the largest RMS direction error over the frames.
void find_worst_segment(const hand::HandModel& model, const std::vector<Chain>& chains,
                        const std::vector<std::vector<double>>& seg_sq, int64_t T, RetargetSummary* sum) {
  for (size_t ci = 0; ci < chains.size(); ++ci)
    for (size_t s = 0; s < chains[ci].segments.size(); ++s) {
      const double rms = std::sqrt(seg_sq[ci][s] / double(T));
      if (rms <= sum->worst_segment_rms_deg && !sum->worst_segment.empty()) continue;
      const auto [a, b] = chains[ci].segments[s];
      sum->worst_segment_rms_deg = rms;
      sum->worst_segment = model.bones()[size_t(chains[ci].bones[size_t(a)])].name + " -> " +
                           model.bones()[size_t(chains[ci].bones[size_t(b)])].name;
    }
}

}  // namespace

void RetargetOptions::validate() const {
  FT_CHECK_INPUT(axis_from_name(flexion_axis) >= 0, "RetargetOptions",
                 "flexion_axis = '" + flexion_axis + "': must be x, y or z");
}

io::MotionClip retarget(const SourceMotion& motion, const BoneCorrespondence& corr, const hand::HandModel& model,
                    const RetargetOptions& options, RetargetSummary* summary) {
  options.validate();
  const std::string& where = corr.source;
  const int J = model.num_dofs(), N = motion.num_joints();
  const int64_t T = motion.num_frames();
  FT_CHECK_INPUT(T >= 1, motion.source, "no frames to retarget");
  FT_CHECK_INPUT(int64_t(motion.p.size()) == T * N * 3, motion.source, "positions do not match the joints");
  const std::vector<int> src = source_of_bones(motion, corr, model);
  const Knuckles kn = mapped_knuckles(model, src, where);

  // The model's frame at rest.
  hand::HandData rest = model.make_data();
  std::vector<double> zero(size_t(J), 0.0);
  model.forward_kinematics(Eigen::Isometry3d::Identity(), zero.data(), &rest);
  auto rest_p = [&](int b) { return Eigen::Vector3d(rest.X_WB[size_t(b)].translation()); };
  std::vector<Eigen::Vector3d> kp;
  for (int b : kn.bones) kp.push_back(rest_p(b));
  Eigen::Matrix3d R_HA;
  FT_ASSERT(anatomical_frame(rest_p(0), kp, rest_p(kn.near), rest_p(kn.far), &R_HA), "model knuckles degenerate");
  const int model_chirality = chirality_of_model(model, axis_from_name(options.flexion_axis), R_HA);

  const std::vector<Eigen::Matrix3d> R_src = source_frames(motion, src, kn);
  const std::vector<Chain> chains = finger_chains(model, src, rest);
  const int src_chirality = source_chirality(motion, corr, model, chains, R_src);
  const double flip = src_chirality == model_chirality ? 1.0 : -1.0;
  const Eigen::Matrix3d M = R_HA * Eigen::Vector3d(1, 1, flip).asDiagonal();

  io::MotionClip clip;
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
  sum.unobserved_dofs = unobserved_dofs(model, chains);
  std::vector<std::vector<double>> seg_sq;
  solve_frames(motion, model, chains, R_src, M, &clip, &sum, &seg_sq);
  find_worst_segment(model, chains, seg_sq, T, &sum);
  if (summary) *summary = std::move(sum);
  return clip;
}

}  // namespace fingertrack::sim
