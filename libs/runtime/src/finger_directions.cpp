#include "fingertrack/runtime/finger_directions.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "fingertrack/core/error.h"

namespace fingertrack {
namespace {

int depth_of(const HandModel& model, int bone) {
  int d = 0;
  for (int b = bone; b >= 0; b = model.bones()[b].parent) ++d;
  return d;
}

}  // namespace

FingerAligner::FingerAligner(const HandModel& model, const std::vector<std::string>& input_markers)
    : model_(&model) {
  const auto& bones = model.bones();
  // finger -> (deepest marker, its depth); a tie means no single tip.
  std::map<std::string, std::pair<int, int>> tip;
  std::map<std::string, bool> tie;
  for (int m = 0; m < model.num_markers(); ++m) {
    const MarkerSpec& ms = model.markers()[m];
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
    const BoneSpec& base = bones[b];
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
        f.order = euler_order_from_axes(a0, a1, a2);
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

int FingerAligner::apply(const Eigen::Isometry3d& X_WH, const float* p_W_obs,
                         const uint8_t* observed, double max_angle_rad, double* angles,
                         HandData* data) const {
  const auto& bones = model_->bones();
  int rotated = 0;
  for (const Finger& f : fingers_) {
    if (!f.correctable || !observed[f.tip_marker]) continue;
    const Eigen::Vector3d target(p_W_obs[3 * f.tip_marker], p_W_obs[3 * f.tip_marker + 1],
                                 p_W_obs[3 * f.tip_marker + 2]);
    if (!target.allFinite()) continue;
    const Eigen::Isometry3d& X_WB = data->X_WB[f.base_bone];
    const Eigen::Vector3d u = data->p_WM.col(f.tip_marker_model) - X_WB.translation();
    const Eigen::Vector3d v = target - X_WB.translation();
    if (u.norm() < 1e-6 || v.norm() < 1e-6) continue;
    Eigen::AngleAxisd swing(Eigen::Quaterniond::FromTwoVectors(u, v));
    if (!(swing.angle() > 1e-9)) continue;
    if (swing.angle() > max_angle_rad) swing.angle() = max_angle_rad;
    // World rotation applied about the base joint: R_WB' = swing * R_WB, so in the parent
    // frame R_PB' = R_WP^T * swing * R_WB.
    const BoneSpec& base = bones[f.base_bone];
    const Eigen::Matrix3d R_WP = data->X_WB[base.parent].linear();
    const Eigen::Matrix3d R_PB = R_WP.transpose() * swing.toRotationMatrix() * X_WB.linear();
    const Eigen::Matrix3d R_dofs = base.R_PB_rest.toRotationMatrix().transpose() * R_PB;
    const Eigen::Vector3d q = matrix_to_euler(R_dofs, f.order);
    if (!q.allFinite()) continue;
    for (int k = 0; k < 3; ++k) angles[base.first_dof + k] = q[k];
    ++rotated;
  }
  if (rotated) model_->forward_kinematics(X_WH, angles, data);
  return rotated;
}

}  // namespace fingertrack
