#pragma once
// Internal: the one place allowed to fill a HandModel's private fields (friend of
// HandModel). The config reader collects specs, then build() checks the invariants that
// every model must satisfy whatever produced it.
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"

namespace fingertrack::hand {

class HandModelBuilder {
 public:
  std::string name, hand_side, config_text;
  std::vector<BoneSpec> bones;
  std::vector<DofSpec> dofs;
  std::vector<MarkerSpec> markers;
  std::vector<SensorSpec> sensors;
  Eigen::Vector3d length_axis_H = -Eigen::Vector3d::UnitY();
  Eigen::Vector3d width_axis_H = Eigen::Vector3d::UnitZ();

  // Moves the specs into a model. FT_ASSERTs the structural invariants (the reader has
  // already turned every user mistake into an InputError).
  HandModel build();
};

}  // namespace fingertrack::hand
