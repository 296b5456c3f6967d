#pragma once
// The anatomical frame of a hand skeleton, built the same way for a source and a model so
// that retargeting can compare their segments (see retarget.h).
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"

namespace fingertrack::sim::detail {

// Rank of a finger across the palm from the thumb side (index 0 .. pinky 3), -1 for the
// thumb and other names: the width axis points from a later one to an earlier one.
int finger_rank(const std::string& finger);

// Columns: length (wrist -> mean knuckle), width (toward the thumb), their cross product.
// nullopt-like: returns false when degenerate.
bool anatomical_frame(const Eigen::Vector3d& wrist, const std::vector<Eigen::Vector3d>& knuckles,
                      const Eigen::Vector3d& thumbward_knuckle, const Eigen::Vector3d& far_knuckle,
                      Eigen::Matrix3d* R);

// +1 right, -1 left (SourceMotion::chirality): the side the model's back of the hand
// (hand_axes) faces in its anatomical frame R_HA.
int chirality_of_model(const hand::HandModel& model, int flexion_axis, const Eigen::Matrix3d& R_HA);

}  // namespace fingertrack::sim::detail
