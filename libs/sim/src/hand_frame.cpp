#include "hand_frame.h"

#include "fingertrack/sim/hand_axes.h"

namespace fingertrack::sim::detail {
namespace {

// Fingers across the palm from the thumb side (anatomy, not names of joints).
const std::vector<std::string> kFingerOrder{"index", "middle", "ring", "pinky"};

}  // namespace

int finger_rank(const std::string& f) {
  for (size_t i = 0; i < kFingerOrder.size(); ++i)
    if (kFingerOrder[i] == f) return int(i);
  return -1;
}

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

int chirality_of_model(const hand::HandModel& model, int flexion_axis, const Eigen::Matrix3d& R_HA) {
  const HandAxes axes = hand_axes(model, flexion_axis);
  return axes.dorsal_H.dot(R_HA.col(2)) >= 0 ? 1 : -1;
}

}  // namespace fingertrack::sim::detail
