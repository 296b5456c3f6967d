#pragma once
// Joint angles from the glove alone, as a glove's own software would report them: for each
// bone with degrees of freedom and a sensor, the rotation of its sensor relative to the
// sensor of its nearest sensored ancestor (both through the given mountings, the rest
// rotations between them removed), decomposed into the bone's DoF axes in order. No
// heading correction: sensors that drift apart make the angles wrong, which is what the
// glove-only baseline measures. Bones without a sensor (or without a sensored ancestor)
// get 0.
#include <Eigen/Geometry>
#include <vector>

#include "fingertrack/hand/hand_model.h"

namespace fingertrack::fusion {

class GloveAngleSolver {
 public:
  // R_BS: one mounting per model sensor (the model's own, or calibrated ones).
  GloveAngleSolver(const hand::HandModel& model, std::vector<Eigen::Quaterniond> R_BS);
  // q_WS: num_sensors quaternions (w, x, y, z); angles: num_dofs values written.
  void solve(const double* q_WS, double* angles) const;
  // Angles of one bone from its rotation relative to the parent frame with the rest
  // rotation removed: R = R_{axis0}(q0) R_{axis1}(q1) ... (least squares for 2 axes).
  static void decompose(const Eigen::Matrix3d& R, const int* axes, int num_axes, double* q);

 private:
  struct Item {
    int bone, first_dof, num_dofs;
    int axes[3];
    int sensor, ancestor_sensor;
    Eigen::Matrix3d R_rest_chain;  // rest rotations from the ancestor's frame to this bone's
  };
  const hand::HandModel& model_;
  std::vector<Eigen::Quaterniond> R_BS_;
  std::vector<Item> items_;
};

}  // namespace fingertrack::fusion
