#pragma once
// Anatomical directions of a hand model derived from its data (never from marker or joint
// names): the finger direction and palm width axis are the model's own shape axes; the
// back-of-hand (dorsal) normal is the side opposite to where positive flexion moves the
// fingertips ("positive flexes toward the palm"); the thumb side is where the thumb's
// joints lie across the palm.
#include <Eigen/Core>
#include <vector>

#include "fingertrack/hand/hand_model.h"

namespace fingertrack::sim {

struct HandAxes {
  Eigen::Vector3d length_H = -Eigen::Vector3d::UnitY();  // wrist -> fingertips
  Eigen::Vector3d width_H = Eigen::Vector3d::UnitZ();    // across the palm
  Eigen::Vector3d dorsal_H = -Eigen::Vector3d::UnitX();  // back-of-hand normal
  double thumb_side = 1.0;  // +1: the thumb lies along +width_H, -1: along -width_H
  // The anatomical frame A (x fingers, z dorsal, y = z cross x) in H: columns.
  Eigen::Matrix3d R_HA() const;
};

// 0, 1, 2 for "x", "y", "z"; -1 otherwise.
int axis_from_name(const std::string& axis);

// flexion_axis: the joint axis of finger flexion (0, 1, 2).
HandAxes hand_axes(const hand::HandModel& model, int flexion_axis);

// Joints in a chain from the palm: 1 for bones whose parent is a palm bone (finger == ""),
// 2 for their children, ...; 0 for palm bones.
std::vector<int> finger_levels(const hand::HandModel& model);

}  // namespace fingertrack::sim
