#include "fingertrack/runtime/finger_directions.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>

#include "fast_trig.h"
#include "fingertrack/core/error.h"
#include "fingertrack/hand/kinematics.h"

namespace fingertrack::runtime {
namespace {

int depth_of(const hand::HandModel& model, int bone) {
  int d = 0;
  for (int b = bone; b >= 0; b = model.bones()[b].parent) ++d;
  return d;
}

// core's euler_to_matrix with detail::sin_cos.
Eigen::Matrix3d euler_to_matrix_fast(const Eigen::Vector3d& q, const std::array<int, 3>& ax) {
  return detail::axis_rotation_fast(ax[0], q[0]) * detail::axis_rotation_fast(ax[1], q[1]) *
         detail::axis_rotation_fast(ax[2], q[2]);
}

// H x = g for a symmetric positive definite 3 x 3 H: its LDL^T written out (no pivoting,
// which a positive definite matrix does not need). A zero or negative pivot (H not positive
// definite, or not finite) gives a non-finite x. Eigen's pivoted LDLT took ~5 % of a frame
// for the ~14 solves of the Gauss-Newton steps.
Eigen::Vector3d solve_spd3(const Eigen::Matrix3d& H, const Eigen::Vector3d& g) {
  const double d0 = H(0, 0);
  const double l10 = H(1, 0) / d0, l20 = H(2, 0) / d0;
  const double d1 = H(1, 1) - l10 * H(1, 0);
  const double l21 = (H(2, 1) - l20 * H(1, 0)) / d1;
  const double d2 = H(2, 2) - l20 * H(2, 0) - l21 * l21 * d1;
  if (!(d0 > 0.0 && d1 > 0.0 && d2 > 0.0))
    return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const double y0 = g[0], y1 = g[1] - l10 * y0, y2 = g[2] - l20 * y0 - l21 * y1;
  const double x2 = y2 / d2, x1 = y1 / d1 - l21 * x2, x0 = y0 / d0 - l10 * x1 - l20 * x2;
  return Eigen::Vector3d(x0, x1, x2);
}

// Gauss-Newton on the base joint's three angles q (from q_net, within [lo, hi]) so that
// R(q) u_B points along v, with the Euler axes `ax`; returns the last accepted q.
Eigen::Vector3d point_along(const Eigen::Vector3d& u_B, const Eigen::Vector3d& v,
                            const Eigen::Vector3d& q_net, const Eigen::Vector3d& lo,
                            const Eigen::Vector3d& hi, const std::array<int, 3>& ax) {
  // Weight of the angle change against the squared direction error. Its size hardly matters:
  // along the free twist the step pulls back to the network's angles whatever its value; it
  // only has to be small enough to leave no visible pointing error (~1e-9 rad here).
  constexpr double kLambda = 1e-9;
  constexpr int kMaxIterations = 20;
  // Stop once the finger points at the target within kPointing_rad and no angle moved more
  // than kStep_rad: the pointing converges quadratically, but the drift back along the free
  // twist only linearly, and chasing it below 1e-5 rad (0.0006 deg) doubled the iterations
  // (measured on bench_runtime's frames) for no visible change.
  constexpr double kPointing_rad = 1e-8;
  constexpr double kStep_rad = 1e-5;
  // One evaluation: the pointing w = R(q) u_B, the cost, and the partial products of R(q)
  // that the Jacobian needs (kept so each iteration pays 3 sincos, not 5).
  struct Point {
    Eigen::Vector3d q, w;
    Eigen::Matrix3d A0, A01;
    double c;
  };
  auto evaluate = [&](const Eigen::Vector3d& q, Point* e) {
    e->q = q;
    e->A0 = detail::axis_rotation_fast(ax[0], q[0]);
    e->A01 = e->A0 * detail::axis_rotation_fast(ax[1], q[1]);
    e->w = e->A01 * (detail::axis_rotation_fast(ax[2], q[2]) * u_B);
    e->c = (e->w - v).squaredNorm() + kLambda * (q - q_net).squaredNorm();
  };
  Point cur, trial;
  evaluate(q_net, &cur);
  for (int it = 0; it < kMaxIterations; ++it) {
    // d(R(q) u)/dq_k = n_k x (R(q) u), n_k the k-th joint axis carried by the earlier ones.
    Eigen::Matrix3d Jd;
    Jd.col(0) = Eigen::Vector3d::Unit(ax[0]).cross(cur.w);
    Jd.col(1) = cur.A0.col(ax[1]).cross(cur.w);
    Jd.col(2) = cur.A01.col(ax[2]).cross(cur.w);
    Eigen::Matrix3d H = Jd.transpose() * Jd + kLambda * Eigen::Matrix3d::Identity();
    Eigen::Vector3d g = Jd.transpose() * (cur.w - v) + kLambda * (cur.q - q_net);
    // Active set: an angle at a limit that the gradient pushes further out stays there.
    for (int k = 0; k < 3; ++k) {
      if ((cur.q[k] <= lo[k] && g[k] > 0.0) || (cur.q[k] >= hi[k] && g[k] < 0.0)) {
        H.row(k).setZero();
        H.col(k).setZero();
        H(k, k) = 1.0;
        g[k] = 0.0;
      }
    }
    const Eigen::Vector3d step = -solve_spd3(H, g);
    if (!step.allFinite()) break;
    double t = 1.0;
    bool better = false;
    for (int ls = 0; ls < 10 && !better; ++ls, t *= 0.5) {
      evaluate((cur.q + t * step).cwiseMax(lo).cwiseMin(hi), &trial);
      better = trial.c < cur.c;
    }
    if (!better) break;
    const double moved = (trial.q - cur.q).lpNorm<Eigen::Infinity>();
    cur = trial;
    if (moved < kStep_rad && (cur.w - v).squaredNorm() < kPointing_rad * kPointing_rad) break;
  }
  return cur.q;
}

}  // namespace

FingerAligner::FingerAligner(const hand::HandModel& model, const std::vector<std::string>& input_markers)
    : model_(&model) {
  const auto& bones = model.bones();
  for (const hand::BoneSpec& b : bones) {
    R_PB_rest_.push_back(b.R_PB_rest.toRotationMatrix());
  }
  // finger -> (deepest marker, its depth); a tie means no single tip.
  std::map<std::string, std::pair<int, int>> tip;
  std::map<std::string, bool> tie;
  for (int m = 0; m < model.num_markers(); ++m) {
    const hand::MarkerSpec& ms = model.markers()[m];
    if (ms.alignment || ms.bone < 0) continue;
    const std::string& finger = bones[ms.bone].finger;
    if (finger.empty()) continue;
    const int d = depth_of(model, ms.bone);
    auto it = tip.find(finger);
    if (it == tip.end() || d > it->second.second) {
      tip[finger] = {m, d};
      tie[finger] = false;
    } else if (d == it->second.second) {
      tie[finger] = true;
    }
  }
  for (const auto& [finger, md] : tip) {
    Finger f;
    f.name = finger;
    f.tip_marker_model = md.first;
    const std::string& mname = model.markers()[md.first].name;
    for (size_t i = 0; i < input_markers.size(); ++i)
      if (input_markers[i] == mname) f.tip_marker = int(i);
    // Walk up from the tip marker's bone to the first bone of the finger.
    int b = model.markers()[md.first].bone;
    while (bones[b].parent >= 0 && bones[bones[b].parent].finger == finger) b = bones[b].parent;
    f.base_bone = b;
    const hand::BoneSpec& base = bones[b];
    if (base.parent < 0) {
      f.why_not = "the finger's first bone " + base.name + " is the root";
    } else if (tie[finger]) {
      f.why_not = "two markers at the same depth, no single fingertip marker";
    } else if (f.tip_marker < 0) {
      f.why_not = "fingertip marker " + mname + " is not among the tracked markers";
    } else if (base.num_dofs != 3) {
      f.why_not = "base bone " + base.name + " has " + std::to_string(base.num_dofs) +
                  " angles, a free rotation needs 3";
    } else {
      const int a0 = model.dofs()[base.first_dof].axis, a1 = model.dofs()[base.first_dof + 1].axis,
                a2 = model.dofs()[base.first_dof + 2].axis;
      if (a0 == a1 || a1 == a2 || a0 == a2) {
        f.why_not = "base bone " + base.name + " repeats a rotation axis";
      } else {
        f.order = core::euler_order_from_axes(a0, a1, a2);
        f.correctable = true;
      }
    }
    fingers_.push_back(std::move(f));
  }
}

int FingerAligner::num_correctable() const {
  return int(std::count_if(fingers_.begin(), fingers_.end(),
                           [](const Finger& f) { return f.correctable; }));
}

// Per finger: solve for the base joint's angles q directly (no Euler decomposition of a
// rotation, whose branch cut at 90 degrees of flexion is where x and z flipped by 180 degrees
// before): minimize |R(q) u_B - v_F|^2 + lambda |q - q_net|^2 over the joint limits, where u_B
// is the fingertip marker's direction from the base joint in the bone frame, v_F the observed
// direction in the frame before the joint's own rotation. The small lambda selects, among the
// one-parameter family of angle triples that point the finger (twist about the target
// direction is free), the one nearest the network's angles, and keeps the problem regular
// at gimbal lock. Projected Gauss-Newton with backtracking from the network's angles.
int FingerAligner::apply(const Eigen::Isometry3d& X_WH, const float* p_W_obs,
                         const uint8_t* observed, double max_angle_rad, double* angles,
                         hand::HandData* data) const {
  const auto& bones = model_->bones();
  const auto& dofs = model_->dofs();
  int rotated = 0;
  // The bones whose pose this call changes: the rotated fingers' (see the end).
  constexpr int kMaxBones = 64;
  bool moved[kMaxBones] = {};
  for (const Finger& f : fingers_) {
    if (!f.correctable || !observed[f.tip_marker]) continue;
    const Eigen::Vector3d target(p_W_obs[3 * f.tip_marker], p_W_obs[3 * f.tip_marker + 1],
                                 p_W_obs[3 * f.tip_marker + 2]);
    if (!target.allFinite()) continue;
    const hand::BoneSpec& base = bones[f.base_bone];
    const Eigen::Isometry3d& X_WB = data->X_WB[f.base_bone];
    // F: the base joint's frame before its own angles (R_WB = R_WF * R(q)). The joint's
    // position does not depend on its own angles, nor does u_B on them (distal angles fixed).
    const Eigen::Matrix3d R_WF =
        data->X_WB[base.parent].linear() * base.R_PB_rest.toRotationMatrix();
    const Eigen::Vector3d tip_B =
        X_WB.linear().transpose() * (data->p_WM.col(f.tip_marker_model) - X_WB.translation());
    const Eigen::Vector3d to_target_F = R_WF.transpose() * (target - X_WB.translation());
    if (tip_B.norm() < 1e-6 || to_target_F.norm() < 1e-6) continue;
    const Eigen::Vector3d u_B = tip_B.normalized();
    const Eigen::Vector3d q_net(angles[base.first_dof], angles[base.first_dof + 1],
                                angles[base.first_dof + 2]);
    const Eigen::Vector3d dir_net =
        euler_to_matrix_fast(q_net, core::euler_axes(f.order)) * u_B;
    Eigen::Vector3d v = to_target_F.normalized();
    const double need = std::atan2(dir_net.cross(v).norm(), dir_net.dot(v));
    if (!(need > 1e-9)) continue;
    if (need > max_angle_rad) {
      Eigen::Vector3d axis = dir_net.cross(v);
      axis = axis.norm() > 1e-12 ? axis.normalized() : dir_net.unitOrthogonal();
      v = Eigen::AngleAxisd(max_angle_rad, axis) * dir_net;
    }
    // The correction never takes an angle out of its limits (nor further out than the
    // network put it: forcing such an angle back is not this step's job).
    Eigen::Vector3d lo, hi;
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(dofs[base.first_dof + k].lower, q_net[k]);
      hi[k] = std::max(dofs[base.first_dof + k].upper, q_net[k]);
    }
    const Eigen::Vector3d q = point_along(u_B, v, q_net, lo, hi, core::euler_axes(f.order));
    if (!q.allFinite() || q == q_net) continue;
    for (int k = 0; k < 3; ++k) angles[base.first_dof + k] = q[k];
    if (f.base_bone < kMaxBones) moved[f.base_bone] = true;
    ++rotated;
  }
  if (!rotated) return rotated;
  // Only the rotated fingers' bones, markers and sensors move: forward_kinematics on the new
  // angles bit for bit, at a fraction of it (the whole hand ran a second time before).
  if (model_->num_bones() > kMaxBones) {
    forward_kinematics(X_WH, angles, data);
    return rotated;
  }
  const int nb = model_->num_bones();
  for (int b = 0; b < nb; ++b)
    if (bones[b].parent >= 0 && moved[bones[b].parent]) moved[b] = true;
  update_poses(X_WH, angles, moved, data);
  return rotated;
}

void FingerAligner::forward_kinematics(const Eigen::Isometry3d& X_WH, const double* angles,
                                       hand::HandData* data) const {
  FT_ASSERT(data != nullptr && data->X_WB.size() == size_t(model_->num_bones()) &&
                data->p_WM.cols() == model_->num_markers() &&
                data->R_WS.size() == size_t(model_->num_sensors()),
            "FingerAligner::forward_kinematics: HandData was not made by the model's make_data()");
  update_poses(X_WH, angles, nullptr, data);
}

void FingerAligner::update_poses(const Eigen::Isometry3d& X_WH, const double* angles,
                                 const bool* moved, hand::HandData* data) const {
  hand::forward_kinematics_with(*model_, X_WH, angles, moved, R_PB_rest_.data(), detail::sin_cos,
                                data);
}

}  // namespace fingertrack::runtime
