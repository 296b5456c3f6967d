#pragma once
// A hand model for people: `fingertrack model check` (what the config defines, plus the
// plausibility checks a loader cannot make) and `model show` (the rest pose drawn in three
// views with the marker names).
#include <string>
#include <vector>

#include "fingertrack/core/image.h"
#include "fingertrack/hand/hand_model.h"

namespace fingertrack::hand {

struct HandModelCheck {
  std::string text;                   // bones, DoFs with limits, markers, sensors; then warnings
  std::vector<std::string> warnings;  // e.g. "markers LMIF and LMIM are 2.0 mm apart at rest"
};

// Lists the model and warns about what loads but will not track well: fewer than 3
// alignment markers or nearly collinear ones (no hand orientation), two markers closer than
// 5 mm at rest (easily swapped), a marker inside a bone capsule (never seen by the
// simulator's occlusion test), a bone without markers below it (its angles unobserved).
HandModelCheck check_hand_model(const HandModel& model);

// Unit normal of the back of the hand in H: length_axis x width_axis, or its opposite when
// the alignment markers (the back-of-hand markers) lie on the other side of the palm joints
// (the root's children) at rest. Without alignment markers: length x width.
Eigen::Vector3d back_of_hand_H(const HandModel& model);

struct RestPoseViewOptions {
  int panel_px = 420;          // each of the three square panels
  bool labels = true;          // marker names beside the markers
  std::string title;           // "" = the model's name
  void validate() const;       // panel_px in [120, 4000]
};

// Three orthographic views of the rest pose in the model's axes (configs/hand/README.md
// [shape]; the back of the hand is the alignment markers' side): top (the back of the hand,
// fingers up), side (fingers up, the back to the right) and front (from the fingertips, the
// back up); bones as lines, joints as dots, markers as discs (alignment markers in another
// colour) with their names; one scale for all three, with a 1 cm bar.
core::Image render_rest_pose(const HandModel& model, const RestPoseViewOptions& options = {});

}  // namespace fingertrack::hand
