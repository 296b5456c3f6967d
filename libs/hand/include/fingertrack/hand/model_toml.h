#pragma once
// A hand model written back as a config TOML (configs/hand/README.md) that HandModel::load
// reads to the same model: bones with `offset` in the parent frame and `rest_euler_deg`
// (XYZ), dofs with `limits_deg`, radii, markers with `position` in their bone frame,
// sensors with `mount_euler_deg`. Numbers carry 12 significant digits (round trip to
// ~1e-12 relative). Used to save a model fitted to a subject.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"

namespace fingertrack::hand {

struct HandModelTomlOptions {
  std::string name;         // "" = the model's
  std::string description;  // "" = none
  std::string comment;      // lines written as '# ...' at the top ("" = none)
  // Replacements for the model's numbers (empty = the model's): per bone offset_P, per
  // marker p_BM, per sensor R_BS, each of the model's size.
  std::vector<Eigen::Vector3d> offset_P;
  std::vector<Eigen::Vector3d> p_BM;
  std::vector<Eigen::Quaterniond> R_BS;
  // Further replacements (empty / nullopt = the model's), used by model mirror: `hand`,
  // per bone R_PB_rest, per DoF limits (lower, upper; radians), the [shape] axes.
  std::string hand;
  std::vector<Eigen::Quaterniond> R_PB_rest;
  std::vector<Eigen::Vector2d> limits;
  std::optional<Eigen::Vector3d> length_axis_H, width_axis_H;
};

// Throws InputError("hand model TOML", ...) when a replacement has the wrong size.
std::string hand_model_to_toml(const HandModel& model, const HandModelTomlOptions& options = {});

}  // namespace fingertrack::hand
