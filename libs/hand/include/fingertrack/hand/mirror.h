#pragma once
// The hand model of the other hand (`fingertrack model mirror`): the mirror image through
// the plane across the palm's width axis (width_axis_H) at the wrist, written as a config
// TOML that HandModel::load reads.
//
// Geometry: every point in H maps to p' = S_H p with S_H = I - 2 w w^T (w = width_axis_H),
// so fingers keep their direction, the back of the hand its side, and the thumb changes
// side. Joint frames stay right-handed: a bone's rest frame R_HB becomes S_H R_HB T_B, where
// T_B reflects the one axis of that frame most parallel to w (for the shipped models the
// fingers' flexion axis y and the thumb's flexion axis x). Hence offsets, marker positions
// and sensor mountings in a bone frame map by T_B, and a DoF about the reflected axis keeps
// its sign (flexion stays "positive toward the palm") while a DoF about another axis
// changes sign (abduction, twist), its limits becoming [-upper, -lower]. DoF names and order
// are unchanged, so angle vectors of both models line up:
//   FK(mirror, dof_sign .* q) = S_H FK(model, q)   (joints and markers, every pose q).
// Sensor frames are mirrored like their bone's frame (R_BS' = T_B R_BS T_B). Mirroring twice
// gives the model back.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"

namespace fingertrack::hand {

struct MirrorOptions {
  // Name of the mirrored model; "" = the model's name with "-left" / "-right" appended for
  // the new side, or that suffix removed when the name ends with the old side's.
  std::string name;
  std::string source;  // what was mirrored (a file), for the header comment
  void validate() const;  // name without quotes, backslashes or line breaks
};

struct MirroredModel {
  std::string toml;               // the mirror image as a config
  HandModel model;                // toml loaded back
  Eigen::Matrix3d S_H = Eigen::Matrix3d::Identity();  // the reflection in H
  std::vector<double> dof_sign;   // per DoF, +1 or -1: the mirrored pose is dof_sign .* q
  std::vector<int> reflected_axis;  // per bone: the axis of its frame that T_B reflects (root: -1)
  std::string to_text() const;    // one paragraph: what changed (side, signs, name)
};

MirroredModel mirror_hand_model(const HandModel& model, const MirrorOptions& options = {});

}  // namespace fingertrack::hand
