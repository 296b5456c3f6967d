#include "fingertrack/sim/hand_axes.h"

#include <cmath>

#include "fingertrack/core/error.h"

namespace fingertrack::sim {

Eigen::Matrix3d HandAxes::R_HA() const {
  Eigen::Matrix3d R;
  R.col(0) = length_H;
  R.col(2) = dorsal_H;
  R.col(1) = dorsal_H.cross(length_H);
  return R;
}

int axis_from_name(const std::string& axis) {
  if (axis == "x") return 0;
  if (axis == "y") return 1;
  if (axis == "z") return 2;
  return -1;
}

std::vector<int> finger_levels(const hand::HandModel& model) {
  const auto& bones = model.bones();
  std::vector<int> level(bones.size(), 0);
  for (size_t b = 0; b < bones.size(); ++b) {
    if (bones[b].finger.empty() || bones[b].parent < 0) continue;
    level[b] = level[size_t(bones[b].parent)] + 1;
  }
  return level;
}

HandAxes hand_axes(const hand::HandModel& model, int flexion_axis) {
  HandAxes a;
  a.length_H = model.length_axis_H().normalized();
  a.width_H = model.width_axis_H().normalized();
  const auto& bones = model.bones();

  // Rest pose in H: the sign of the palm normal comes from the fingertips' motion under
  // a small positive flexion of every flexion DoF outside the thumb.
  hand::HandData rest = model.make_data();
  std::vector<double> q(size_t(model.num_dofs()), 0.0);
  model.forward_kinematics(Eigen::Isometry3d::Identity(), q.data(), &rest);
  for (const hand::DofSpec& d : model.dofs())
    if (d.axis == flexion_axis && bones[size_t(d.bone)].finger != "thumb")
      q[size_t(&d - model.dofs().data())] = std::min(0.2, d.upper);
  hand::HandData bent = model.make_data();
  model.forward_kinematics(Eigen::Isometry3d::Identity(), q.data(), &bent);
  Eigen::Vector3d palmar = Eigen::Vector3d::Zero();
  Eigen::Vector3d thumb = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
  int n_thumb = 0, n_other = 0;
  for (size_t b = 0; b < bones.size(); ++b) {
    if (bones[b].finger.empty()) continue;
    const Eigen::Vector3d p = rest.X_WB[b].translation();
    if (bones[b].finger == "thumb") {
      thumb += p;
      ++n_thumb;
    } else {
      palmar += bent.X_WB[b].translation() - p;
      centre += p;
      ++n_other;
    }
  }
  Eigen::Vector3d normal = a.length_H.cross(a.width_H);
  FT_ASSERT(normal.norm() > 1e-6, "hand model's length and width axes are parallel");
  normal.normalize();
  if (palmar.norm() > 1e-9 && palmar.dot(normal) > 0) normal = -normal;
  a.dorsal_H = normal;
  // Make the width axis exactly perpendicular to the finger direction for a clean frame.
  a.width_H = (a.width_H - a.width_H.dot(a.length_H) * a.length_H).normalized();
  if (n_thumb > 0 && n_other > 0) {
    const double side = (thumb / n_thumb - centre / n_other).dot(a.width_H);
    a.thumb_side = side >= 0 ? 1.0 : -1.0;
  }
  return a;
}

}  // namespace fingertrack::sim
